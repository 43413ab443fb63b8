#include "bench/harness/run_one.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>

#include "bench/peers/peers.hpp"
#include "engine/dataset_run.hpp"
#include "engine/eval_run.hpp"
#include "engine/mesh_metrics.hpp"
#include "engine/metrics_json.hpp"
#include "engine/pipeline.hpp"
#include "engine/trajectory_metrics.hpp"
#include "frontend/preprocess.hpp"
#include "io/dataset.hpp"
#include "io/tum.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::bench {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

double Since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

json TrajectoryJson(const engine::TrajectoryMetrics& m) {
    return {{"end_point_error_m", m.end_point_error_m},
            {"ate_rmse_m", m.ate_rmse_m},
            {"rte_percent", m.rte_percent},
            {"rte_segments", m.rte_segments},
            {"z_rmse_m", m.z_rmse_m},
            {"path_length_m", m.path_length_m},
            {"matched_poses", m.matched_poses}};
}

json MeshJson(const engine::MeshEvaluation& m) {
    return {{"vertices", m.vertices},
            {"accuracy_mean_m", m.mean_distance_m},
            {"accuracy_median_m", m.median_distance_m},
            {"accuracy_p95_m", m.p95_distance_m},
            {"completeness", m.completeness},
            {"direct_points", m.direct_points},
            {"ghost_survival", m.ghost_survival},
            {"ghost_points", m.ghost_points}};
}

// The "loops" object of eval.json (engine/metrics_json.hpp).
json LoopTruthJson(const engine::EvalReport& eval) {
    return engine::LoopMetricsJson(*eval.loops, eval.loops_file);
}

// Position error after the ATE's SE(3) alignment against distance along the true path, at
// most ~300 points: the curve of the report's error plot.
json ErrorCurve(const Trajectory& estimate, const Trajectory& truth,
                const engine::TrajectoryMetrics& m) {
    json curve = json::array();
    const size_t step = std::max<size_t>(1, estimate.size() / 300);
    double distance_m = 0.0;
    std::optional<Eigen::Vector3d> previous;
    for (size_t i = 0; i < estimate.size(); ++i) {
        const auto gt = truth.Nearest(estimate[i].stamp_s, 1e-3);
        if (!gt) continue;
        if (previous) distance_m += (gt->translation() - *previous).norm();
        previous = gt->translation();
        if (i % step != 0 && i + 1 != estimate.size()) continue;
        const Eigen::Vector3d e =
            m.T_truth_estimate_aligned * estimate[i].pose.translation() - gt->translation();
        curve.push_back({distance_m, e.norm()});
    }
    return curve;
}

engine::PipelineConfig PipelineConfigFor(const RunSpec& spec) {
    engine::PipelineConfig c;
    const bool fusion =
        spec.mode == Mode::kVio || spec.mode == Mode::kFusionOdom || spec.mode == Mode::kFusionPgo;
    c.mode = fusion ? engine::MapMode::kFusion : engine::MapMode::kSonar;
    c.odometry.use_sonar = spec.mode != Mode::kVio;
    c.loops = spec.mode == Mode::kSonarPgo || spec.mode == Mode::kFusionPgo;
    c.volume = ModeMaps(spec.mode);
    c.depth = spec.depth;
    c.odometry.prior.vio_scale_window_m = spec.vio_scale_window_m;
    c.volume_config.voxel_size_m = spec.voxel_m;
    c.volume_config.use_cones = spec.use_cones;
    c.volume_config.volumetric_multipath = spec.occupancy_gating;
    c.volume_config.raycast_validation = spec.raycast_validation;
    c.volume_config.validation_cylinders = spec.shape_prior;
    c.defer_volume = true;                                    // as `sonarmap map`
    c.background_graph = true;                                // as `sonarmap map`
    c.volume_scan_stride = engine::kOfflineVolumeScanStride;  // as `sonarmap map`
    return c;
}

