// sonarmap map DATASET --out DIR [--mode sonar|fusion] [--depth on|off] [--config FILE.yaml]
//              [--voxel-m V] [--no-loops] [--no-volume] [--quiet]
// Odometry (sonar: constant-velocity prior; fusion: VIO prior), loop closure and the pose
// graph over keyframes, every scan's pose corrected, then the volume integrated once from the
// optimised poses (so walls are never doubled). Writes trajectory.tum (optimised),
// odometry.tum, keyframes.csv (optimised), loops.csv, mesh.ply, map.vdb and report.json.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/cli/metrics_json.hpp"
#include "engine/cli/progress.hpp"
#include "engine/integrate_run.hpp"
#include "engine/loop_graph.hpp"
#include "engine/odometry_run.hpp"
#include "engine/outputs.hpp"
#include "engine/trajectory_metrics.hpp"
#include "frontend/config.hpp"
#include "io/atomic_file.hpp"
#include "io/ply.hpp"
#include "io/tum.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::cli {
namespace {

struct MapArgs {
    std::string dataset;
    std::string out_dir;
    std::string mode = "sonar";
    std::string depth = "off";
    std::string config_file;
    double voxel_m = 0.10;
    bool no_loops = false;
    bool no_volume = false;
    bool quiet = false;
};

int Fail(const Status& status) {
    std::fprintf(stderr, "sonarmap map: %s\n", status.ToString().c_str());
    return kExitBadInput;
}

double Since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int RunMap(const MapArgs& args) {
    frontend::OdometryConfig odometry_config;
    if (!args.config_file.empty()) {
        Result<frontend::OdometryConfig> loaded = frontend::LoadOdometryConfig(args.config_file);
        if (!loaded.ok()) return Fail(loaded.status());
        odometry_config = *loaded;
    }
    odometry_config.prior.kind =
        args.mode == "fusion" ? frontend::PriorKind::kVio : frontend::PriorKind::kConstantVelocity;
    odometry_config.depth.enabled = args.depth == "on";
    const Result<io::Dataset> dataset = io::Dataset::Open(args.dataset);
    if (!dataset.ok()) return Fail(dataset.status());
    volume::VolumeConfig volume_config;
    volume_config.voxel_size_m = args.voxel_m;
    volume_config.keep_scans_for_submaps = false;  // integrated once, from the final poses
    Result<volume::SonarVolume> volume =
        volume::SonarVolume::Create(volume_config, dataset->info().sensor);
    if (!volume.ok()) return Fail(volume.status());
    std::error_code ec;
    std::filesystem::create_directories(args.out_dir, ec);
    if (ec) return Fail(IoError(args.out_dir + ": cannot create the folder: " + ec.message()));
    const std::string out = args.out_dir + "/";
    nlohmann::json report;
    report["dataset"] = args.dataset;
    report["mode"] = args.mode;
    report["depth"] = args.depth;
    const auto start = std::chrono::steady_clock::now();

    // 1. Odometry.
    Progress odometry_progress("scans (odometry)", ProgressWanted(args.quiet));
    Result<engine::OdometryRunResult> odometry = engine::RunOdometry(
        *dataset, odometry_config,
        [&](size_t done, size_t total) { odometry_progress.Update(done, total); });
    odometry_progress.Finish();
    if (!odometry.ok()) return Fail(odometry.status());

    // 2. Loops and the pose graph.
    std::vector<io::DepthSample> depth;
    double z_surface_m = 0.0;
    if (odometry_config.depth.enabled && dataset->info().depth) {
        Result<std::vector<io::DepthSample>> loaded = dataset->LoadDepth();
        if (!loaded.ok()) return Fail(loaded.status());
        depth = std::move(loaded).value();
        z_surface_m = dataset->info().depth->z_surface_m;
    }
    engine::LoopGraphConfig graph_config;
    graph_config.loops_enabled = !args.no_loops;
    graph_config.depth_factors = odometry_config.depth.enabled;
    Result<engine::LoopGraphResult> graph =
        engine::CloseLoops(*odometry, depth.empty() ? nullptr : &depth, z_surface_m, graph_config);
    if (!graph.ok()) return Fail(graph.status());

    Status written = io::WriteTum(out + "odometry.tum", odometry->T_world_sonar);
    if (written.ok()) written = io::WriteTum(out + "trajectory.tum", graph->T_world_sonar);
    if (written.ok()) {
        written = engine::WriteKeyframesCsv(out + "keyframes.csv", odometry->keyframes,
                                            graph->T_world_keyframe);
    }
    if (written.ok()) {
        written = engine::WriteLoopsCsv(out + "loops.csv", odometry->keyframes, graph->candidates);
    }
    if (!written.ok()) return Fail(written);

    // 3. The volume from the optimised poses.
    double integrate_s = 0.0, mesh_s = 0.0;
    if (!args.no_volume) {
        Progress volume_progress("scans (volume)", ProgressWanted(args.quiet));
        const auto integrate_start = std::chrono::steady_clock::now();
        const Result<engine::IntegrationSummary> integrated = engine::IntegrateDataset(
            *dataset, graph->T_world_sonar, "the optimised trajectory", &*volume, 0, {},
            [&](size_t done, size_t total) { volume_progress.Update(done, total); });
        volume_progress.Finish();
        if (!integrated.ok()) return Fail(integrated.status());
        integrate_s = Since(integrate_start);
        const auto mesh_start = std::chrono::steady_clock::now();
        const TriangleMesh mesh = volume->ExtractMesh();
        mesh_s = Since(mesh_start);
        written = io::WritePlyMesh(out + "mesh.ply", mesh);
        if (written.ok()) written = volume->Save(out + "map.vdb");
        if (!written.ok()) return Fail(written);
        report["mesh_vertices"] = mesh.vertices.size();
        report["mesh_triangles"] = mesh.triangles.size();
    }

    const double wall_s = Since(start);
    const engine::OdometryRunSummary& s = odometry->summary;
    report["scans"] = s.scans;
    report["keyframes"] = s.keyframes;
    report["loop_candidates"] = graph->candidates.size();
    report["loops_accepted"] = graph->accepted;
    report["optimizations"] = graph->optimizations;
    report["timings_s"] = {{"odometry", s.odometry_s},
                           {"loop_search_and_verification", graph->search_verify_s},
                           {"optimization", graph->optimize_s},
                           {"integration", integrate_s},
                           {"meshing", mesh_s},
                           {"total", wall_s}};
    const double duration_s =
        odometry->T_world_sonar.size() > 1
            ? odometry->T_world_sonar.EndS() - odometry->T_world_sonar.StartS()
            : 0.0;
    report["real_time_factor"] = wall_s > 0.0 ? duration_s / wall_s : 0.0;
    if (dataset->info().groundtruth) {
        const Result<Trajectory> truth = dataset->LoadGroundTruth();
        if (!truth.ok()) return Fail(truth.status());
        const auto before = engine::EvaluateTrajectory(odometry->T_world_sonar, *truth);
        const auto after = engine::EvaluateTrajectory(graph->T_world_sonar, *truth);
        if (before.ok()) report["odometry_metrics"] = TrajectoryMetricsJson(*before);
        if (after.ok()) report["trajectory_metrics"] = TrajectoryMetricsJson(*after);
    }
    written = io::WriteFileAtomically(out + "report.json", report.dump(2) + "\n");
    if (!written.ok()) return Fail(written);
    std::printf("mapped %zu scans (%zu keyframes) in %.1f s (%.1fx real time)\n", s.scans,
                s.keyframes, wall_s, report["real_time_factor"].get<double>());
    std::printf("  loops: %zu candidates, %d accepted; %d optimisations\n",
                graph->candidates.size(), graph->accepted, graph->optimizations);
    if (report.contains("trajectory_metrics")) {
        std::printf("  end-point error %.3f m (odometry %.3f m), ATE %.3f m (odometry %.3f m)\n",
                    report["trajectory_metrics"]["end_point_error_m"].get<double>(),
                    report["odometry_metrics"]["end_point_error_m"].get<double>(),
                    report["trajectory_metrics"]["ate_rmse_m"].get<double>(),
                    report["odometry_metrics"]["ate_rmse_m"].get<double>());
    }
    std::printf("  outputs in %s (trajectory.tum, loops.csv%s, report.json)\n",
                args.out_dir.c_str(), args.no_volume ? "" : ", mesh.ply, map.vdb");
    return kExitOk;
}

}  // namespace

void AddMapCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<MapArgs>();
    CLI::App* sub = app.add_subcommand(
        "map", "Odometry, loop closure, pose graph and the volume: a dataset to a mapped dive");
    sub->add_option("dataset", args->dataset, "Dataset folder")->required();
    sub->add_option("--out", args->out_dir, "Output folder")->required();
    sub->add_option("--mode", args->mode, "sonar (constant-velocity prior) or fusion (VIO prior)")
        ->check(CLI::IsMember({"sonar", "fusion"}))
        ->capture_default_str();
    sub->add_option("--depth", args->depth, "Depth term and depth factors: on or off")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    sub->add_option("--config", args->config_file, "Odometry configuration (YAML)");
    sub->add_option("--voxel-m", args->voxel_m, "Voxel size in metres (0.02 .. 0.5)")
        ->capture_default_str();
    sub->add_flag("--no-loops", args->no_loops, "Odometry and graph without loop closure");
    sub->add_flag("--no-volume", args->no_volume, "Trajectory only: no mesh or map");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    commands->emplace_back(sub, [args] { return RunMap(*args); });
}

}  // namespace sonarmap::cli
