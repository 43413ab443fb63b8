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
    size_t UniformFree(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                       float dl, float silent_dl) const;
    size_t Voxels(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                  float free_below_m) const;
    size_t VoxelsBehind(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0,
                        int size) const;
    // Eq. (2c): `dl` with its silent pixels' part `silent_dl` scaled by SilenceWeight() at a voxel
    // that holds TSDF data. (Only within two voxels of the zero crossing was tried: D is a range
    // difference, which at grazing incidence is many voxels for a voxel next to the floor, and
    // the container's floor kept 82.1 % instead of 87.4 % at 1000 scans.)
    float WithSilence(const BlockLeaves& b, const Frame& f, openvdb::Index off, float dl,
                      float silent_dl) const {
        if (!silence_incidence_ || silent_dl == 0.0f || !(b.W[off] > 0.0f)) return dl;
        return dl - (1.0f - SilenceWeight(b, f, off)) * silent_dl;
    }
    float SilenceWeight(const BlockLeaves& b, const Frame& f, openvdb::Index off) const;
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
    bool silence_incidence_;
    bool spare_surface_band_;
    float silent_full_cos_, silent_none_cos_;
};

}  // namespace sonarmap::volume
