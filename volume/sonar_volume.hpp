// SonarVolume: the probabilistic map of a dive. Two co-registered OpenVDB grids (occupancy
// log-odds; TSDF + weight) fed by beam cones (volume/beam_cone.hpp) with free-space carving,
// multipath suppression (occupancy gating and raycast validation), meshing, .vdb I/O, and
// per-keyframe submaps so the map can follow poses that move after loop closure.
//
// Submaps: every scan is integrated with a submap id. The first scan of a submap fixes its
// anchor T_world_submap (the scan's pose); the scan is stored relative to it
// (T_submap_sonar, ranges quantised to the sensor's range scale, 32 KB a scan) when
// config.keep_scans_for_submaps is on. MoveSubmap() / RemoveSubmap() change the anchors and the
// set of submaps; Rebuild() re-fuses every stored scan at the current anchors from empty grids,
// so a wall seen from two submaps whose poses were corrected ends up once, not twice.
//
// Not thread-safe: one caller at a time. Integrate() and ExtractMesh() run in parallel inside
// (config.num_threads, or the caller's TBB arena).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "core/status.hpp"
#include "core/triangle_mesh.hpp"
#include "volume/meshing.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

// What one Integrate() call did.
struct ScanStats {
    int echoes = 0;                // pixels with a return
    int no_returns = 0;            // pixels without
    int suppressed_multipath = 0;  // echoes rejected by raycast validation
    size_t fine_blocks = 0;        // 8^3 blocks updated voxel by voxel
    size_t coarse_blocks = 0;      // 8^3 free-space blocks updated as one tile
    size_t voxels_updated = 0;
    double seconds = 0.0;
};

struct VolumeStats {
    size_t scans = 0;              // integrated since creation or the last Rebuild()
    size_t tsdf_voxels = 0;        // observed TSDF voxels
    size_t occupancy_leaves = 0;   // 8^3 blocks held voxel by voxel
    size_t occupancy_tiles = 0;    // 8^3 free blocks held as one value
    size_t grid_memory_bytes = 0;  // the three trees
    size_t stored_scan_bytes = 0;  // scans kept for submaps
    size_t suppressed_multipath = 0;
};

class SonarVolume {
  public:
    // Fails when `config` or `sensor` is invalid, saying which field.
    [[nodiscard]] static Result<SonarVolume> Create(const VolumeConfig& config,
                                                    const SensorModel& sensor);
    // Reads a map written by Save(); the configuration comes from its metadata where stored.
    [[nodiscard]] static Result<SonarVolume> Load(const std::string& path,
                                                  const VolumeConfig& config = {});

    SonarVolume(SonarVolume&&) noexcept;
    SonarVolume& operator=(SonarVolume&&) noexcept;
    ~SonarVolume();

    // Integrates one range image (the sensor's size) taken at T_world_sonar into submap
    // `submap_id` (>= 0). Errors: no range image or wrong size, non-finite or improper pose,
    // negative submap id; the map is unchanged then.
    [[nodiscard]] Result<ScanStats> Integrate(const Scan& scan,
                                              const Eigen::Isometry3d& T_world_sonar,
                                              int submap_id = 0);

    // Keeps the scan in submap `submap_id` as Integrate() does, without fusing it: the next
    // Rebuild() fuses it (an offline dive fused once, at its final poses, instead of online and
    // again after loop closure). Needs config.keep_scans_for_submaps; Integrate()'s errors.
    [[nodiscard]] Status Store(const Scan& scan, const Eigen::Isometry3d& T_world_sonar,
                               int submap_id = 0);

    // Zero crossing of the TSDF, gated and scored (volume/meshing.hpp), with a per-vertex
    // "confidence" attribute.
    TriangleMesh ExtractMesh(const MeshOptions& options = {}) const;

    // Atomic .vdb with metadata (sonarmap version, voxel size, truncation, sensor).
    [[nodiscard]] Status Save(const std::string& path) const;

    // Submaps (header comment). Unknown ids are errors.
    std::vector<int> SubmapIds() const;
    [[nodiscard]] Result<Eigen::Isometry3d> SubmapPose(int submap_id) const;
    [[nodiscard]] Status MoveSubmap(int submap_id, const Eigen::Isometry3d& T_world_submap);
    [[nodiscard]] Status RemoveSubmap(int submap_id);
    // Re-fuses all stored scans at the current submap anchors. Fails when scans were not kept.
    [[nodiscard]] Status Rebuild();
    // MoveSubmap() then Rebuild().
    [[nodiscard]] Status ReintegrateSubmap(int submap_id, const Eigen::Isometry3d& T_world_submap);

    // The voxel containing p_world: TSDF (m), TSDF weight, occupancy log-odds (0 = unknown).
    struct Voxel {
        float tsdf_m = 0.0f, weight = 0.0f, log_odds = 0.0f;
    };
    Voxel VoxelAt(const Eigen::Vector3d& p_world) const;

    VolumeStats Stats() const;
    const VolumeConfig& config() const;
    const SensorModel& sensor() const;

  private:
    struct Impl;
    Result<std::vector<float>> Admit(const Scan& scan, const Eigen::Isometry3d& T_world_sonar,
                                     int submap_id);
    explicit SonarVolume(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace sonarmap::volume