json StagesJson(const engine::PipelineSummary& s) {
    return {{"preprocess", s.preprocess_s},
            {"odometry", s.odometry.odometry_s - s.preprocess_s},  // registration and local map
            {"loop_search_and_verification", s.search_verify_s},
            {"loop_search", s.search_s()},
            {"verification", s.verify_s},  // scan-to-submap ICP and Eq. (C)
            {"optimization", s.optimize_s},
            {"integration", s.integrate_s},
            {"meshing", s.mesh_s}};
}

Result<json> RunPipeline(const RunSpec& spec, const io::Dataset& dataset,
                         const std::string& run_dir) {
    const Clock::time_point start = Clock::now();
    Result<engine::Pipeline> pipeline =
        engine::Pipeline::Create(engine::ConfigForDataset(dataset, PipelineConfigFor(spec)));
    if (!pipeline.ok()) return pipeline.status();
    SONARMAP_RETURN_IF_ERROR(engine::RunDataset(dataset, &*pipeline));
    SONARMAP_RETURN_IF_ERROR(pipeline->Finish());
    const double map_wall_s = Since(start);  // what `map` reports: mapping and the final PGO
    const Result<Trajectory> truth = dataset.LoadGroundTruth();
    if (!truth.ok()) return truth.status();
    engine::SaveOptions save;
    save.dataset = dataset.directory();
    save.T_world_sonar_truth = &*truth;
    save.wall_s = map_wall_s;
    const Clock::time_point save_start = Clock::now();
    SONARMAP_RETURN_IF_ERROR(pipeline->Save(run_dir, save));  // meshes when the volume is on
    const double save_s = Since(save_start);

    engine::EvalOptions eval_options;
    eval_options.mesh = ModeMaps(spec.mode);
    const Result<engine::EvalReport> eval =
        engine::EvaluateRun(run_dir, dataset.directory(), eval_options);
    if (!eval.ok()) return eval.status();
    SONARMAP_RETURN_IF_ERROR(engine::WriteEvalJson(run_dir + "/eval.json", *eval));

    const engine::PipelineSummary s = pipeline->Summary();
    const Trajectory& odometry = pipeline->OdometryTrajectory();
    const double duration_s = odometry.size() > 1 ? odometry.EndS() - odometry.StartS() : 0.0;
    json j;
    j["scans"] = s.odometry.scans;
    j["keyframes"] = s.odometry.keyframes;
    j["dataset_duration_s"] = duration_s;
    j["map_wall_s"] = map_wall_s;
    j["save_and_mesh_s"] = save_s;
    j["scans_per_s"] = map_wall_s > 0.0 ? s.odometry.scans / map_wall_s : 0.0;
    j["real_time_factor"] = map_wall_s > 0.0 ? duration_s / map_wall_s : 0.0;
    j["stages_s"] = StagesJson(s);
    j["loop_candidates"] = s.loop_candidates;
    j["loops_accepted"] = s.loops_accepted;
    j["loops_pruned"] = s.loops_pruned;
    j["suppressed_multipath"] = s.suppressed_multipath;
    j["volume_memory_bytes"] = s.volume_memory_bytes;
    j["trajectory"] = TrajectoryJson(eval->trajectory);
    const auto odo = engine::EvaluateTrajectory(odometry, *truth);
    if (odo.ok()) j["odometry_trajectory"] = TrajectoryJson(*odo);
    if (eval->mesh) j["mesh"] = MeshJson(*eval->mesh);
    if (!eval->mesh_note.empty()) j["mesh_note"] = eval->mesh_note;
    if (eval->loops) j["loop_truth"] = LoopTruthJson(*eval);
    j["error_curve"] = ErrorCurve(pipeline->CorrectedTrajectory(), *truth, eval->trajectory);
    return j;
}

