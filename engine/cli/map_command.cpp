// sonarmap map DATASET|FILE.sonar --out DIR [--mode sonar|fusion] [--depth on|off]
//              [--gyro on|off] [--config FILE.yaml] [--graph-config FILE.yaml] [--voxel-m V]
//              [--no-loops]
//              [--no-volume] [--origin LAT,LON,ALT [--heading-deg H]]
//              [--volume-stride N] [--no-render] [--quiet]
// The dataset pushed through engine::Pipeline (engine/dataset_run.hpp), the same code an
// embedded pipeline runs online: odometry (sonar: constant-velocity prior; fusion: VIO prior),
// loop closure and the pose graph over keyframes, the volume in keyframe submaps that follow the
// optimised keyframes at the end (so walls are never doubled). Writes trajectory.tum
// (optimised), odometry.tum, keyframes.csv (optimised), loops.csv, mesh.ply, map.vdb,
// odometry_config.yaml (the odometry's settings, for --config) and report.json; with --origin
// also mesh.georef.json (engine/georef.hpp); then the pictures of
// `sonarmap render` (render_*.png) unless --no-render. A FILE.sonar recording is first
// converted into DIR/dataset (as `sonarmap convert` does), which is then mapped.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <future>
#include <memory>
#include <optional>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/cli/out_folder.hpp"
#include "engine/cli/progress.hpp"
#include "engine/cli/sonar_input.hpp"
#include "engine/dataset_run.hpp"
#include "engine/georef.hpp"
#include "engine/pipeline.hpp"
#include "engine/trajectory_metrics.hpp"
#include "frontend/config.hpp"
#include "io/dataset.hpp"

