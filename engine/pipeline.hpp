// engine::Pipeline: odometry -> keyframes -> loops -> pose graph -> volume for one dive, fed
// one sample at a time. Online, a vehicle pushes VIO poses (PushPrior), depth (PushDepth) and
// scans (PushScan) as they arrive; offline, RunDataset (engine/dataset_run.hpp) pushes a
// dataset's samples in the same order, so `sonarmap map` and an embedded pipeline are the same
// code and give the same trajectory.
//
// Per scan: the odometry registers it (frontend::Odometry with the aiding of the samples
// pushed so far, engine/sensor_aiding.hpp); a keyframe joins the pose graph, which searches
// and verifies loops for it and optimises on each accepted one (engine/loop_graph.hpp); the
// scan is integrated into the volume at its current corrected pose, into the submap of its
// keyframe (the last one at or before it).
//
// The map follows the graph through submaps: submap k holds the scans from keyframe k to the
// next one, stored relative to keyframe k's pose. After the graph moves, UpdateVolume() moves
// every submap to its keyframe's optimised pose and re-fuses the stored scans from empty grids
// (volume::SonarVolume::Rebuild), so a wall seen before and after a loop ends up once, not
// twice. Finish() runs the final optimisation and then UpdateVolume() (which leaves submaps
// that moved by less than a tenth of a voxel and 0.05 deg where they are, and re-fuses nothing
// when none moved more). Between a loop and the next
// UpdateVolume() the online mesh still shows the uncorrected submaps (or set
// PipelineConfig::update_volume_on_loop). Offline (`sonarmap map`), PipelineConfig::
// defer_volume keeps the scans unfused and Finish() fuses the dive once, at the final poses. Within
// a submap the scans move rigidly with their keyframe, whereas trajectory.tum interpolates the
// corrections of the keyframes around each scan (engine/loop_graph.hpp); with keyframes 1 m apart
// the two differ by a fraction of the correction between neighbouring keyframes.
//
// Offline, PipelineConfig::background_graph runs the keyframes' loop search and optimisation
// on another thread while the odometry registers the scans after them (the odometry does not
// depend on the graph), up to background_graph_queue keyframes behind (engine/graph_worker.hpp);
// the scans of a submap wait for their keyframe's update and are then fused exactly as without
// it, so results are the same, and the loop search no longer adds to the wall time when a core
// is free for it.
//
// Not thread-safe: one caller at a time. Errors are values; the pipeline never prints, it
// logs through the callback set with SetLogCallback.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backend/loop_closure.hpp"
#include "core/scan.hpp"
#include "core/status.hpp"
#include "core/trajectory.hpp"
#include "core/triangle_mesh.hpp"
#include "engine/odometry_run.hpp"
#include "engine/pipeline_config.hpp"
#include "frontend/keyframes.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::engine {

struct GeoOrigin;  // engine/georef.hpp

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2 };
// Called on the thread that called the pipeline; must not call back into it.
using LogCallback = std::function<void(LogLevel level, const std::string& message)>;

// What PushScan did with one scan.
struct PipelineStep {
    size_t scan_index = 0;                                            // 0, 1, 2, ... in push order
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();  // corrected, as of now
    Eigen::Isometry3d T_world_sonar_odometry = Eigen::Isometry3d::Identity();
    bool registered = false;  // see frontend::OdometryStep
    bool skipped = false;
    bool fallback = false;
    bool keyframe = false;
    int keyframe_index = -1;  // the submap the scan went into (-1: none yet)
    int loop_candidates = 0;  // tried for this keyframe (0 with PipelineConfig::background_graph)
    int loops_accepted = 0;
    bool integrated = false;  // into the volume (scans without a range image are not)
    int suppressed_multipath = 0;
};

struct PipelineSummary {
    OdometryRunSummary odometry;  // wall_s unused here
    size_t loop_candidates = 0;
    int loops_accepted = 0;  // in the graph at the end
    int loops_pruned = 0;    // accepted, then taken out again (engine/loop_graph.hpp)
    int optimizations = 0;
    // The VIO's heading drift rate the graph estimated (LoopGraph::YawRateBias; 0 when not).
    double vio_yaw_rate_bias_rad_s = 0.0;
    // The span factors' estimated sigma (LoopGraph::OdometrySpanSigma; 0 when none).
    double odometry_span_sigma_rad = 0.0;
    size_t integrated_scans = 0;
    size_t strided_out_scans = 0;  // not fused: PipelineConfig::volume_scan_stride
    size_t volume_rebuilds = 0;
    size_t suppressed_multipath = 0;
    // Stage times (steady clock, seconds, summed over the run). odometry.odometry_s holds the
    // whole of Odometry::Register, preprocess_s the Preprocess() part of it.
    double preprocess_s = 0.0;
    double search_verify_s = 0.0;  // loop search and verification (one call in the backend)
    double verify_s = 0.0;         // of search_verify_s: the candidates' verification (ICP)
    double optimize_s = 0.0;
    double integrate_s = 0.0;  // online integration and rebuilds
    double mesh_s = 0.0;       // the last ExtractMesh()
    // With PipelineConfig::background_graph: time the caller's thread waited for the graph, at
    // a full queue or for a query (the rest of search_verify_s and optimize_s ran alongside the
    // odometry).
    double graph_wait_s = 0.0;
    size_t volume_memory_bytes = 0;  // grids and stored scans
    bool finished = false;

