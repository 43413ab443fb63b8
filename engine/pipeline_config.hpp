// Configuration of engine::Pipeline: the parts of each component bundled in one plain struct,
// with the few switches users change (mode, depth, loops, volume) on top. The switches win
// over the sub-configs' own fields (odometry.prior.kind, odometry.depth.enabled,
// graph.depth_factors, graph.loops_enabled), so a YAML odometry config cannot contradict the
// command line.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "core/sensor_model.hpp"
#include "engine/loop_graph.hpp"
#include "frontend/config.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::engine {

enum class MapMode {
    kSonar,   // "Sonar PGO": constant-velocity prior, sonar odometry, loops
    kFusion,  // "Fusion PGO": VIO prior (PushPrior), sonar odometry, loops
};

struct PipelineConfig {
    MapMode mode = MapMode::kSonar;
    bool depth = false;  // pressure depth (PushDepth) in the odometry and as graph factors
    bool loops = true;   // loop search and verification; the graph is optimised either way
    bool volume = true;  // integrate the volume (mesh, map.vdb); false: trajectory only

    SensorModel sensor;  // the range images' geometry; scans of another size are errors
    // Camera -> sonar extrinsic of the VIO prior: p_sonar = T_sonar_camera p_camera.
    Eigen::Isometry3d T_sonar_camera = Eigen::Isometry3d::Identity();
    double z_surface_m = 0.0;  // z_world = z_surface_m - depth_m (depth positive down)

    frontend::OdometryConfig odometry;
    LoopGraphConfig graph;
    volume::VolumeConfig volume_config;
    // After each accepted loop, move the volume's submaps to the optimised keyframes and
    // re-fuse them (Pipeline::UpdateVolume), so the online mesh never shows doubled walls.
    // Costs a re-integration of the whole dive per loop; off, the map follows at Finish().
    bool update_volume_on_loop = false;
    // Offline: keep the scans (in their submaps) without fusing them, and fuse the whole dive
    // once at Finish(), at the final poses: one integration instead of the online one plus the
    // re-fusion after loop closure; the same map (Finish re-fuses the stored scans from empty
    // grids either way). The mesh stays empty until Finish() (or an UpdateVolume() call).
    // `sonarmap map` turns it on; an embedded, online pipeline leaves it off.
    bool defer_volume = false;
    // Runs each keyframe's graph update (loop search, verification, optimisation) on another
    // thread while the odometry registers the scans after it; a keyframe's scans wait for its
    // update and are then fused at its correction, so the trajectory, the loops and the map are
    // the ones the pipeline gives without it. What changes is when: PushScan reports
    // T_world_sonar corrected as of the last update finished (0 loop candidates and loops
    // accepted on the step), the scans join the volume and logs come once their keyframe's
    // update has finished. The read-only queries (CurrentPose, CorrectedTrajectory, Summary,
    // ...) wait for the updates queued. Not with update_volume_on_loop. `sonarmap map` turns it
    // on.
    bool background_graph = false;
    // With background_graph: how many keyframes' updates may be unfinished (queued or running)
    // before a new keyframe waits (engine/graph_worker.hpp). 1 waits for the previous
    // keyframe's update at each keyframe. A loop's verification and optimisation take far
    // longer than the odometry between two keyframes; a queue absorbs those bursts. Each
    // keyframe behind holds its submap's scans in memory (about 15 scans at 1 m between
    // keyframes, 80 kB each at 256 x 64 with strength): 16 is about 20 MB. Results are the same
    // for any value.
    int background_graph_queue = 16;
    // Fuses every volume_scan_stride-th scan of a submap, counted from the keyframe that opens
    // it (always fused: its pose anchors the submap); the scans between still feed the odometry
    // and the trajectory. 1 = every scan. At 5 Hz and ~0.3 m/s consecutive scans are ~6 cm
    // apart, under a voxel, and integration is most of `sonarmap map`'s time (docs/volume.md).
    // 1 here, as an embedded pipeline fuses scans as they come; offline runs use
    // kOfflineVolumeScanStride.
    int volume_scan_stride = 1;

    // Applies the switches above to the sub-configs.
    frontend::OdometryConfig EffectiveOdometry() const;
    LoopGraphConfig EffectiveGraph() const;
    volume::VolumeConfig EffectiveVolume() const;

    // Says which field is wrong (sensor, extrinsic, z_surface, or a sub-config).
    [[nodiscard]] bool IsValid(std::string* why) const;
};

const char* MapModeName(MapMode mode);

// volume_scan_stride of the offline runs (`sonarmap map`, the benchmark harness), where the
// volume is fused at the end and its time is most of the run's. Fusion PGO, seed 1, stride 1 ->
// 3: cave700 225 -> 123 s (9.5x -> 17.4x real time), mesh 0.0662 -> 0.0669 m; cavern 0.0144
// -> 0.0145 m; pier 0.0342 -> 0.0323 m; container 0.0401 -> 0.0415 m (docs/benchmarks.md,
// "Session 17").
inline constexpr int kOfflineVolumeScanStride = 3;

// Reads a pipeline configuration file (YAML; every key optional, defaults as above):
//   mode: sonar | fusion          depth: false       loops: true        volume: true
//   voxel_size_m: 0.10            z_surface_m: 0.0       volume_scan_stride: 1
//   T_sonar_camera: [tx, ty, tz, qx, qy, qz, qw]      (metres; quaternion x y z w)
//   sensor: {width: 256, height: 64, fov_horizontal_deg: 90, fov_vertical_deg: 40,
//            range_min_m: 0.3, range_max_m: 15, rate_hz: 5}
//   odometry_config: odometry.yaml   (frontend::LoadOdometryConfig; relative to this file)
//   graph: {odometry_sigma_m: 0.02, odometry_sigma_per_m: 0.01, odometry_sigma_deg: 0.2,
//           odometry_sigma_deg_per_m: 0.1, odometry_sigma_m_per_unaided: 0,
//           odometry_sigma_deg_per_unaided: 0, loop_information_from_icp: true,
//           loop_sigma_m: 0.05, loop_sigma_deg: 3.0, depth_sigma_m: 0.03,
//           vio_rotation_sigma_deg: 0, vio_rotation_sigma_deg_per_sqrt_s: 0,
//           vio_yaw_rate_bias_sigma_deg_per_min: 0, odometry_span_keyframes: 0,
//           odometry_span_sigma_min_deg: 0, tilt_sigma_deg: 0.02, loop_closure: {...}}
//     loop_closure holds backend::LoopClosureConfig's fields by their names (defaults and
//     meaning there), e.g. {search_radius_m: 8, min_keyframe_gap: 30, min_time_gap_s: 60,
//     submap_window: 10, query_window_keyframes: 6, voxel_sizes_m: [0.5, 0.25],
//     min_inlier_ratio: 0.6, refine_surfaces: false,
//     hold_lone_loops_without_gravity: true}; not gravity_aligned_keyframes, which the mode sets.
// A missing file is NotFound; malformed YAML, unknown keys and bad values are ParseError or
// InvalidArgument naming the file and the key.
[[nodiscard]] Result<PipelineConfig> LoadPipelineConfig(const std::string& path);

// The pose graph's weights alone, as the `graph:` section of a pipeline config holds them but at
// the root (`sonarmap map --graph-config`): `odometry_sigma_m: 0.02`, ... over the defaults.
[[nodiscard]] Result<LoopGraphConfig> LoadGraphConfig(const std::string& path);

}  // namespace sonarmap::engine