namespace sonarmap::cli {
namespace {

struct MapArgs {
    std::string dataset;
    std::string out_dir;
    std::string mode = "sonar";
    std::string depth = "off";
    std::string gyro = "on";
    std::string config_file;
    std::string graph_config_file;
    double voxel_m = 0.10;
    bool no_loops = false;
    bool no_volume = false;
    bool quiet = false;
    std::string origin;       // LAT,LON,ALT of world (0, 0, 0); empty: not georeferenced
    std::string heading_deg;  // of world +x, clockwise from north; empty: unknown
    bool no_render = false;
    int volume_stride = engine::kOfflineVolumeScanStride;  // PipelineConfig::volume_scan_stride
};

int Fail(const Status& status) {
    std::fprintf(stderr, "sonarmap map: %s\n", status.ToString().c_str());
    return kExitBadInput;
}

double Since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int RunMap(const MapArgs& args) {
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();  // process CPU time, all threads
    const Result<std::optional<engine::GeoOrigin>> origin =
        engine::GeoOriginFromArgs(args.origin, args.heading_deg);
    if (!origin.ok()) return Fail(origin.status());
    engine::PipelineConfig config;
    if (!args.config_file.empty()) {
        Result<frontend::OdometryConfig> loaded = frontend::LoadOdometryConfig(args.config_file);
        if (!loaded.ok()) return Fail(loaded.status());
        config.odometry = *loaded;
    }
    if (!args.graph_config_file.empty()) {
        Result<engine::LoopGraphConfig> loaded = engine::LoadGraphConfig(args.graph_config_file);
        if (!loaded.ok()) return Fail(loaded.status());
        config.graph = *loaded;
    }
    config.mode = args.mode == "fusion" ? engine::MapMode::kFusion : engine::MapMode::kSonar;
    config.depth = args.depth == "on";
    if (args.gyro == "off") {
        config.odometry.prior.gyro_in_vio_gaps = config.odometry.prior.gyro_without_vio = false;
    }
    config.loops = !args.no_loops;
    config.volume = !args.no_volume;
    config.volume_config.voxel_size_m = args.voxel_m;
    config.defer_volume = true;  // offline: the dive is fused once, at Finish's final poses
    config.volume_scan_stride = args.volume_stride;
    config.background_graph = true;  // loop search alongside the odometry: same results, sooner
    // The output folder first: a place that cannot be written fails now, not after the dive.
    Result<OutFolder> out_folder = OutFolder::Make(args.out_dir);
    if (!out_folder.ok()) return Fail(out_folder.status());
    // A .sonar recording is converted into OUT/dataset first, then mapped like any dataset.
    std::string dataset_dir = args.dataset;
    if (IsSonarFile(args.dataset)) {
        dataset_dir = args.out_dir + "/dataset";
        const Result<SonarConversion> converted =
            ConvertSonarRecording("map", args.dataset, dataset_dir, args.quiet);
        if (!converted.ok()) return Fail(converted.status());
    }
    const Result<io::Dataset> dataset = io::Dataset::Open(dataset_dir);
    if (!dataset.ok()) return Fail(dataset.status());
    // The ground truth (simulated dives) is read before the dive too: a damaged file is an
    // error now, not after the mapping.
    std::optional<Trajectory> truth;
    if (dataset->info().groundtruth) {
        Result<Trajectory> loaded = dataset->LoadGroundTruth();
        if (!loaded.ok()) return Fail(loaded.status());
        truth = std::move(loaded).value();
    }
    Result<engine::Pipeline> pipeline =
        engine::Pipeline::Create(engine::ConfigForDataset(*dataset, config));
    if (!pipeline.ok()) return Fail(pipeline.status());

    Progress progress("scans", ProgressWanted(args.quiet));
    const Status ran = engine::RunDataset(
        *dataset, &*pipeline, [&](size_t done, size_t total, const engine::PipelineStep&) {
            progress.Update(done, total);
        });
    progress.Finish();
    if (!ran.ok()) return Fail(ran);
    const Status finished = pipeline->Finish();
    if (!finished.ok()) return Fail(finished);

    engine::SaveOptions save;
    save.dataset = args.dataset;
    if (*origin) save.origin = &**origin;
    if (truth) save.T_world_sonar_truth = &*truth;
    save.wall_s = Since(start);  // mapping and the final optimisation; not meshing or writing
    save.cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    // map.vdb is still being written while the summary is printed and the pictures are drawn
    // (they read the other files); the command waits for it before it reports success.
    std::future<Status> map_vdb_written;
    const Status saved = pipeline->Save(args.out_dir, save, &map_vdb_written);
    const auto wait_for_map_vdb = [&map_vdb_written] {
        return map_vdb_written.valid() ? map_vdb_written.get() : Status::Ok();
    };
    if (!saved.ok()) {
        (void)wait_for_map_vdb();
        return Fail(saved);
    }

    const engine::PipelineSummary s = pipeline->Summary();
    const Trajectory& odometry = pipeline->OdometryTrajectory();
    const double duration_s = odometry.size() > 1 ? odometry.EndS() - odometry.StartS() : 0.0;
    std::printf("mapped %zu scans (%zu keyframes) in %.1f s (%.1fx real time, %.1f s CPU)\n",
                s.odometry.scans, s.odometry.keyframes, save.wall_s,
                save.wall_s > 0.0 ? duration_s / save.wall_s : 0.0, save.cpu_s);
    std::printf("  loops: %zu candidates, %d accepted (%d more pruned); %d optimisations\n",
                s.loop_candidates, s.loops_accepted, s.loops_pruned, s.optimizations);
    if (truth) {
        const auto before = engine::EvaluateTrajectory(odometry, *truth);
        const auto after = engine::EvaluateTrajectory(pipeline->CorrectedTrajectory(), *truth);
        if (before.ok() && after.ok()) {
            std::printf(
                "  end-point error %.3f m (odometry %.3f m), ATE %.3f m (odometry %.3f m)\n",
                after->end_point_error_m, before->end_point_error_m, after->ate_rmse_m,
                before->ate_rmse_m);
        }
    }
    std::printf("  outputs in %s (trajectory.tum, loops.csv%s, report.json)\n",
                args.out_dir.c_str(), args.no_volume ? "" : ", mesh.ply, map.vdb");
    if (!args.no_render) {
        // The outputs above are complete: pictures that fail are a warning, not a failed map.
        RenderRequest render;
        render.out_dir = args.out_dir;
        if (truth) render.truth = dataset_dir;
        render.quiet = args.quiet;
        RenderPictures("map: warning: no pictures", render);
    }
    const Status vdb_saved = wait_for_map_vdb();
    if (!vdb_saved.ok()) return Fail(vdb_saved);
    out_folder->Keep();
    return kExitOk;
}

}  // namespace

void AddMapCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<MapArgs>();
    CLI::App* sub = app.add_subcommand(
        "map", "Odometry, loop closure, pose graph and the volume: a dataset to a mapped dive");
    sub->add_option("dataset", args->dataset, "Dataset folder, or a FILE.sonar recording")
        ->required();
    sub->add_option("--out", args->out_dir, "Output folder")->required();
    sub->add_option("--mode", args->mode, "sonar (constant-velocity prior) or fusion (VIO prior)")
        ->check(CLI::IsMember({"sonar", "fusion"}))
        ->capture_default_str();
    sub->add_option("--depth", args->depth, "Depth term and depth factors: on or off")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    sub->add_option("--gyro", args->gyro,
                    "off: ignore the dataset's gyro.csv (on: where the prior.gyro_* keys say)")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    sub->add_option("--config", args->config_file, "Odometry configuration (YAML)");
    sub->add_option("--graph-config", args->graph_config_file,
                    "Pose graph weights and loop closure (YAML: odometry_sigma_m, loop_sigma_deg, "
                    "..., loop_closure: {search_radius_m, submap_window, ...})");
    sub->add_option("--voxel-m", args->voxel_m, "Voxel size in metres (0.02 .. 0.5)")
        ->capture_default_str();
    sub->add_flag("--no-loops", args->no_loops, "Odometry and graph without loop closure");
    sub->add_flag("--no-volume", args->no_volume, "Trajectory only: no mesh or map");
    sub->add_option(
           "--volume-stride", args->volume_stride,
           "Fuse each keyframe and every N-th scan after it into the volume (1 = every scan)")
        ->check(CLI::Range(1, 1000000).description("an integer from 1 to 1000000"))
        ->capture_default_str();
    AddGeoOriginOptions(sub, &args->origin, &args->heading_deg);
    sub->add_flag("--no-render", args->no_render,
                  "No pictures (render_*.png, as `sonarmap render` draws them)");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    commands->emplace_back(sub, [args] { return RunMap(*args); });
}

}  // namespace sonarmap::cli