// The first `max_scans` scans with range images and their ground-truth poses.
Status LoadPosed(const io::Dataset& dataset, const Trajectory& truth, size_t max_scans,
                 PosedScans* out) {
    out->sensor = dataset.info().sensor;
    const size_t n = max_scans > 0 ? std::min(max_scans, dataset.ScanCount()) : dataset.ScanCount();
    for (size_t i = 0; i < n; ++i) {
        Result<Scan> scan = dataset.LoadScan(i);
        if (!scan.ok()) return scan.status();
        const auto pose = truth.Interpolate(scan->stamp_s);
        if (!pose || scan->range.empty()) continue;
        out->scans.push_back(std::move(scan).value());
        out->T_world_sonar.push_back(*pose);
    }
    if (out->scans.empty()) return InvalidArgument(dataset.directory() + ": no posed scans");
    return Status::Ok();
}

engine::MeshEvalOptions MeshOptionsFor(size_t scans) {
    engine::MeshEvalOptions o;
    o.scan_limit = scans;
    return o;
}

Result<json> RunVolumePeer(const RunSpec& spec, const io::Dataset& dataset,
                           const Trajectory& truth) {
    PosedScans data;
    SONARMAP_RETURN_IF_ERROR(LoadPosed(dataset, truth, spec.max_scans, &data));
    VolumePeerOutput out;
    if (spec.peer == "sonarmap_volume" || spec.peer == "thin_ray") {
        volume::VolumeConfig c;
        c.voxel_size_m = spec.voxel_m;
        c.keep_scans_for_submaps = false;
        if (spec.peer == "thin_ray") {  // VDBFusion-style: thin rays, TSDF band, no filters
            c.use_cones = false;
            c.carve = volume::CarveMode::kNone;
            c.volumetric_multipath = false;
            c.raycast_validation = false;
        }
        Result<volume::SonarVolume> v = volume::SonarVolume::Create(c, data.sensor);
        if (!v.ok()) return v.status();
        const Clock::time_point start = Clock::now();
        for (size_t i = 0; i < data.scans.size(); ++i) {
            const Result<volume::ScanStats> stats =
                v->Integrate(data.scans[i], data.T_world_sonar[i]);
            if (!stats.ok()) return stats.status();
        }
        out.integrate_s = Since(start);
        const Clock::time_point mesh_start = Clock::now();
        out.mesh = v->ExtractMesh();
        out.mesh_s = Since(mesh_start);
        const volume::VolumeStats stats = v->Stats();
        out.memory_bytes = stats.grid_memory_bytes;
        out.map_elements = stats.tsdf_voxels;
        out.version = SONARMAP_VERSION;
    } else if (spec.peer == "octomap") {
        Result<VolumePeerOutput> r = RunOctoMap(data, spec.voxel_m);
        if (!r.ok()) return r.status();
        out = std::move(r).value();
    } else if (spec.peer == "open3d_tsdf") {
        volume::VolumeConfig c;  // the same truncation as our TSDF
        c.voxel_size_m = spec.voxel_m;
        Result<VolumePeerOutput> r = RunOpen3dTsdf(data, spec.voxel_m, c.TruncationM());
        if (!r.ok()) return r.status();
        out = std::move(r).value();
    } else {
        return InvalidArgument("unknown volume peer '" + spec.peer + "'");
    }
    json j;
    j["scans"] = data.scans.size();
    j["integrate_s"] = out.integrate_s;
    j["mesh_s"] = out.mesh_s;
    j["scans_per_s"] = out.integrate_s > 0.0 ? data.scans.size() / out.integrate_s : 0.0;
    j["memory_bytes"] = out.memory_bytes;
    j["map_elements"] = out.map_elements;
    j["version"] = out.version;
    if (!out.mesh.empty()) {
        const Result<engine::MeshEvaluation> m =
            engine::EvaluateMesh(out.mesh, dataset, truth, MeshOptionsFor(data.scans.size()));
        if (!m.ok()) return m.status();
        j["mesh"] = MeshJson(*m);
    } else {
        j["mesh_note"] = "occupancy only: no surface to score";
    }
    return j;
}