    // Of search_verify_s, the rest around the verification: the distance scan and its rules.
    double search_s() const { return search_verify_s - verify_s; }
};

// Options of Save(): what report.json says about where the data came from.
struct SaveOptions {
    std::string dataset;  // a name or a folder, for the report
    // Ground truth T_world_sonar (borrowed, may be null): the report then holds the metrics of
    // the odometry and of the corrected trajectory (engine/trajectory_metrics.hpp).
    const Trajectory* T_world_sonar_truth = nullptr;
    double wall_s = 0.0;  // the caller's total time, for the real-time factor (0: not given)
    double cpu_s = 0.0;   // the process's CPU time (all threads) over the same span (0: not given)
    // Where the world frame is on Earth (borrowed, may be null): report.json's "origin" and a
    // sidecar mesh.georef.json next to mesh.ply (engine/georef.hpp).
    const GeoOrigin* origin = nullptr;
};

class Pipeline {
  public:
    // Fails when the configuration is not valid (PipelineConfig::IsValid), saying why.
    [[nodiscard]] static Result<Pipeline> Create(const PipelineConfig& config);

    Pipeline(Pipeline&&) noexcept;
    Pipeline& operator=(Pipeline&&) noexcept;
    ~Pipeline();

    void SetLogCallback(LogCallback callback);

    // A VIO sample: the camera's pose in the VIO's gravity-aligned odometry frame. Stamps
    // strictly increase; NaN or a non-rigid pose is an InvalidArgument naming the stamp.
    // Samples feed the scans pushed after them (engine/sensor_aiding.hpp: push the first
    // sample at or after a scan's stamp before the scan). Used in fusion mode for the motion
    // prior and gravity; in either mode for the first pose's attitude.
    [[nodiscard]] Status PushPrior(double stamp_s, const Eigen::Isometry3d& T_odom_camera);
    // A pressure depth sample (metres, positive down); same rules. Used when config.depth.
    [[nodiscard]] Status PushDepth(double stamp_s, double depth_m);
    // A gyro sample: the sonar's angular rate (rad/s, in the sonar frame); same rules, and a
    // non-finite rate is refused. Used for the rotation of scans without a VIO increment
    // (frontend::MotionPriorConfig's gyro_* keys).
    [[nodiscard]] Status PushGyro(double stamp_s, const Eigen::Vector3d& rate_rad_s);
    // One scan: a range image of the configured sensor size (ranges finite, >= 0, 0 = no
    // return) and/or points in the sonar frame (finite). Its stamp must be after the previous
    // scan's. The pipeline numbers scans itself (`scan.index` is replaced by the push order).
    // Errors name the scan's push index and stamp; a scan failing these checks leaves the
    // pipeline unchanged (a later failure inside the volume leaves the scan in the trajectory
    // but not in the map). After Finish() a scan is an InvalidArgument.
    [[nodiscard]] Result<PipelineStep> PushScan(Scan scan);

    // Moves the volume's submaps to the optimised keyframes and re-fuses them (header).
    [[nodiscard]] Status UpdateVolume();
    // Final optimisation, then UpdateVolume(). Once; later pushes are errors. A pipeline with
    // no scan cannot finish (InvalidArgument).
    [[nodiscard]] Status Finish();
    bool finished() const;

    size_t ScanCount() const;
    // The last scan's corrected pose; empty before the first scan.
    std::optional<Eigen::Isometry3d> CurrentPose() const;
    // Every scan's pose, corrected by the graph as optimised so far (after Finish(): final).
    Trajectory CorrectedTrajectory() const;
    // Every scan's odometry pose (before loops).
    const Trajectory& OdometryTrajectory() const;
    const std::vector<frontend::Keyframe>& keyframes() const;
    // T_world_keyframe, optimised so far (one per keyframe).
    std::vector<Eigen::Isometry3d> KeyframePoses() const;
    const std::vector<backend::LoopCandidate>& LoopCandidates() const;

    // The mesh of the volume as it is now (empty when the volume is off or has no scans).
    TriangleMesh ExtractMesh();
    // The volume (null when config.volume is off). Borrowed; valid while the pipeline is.
    const volume::SonarVolume* volume() const;

    PipelineSummary Summary() const;
    const PipelineConfig& config() const;

    // Writes into `out_dir` (created if needed), each file atomically: trajectory.tum
    // (corrected, every scan), odometry.tum, keyframes.csv (optimised), loops.csv and
    // report.json, and with the volume on mesh.ply and map.vdb. Call after Finish() for the
    // final map; before it, the files hold the state so far.
    // map.vdb (a few hundred MB for a long dive, compressed on one core: ~4.5 s for the 700 m
    // cave) is written on its own thread while the rest is. With `map_vdb_written` null, Save
    // waits for it. Otherwise Save returns once the other files are written (or one failed)
    // and *map_vdb_written is the pending write's status: the caller must wait on it before
    // the pipeline is used again or destroyed, as the write reads the volume.
    [[nodiscard]] Status Save(const std::string& out_dir, const SaveOptions& options = {},
                              std::future<Status>* map_vdb_written = nullptr);

  private:
    struct Impl;
    explicit Pipeline(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace sonarmap::engine
