// Pipeline::Save: the files of `sonarmap map` from the pipeline's public state.
#include <cmath>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>
#include <system_error>

#include "engine/config_json.hpp"
#include "engine/georef.hpp"
#include "engine/metrics_json.hpp"
#include "engine/outputs.hpp"
#include "engine/pipeline.hpp"
#include "engine/trajectory_metrics.hpp"
#include "io/atomic_file.hpp"
#include "io/ply.hpp"
#include "io/tum.hpp"

namespace sonarmap::engine {

Status Pipeline::Save(const std::string& out_dir, const SaveOptions& options,
                      std::future<Status>* map_vdb_written) {
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec) return IoError(out_dir + ": cannot create the folder: " + ec.message());
    const std::string out = out_dir + "/";
    // map.vdb is written while the rest is: the grids are only read, here and by the meshing.
    // Without `map_vdb_written`, a failed write below still waits for it (the future's
    // destructor).
    std::future<Status> vdb_saved;
    if (volume() != nullptr) {
        const auto write = [this, path = out + "map.vdb"] { return volume()->Save(path); };
        try {
            vdb_saved = std::async(std::launch::async, write);
        } catch (const std::system_error&) {  // no thread to be had: write it here instead
            std::promise<Status> written;
            written.set_value(write());
            vdb_saved = written.get_future();
        }
    }
    if (map_vdb_written != nullptr) *map_vdb_written = std::move(vdb_saved);  // theirs to wait
    const Trajectory corrected = CorrectedTrajectory();
    SONARMAP_RETURN_IF_ERROR(io::WriteTum(out + "odometry.tum", OdometryTrajectory()));
    SONARMAP_RETURN_IF_ERROR(io::WriteTum(out + "trajectory.tum", corrected));
    SONARMAP_RETURN_IF_ERROR(
        WriteKeyframesCsv(out + "keyframes.csv", keyframes(), KeyframePoses()));
    SONARMAP_RETURN_IF_ERROR(WriteLoopsCsv(out + "loops.csv", keyframes(), LoopCandidates()));

    const PipelineConfig& config = this->config();
    nlohmann::json report;
    report["dataset"] = options.dataset;
    report["mode"] = MapModeName(config.mode);
    report["depth"] = config.depth ? "on" : "off";
    report["finished"] = finished();
    // The run's settings beside the mode and depth above; "graph" loads back with
    // --graph-config, "odometry" (also odometry_config.yaml) with --config
    // (engine/config_json.hpp).
    const frontend::OdometryConfig odometry_config = config.EffectiveOdometry();
    report["config"] = {{"loops", config.loops},
                        {"volume", config.volume},
                        {"voxel_size_m", config.volume_config.voxel_size_m},
                        {"graph", GraphConfigJson(config.graph)},
                        {"odometry", OdometryConfigJson(odometry_config)}};
    SONARMAP_RETURN_IF_ERROR(io::WriteFileAtomically(
        out + "odometry_config.yaml", frontend::OdometryConfigYaml(odometry_config)));
    if (options.origin != nullptr) report["origin"] = GeoOriginJson(*options.origin);
    if (volume() != nullptr) {
        const TriangleMesh mesh = ExtractMesh();
        SONARMAP_RETURN_IF_ERROR(io::WritePlyMesh(out + "mesh.ply", mesh));
        SONARMAP_RETURN_IF_ERROR(UpdateGeorefSidecar(out + "mesh.ply", options.origin));
        report["mesh_vertices"] = mesh.vertices.size();
        report["mesh_triangles"] = mesh.triangles.size();
    }
    const PipelineSummary s = Summary();
    report["scans"] = s.odometry.scans;
    report["keyframes"] = s.odometry.keyframes;
    nlohmann::json& odometry_report = report["odometry"];
    odometry_report["registered"] = s.odometry.registered;
    odometry_report["skipped"] = s.odometry.skipped;
    odometry_report["vio_fallbacks"] = s.odometry.fallbacks;
    odometry_report["gyro_scans"] = s.odometry.gyro_scans;
    odometry_report["depth_levelings"] = s.odometry.levelings;
    odometry_report["mean_iterations"] = s.odometry.mean_iterations;
    odometry_report["mean_points"] = s.odometry.mean_points;
    odometry_report["final_vio_scale"] = s.odometry.final_vio_scale;
    report["loop_candidates"] = s.loop_candidates;
    report["loops_accepted"] = s.loops_accepted;
    report["loops_pruned"] = s.loops_pruned;
    report["optimizations"] = s.optimizations;
    report["vio_yaw_rate_bias_deg_per_min"] = s.vio_yaw_rate_bias_rad_s * 180.0 / M_PI * 60.0;
    report["odometry_span_sigma_deg"] = s.odometry_span_sigma_rad * 180.0 / M_PI;
    report["volume"] = {{"integrated_scans", s.integrated_scans},
                        {"scan_stride", config.volume_scan_stride},
                        {"strided_out_scans", s.strided_out_scans},
                        {"rebuilds", s.volume_rebuilds},
                        {"suppressed_multipath", s.suppressed_multipath},
                        {"memory_bytes", s.volume_memory_bytes}};
    report["timings_s"] = {{"preprocess", s.preprocess_s},
                           {"odometry", s.odometry.odometry_s},
                           {"loop_search_and_verification", s.search_verify_s},
                           {"loop_search", s.search_s()},
                           {"verification", s.verify_s},
                           {"optimization", s.optimize_s},
                           {"integration", s.integrate_s},
                           {"meshing", s.mesh_s},
                           {"graph_wait", s.graph_wait_s},
                           {"total", options.wall_s},
                           {"total_cpu", options.cpu_s}};
    const Trajectory& odometry = OdometryTrajectory();
    const double duration_s = odometry.size() > 1 ? odometry.EndS() - odometry.StartS() : 0.0;
    report["real_time_factor"] = options.wall_s > 0.0 ? duration_s / options.wall_s : 0.0;
    if (options.T_world_sonar_truth != nullptr && !odometry.empty()) {
        const auto before = EvaluateTrajectory(odometry, *options.T_world_sonar_truth);
        const auto after = EvaluateTrajectory(corrected, *options.T_world_sonar_truth);
        if (before.ok()) report["odometry_metrics"] = TrajectoryMetricsJson(*before);
        if (after.ok()) report["trajectory_metrics"] = TrajectoryMetricsJson(*after);
    }
    SONARMAP_RETURN_IF_ERROR(io::WriteFileAtomically(out + "report.json", report.dump(2) + "\n"));
    return vdb_saved.valid() ? vdb_saved.get() : Status::Ok();
}

}  // namespace sonarmap::engine