Result<json> RunIcpPeer(const RunSpec& spec, const io::Dataset& dataset, const Trajectory& truth,
                        const std::string& run_dir) {
    const size_t n =
        spec.max_scans > 0 ? std::min(spec.max_scans, dataset.ScanCount()) : dataset.ScanCount();
    json j;
    Trajectory estimate;
    double register_s = 0.0;
    std::string version = SONARMAP_VERSION;
    if (spec.peer == "sonarmap_odometry") {
        engine::PipelineConfig c;  // Sonar Odom: constant-velocity prior, no loops, no volume
        c.loops = false;
        c.volume = false;
        Result<engine::Pipeline> p = engine::Pipeline::Create(engine::ConfigForDataset(dataset, c));
        if (!p.ok()) return p.status();
        SONARMAP_RETURN_IF_ERROR(engine::RunDataset(dataset, &*p, {}, n));
        const engine::PipelineSummary s = p->Summary();
        register_s = s.odometry.odometry_s - s.preprocess_s;
        estimate = p->OdometryTrajectory();
        j["mean_iterations"] = s.odometry.mean_iterations;
    } else {
        PointScans data;
        const frontend::PreprocessConfig preprocess;  // the points our odometry registers
        for (size_t i = 0; i < n; ++i) {
            const Result<Scan> scan = dataset.LoadScan(i);
            if (!scan.ok()) return scan.status();
            data.stamps_s.push_back(scan->stamp_s);
            data.points.push_back(frontend::Preprocess(*scan, dataset.info().sensor, preprocess));
        }
        Eigen::Isometry3d T_first = Eigen::Isometry3d::Identity();  // level, upright (ours)
        T_first.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
        const IcpOptions options;
        Result<IcpPeerOutput> r = spec.peer == "open3d_icp" ? RunOpen3dIcp(data, T_first, options)
                                  : spec.peer == "pcl_icp"
                                      ? RunPclIcp(data, T_first, options)
                                      : Result<IcpPeerOutput>(InvalidArgument(
                                            "unknown registration peer '" + spec.peer + "'"));
        if (!r.ok()) return r.status();
        register_s = r->register_s;
        estimate = std::move(r->T_world_sonar);
        version = r->version;
        j["max_correspondence_m"] = options.max_correspondence_m;
        j["max_iterations"] = options.max_iterations;
    }
    std::error_code ec;
    std::filesystem::create_directories(run_dir, ec);
    SONARMAP_RETURN_IF_ERROR(io::WriteTum(run_dir + "/trajectory.tum", estimate));
    const Result<engine::TrajectoryMetrics> m = engine::EvaluateTrajectory(estimate, truth);
    if (!m.ok()) return m.status();
    j["scans"] = estimate.size();
    j["register_s"] = register_s;
    j["scans_per_s"] = register_s > 0.0 ? estimate.size() / register_s : 0.0;
    j["version"] = version;
    j["trajectory"] = TrajectoryJson(*m);
    return j;
}

}  // namespace

Result<json> ScoreLoops(const std::string& run_dir, const std::string& dataset_dir) {
    engine::EvalOptions options;
    options.mesh = false;  // the mesh was scored when the run was made
    const Result<engine::EvalReport> eval = engine::EvaluateRun(run_dir, dataset_dir, options);
    if (!eval.ok()) return eval.status();
    if (!eval->loops) return NotFound(run_dir + "/loops.csv: not found");
    return LoopTruthJson(*eval);
}

Result<json> RunOne(const RunSpec& spec, const std::string& dataset_dir,
                    const std::string& run_dir) {
    const Result<io::Dataset> dataset = io::Dataset::Open(dataset_dir);
    if (!dataset.ok()) return dataset.status();
    if (spec.peer.empty()) return RunPipeline(spec, *dataset, run_dir);
    const Result<Trajectory> truth = dataset->LoadGroundTruth();
    if (!truth.ok()) return truth.status();
    if (IsVolumePeer(spec.peer)) return RunVolumePeer(spec, *dataset, *truth);
    return RunIcpPeer(spec, *dataset, *truth, run_dir);
}

}  // namespace sonarmap::bench
