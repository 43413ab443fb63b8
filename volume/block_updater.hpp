// Internal to volume/: Eqs. (2)-(4) over one 8^3 block of one scan (volume/integrator.cpp has
// the model). A mixed block is split into 4^3 and 2^3 octants classified like blocks
// (volume/block_classifier.hpp); free octants get one log-odds change for all their voxels, and
// only mixed 2^3 cubes visit voxels one by one: occupancy from the cone window of the voxel's
// nearest pixel (volume/cone_window.hpp), TSDF from the surface that pixel's cone saw
// (volume/surface_fit.hpp).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>

#include "core/sensor_model.hpp"
#include "volume/block_classifier.hpp"
#include "volume/image_projection.hpp"
#include "volume/prepared_scan.hpp"
#include "volume/voxel_update.hpp"

namespace sonarmap::volume {

struct FineBlock {
    openvdb::Coord origin;
    BlockLeaves leaves;
    BallClass ball;  // kFree: every voxel gets ball.free_dl
};

class BlockUpdater {
  public:
    // Borrows all arguments for its lifetime.
    BlockUpdater(const PreparedScan& scan, const SensorModel& sensor, const VolumeConfig& config,
                 const BlockClassifier& classifier, const ImageProjection& projection,
                 float range_far_m, const Shortcuts& shortcuts = {});

    // Eqs. (2)-(4) for the 512 voxels of one block; returns the voxels changed. Writes only the
    // block's leaves (safe in parallel over distinct blocks).
    size_t Update(const FineBlock& block) const;

  private:
    struct Frame {
        Eigen::Vector3f p0, ax, ay, az;  // sonar-frame position of voxel (0,0,0) and steps
    };

    struct Cube;  // the 8 voxels of a 2^3 cube, projected (block_updater.cpp)
    void ProjectCube(const Frame& f, int i0, int j0, int k0, Cube* cube) const;
    // `parent`: the region of the enclosing cube (kMixed or kBehind).
    size_t Octant(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                  Region parent) const;
    size_t Split(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                 Region parent) const;
    size_t UniformFree(const BlockLeaves& b, int i0, int j0, int k0, int size, float dl) const;
    size_t Voxels(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                  float free_below_m) const;
    size_t VoxelsBehind(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0,
                        int size) const;
    // At the free clamp with no TSDF data: a free-only update leaves the voxel unchanged.
    bool Clamped(const BlockLeaves& b, openvdb::Index off) const {
        return b.W[off] <= 0.0f && b.L[off] <= l_min_ && b.occupancy->isValueOn(off);
    }

    const PreparedScan& scan_;
    const VolumeConfig& config_;
    const BlockClassifier& classifier_;
    const ImageProjection& projection_;
    VoxelUpdate update_;
    ConeWindows::Params params_;
    Eigen::Isometry3f T_sonar_world_;
    float range_far_m_, min_range_m_, l_min_;
    bool skip_clamped_;  // shortcuts.skip_clamped_free, when misses and no-returns are <= 0
};

}  // namespace sonarmap::volume
