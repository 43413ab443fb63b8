// sonarmap odometry DATASET --out DIR [--prior none|vio] [--depth on|off] [--sonar on|off]
//                   [--gyro on|off] [--config FILE.yaml] [--quiet]
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/cli/out_folder.hpp"
#include "engine/cli/progress.hpp"
#include "engine/config_json.hpp"
#include "engine/metrics_json.hpp"
#include "engine/odometry_run.hpp"
#include "engine/outputs.hpp"
#include "engine/trajectory_metrics.hpp"
#include "frontend/config.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "io/dataset.hpp"
#include "io/tum.hpp"

namespace sonarmap::cli {
namespace {

struct OdometryArgs {
    std::string dataset;
    std::string out_dir;
    std::string prior = "none";
    std::string depth = "off";
    std::string sonar = "on";
    std::string gyro = "on";
    std::string config_file;
    bool quiet = false;
};

int Fail(const Status& status) {
    std::fprintf(stderr, "sonarmap odometry: %s\n", status.ToString().c_str());
    return kExitBadInput;
}

int RunOdometryCommand(const OdometryArgs& args) {
    frontend::OdometryConfig config;
    if (!args.config_file.empty()) {
        Result<frontend::OdometryConfig> loaded = frontend::LoadOdometryConfig(args.config_file);
        if (!loaded.ok()) return Fail(loaded.status());
        config = *loaded;
    }
    config.prior.kind =
        args.prior == "vio" ? frontend::PriorKind::kVio : frontend::PriorKind::kConstantVelocity;
    config.depth.enabled = args.depth == "on";
    config.use_sonar = args.sonar == "on";
    if (args.gyro == "off") config.prior.gyro_in_vio_gaps = config.prior.gyro_without_vio = false;
    if (!config.use_sonar && config.prior.kind != frontend::PriorKind::kVio) {
        return Fail(InvalidArgument("--sonar off needs --prior vio (there is nothing else)"));
    }
    const Result<io::Dataset> dataset = io::Dataset::Open(args.dataset);
    if (!dataset.ok()) return Fail(dataset.status());
    // The ground truth (simulated dives) is read first: a damaged file is an error now, not
    // after the run.
    std::optional<Trajectory> truth;
    if (dataset->info().groundtruth) {
        Result<Trajectory> loaded = dataset->LoadGroundTruth();
        if (!loaded.ok()) return Fail(loaded.status());
        truth = std::move(loaded).value();
    }
    Result<OutFolder> out_folder = OutFolder::Make(args.out_dir);
    if (!out_folder.ok()) return Fail(out_folder.status());

    Progress progress("scans", ProgressWanted(args.quiet));
    Result<engine::OdometryRunResult> run = engine::RunOdometry(
        *dataset, config, [&](size_t done, size_t total) { progress.Update(done, total); });
    progress.Finish();
    if (!run.ok()) return Fail(run.status());
    const engine::OdometryRunSummary& s = run->summary;

    nlohmann::json j;
    j["dataset"] = args.dataset;
    j["prior"] = args.prior;
    j["depth"] = args.depth;
    j["sonar"] = args.sonar;
    j["gyro"] = args.gyro;
    j["scans"] = s.scans;
    j["registered"] = s.registered;
    j["skipped"] = s.skipped;
    j["fallbacks"] = s.fallbacks;
    j["gyro_scans"] = s.gyro_scans;
    j["depth_levelings"] = s.levelings;
    j["keyframes"] = s.keyframes;
    j["mean_icp_iterations"] = s.mean_iterations;
    j["mean_points_per_scan"] = s.mean_points;
    j["final_threshold_m"] = s.final_threshold_m;
    j["final_vio_scale"] = s.final_vio_scale;
    j["odometry_s"] = s.odometry_s;
    j["wall_s"] = s.wall_s;
    j["scans_per_s"] = s.scans_per_s;
    j["config"] = engine::OdometryConfigJson(config);  // as odometry_config.yaml
    if (truth) {
        const auto metrics = engine::EvaluateTrajectory(run->T_world_sonar, *truth);
        if (metrics.ok()) j["groundtruth"] = engine::TrajectoryMetricsJson(*metrics);
    }
    const std::string out = args.out_dir + "/";
    Status written = io::WriteTum(out + "odometry.tum", run->T_world_sonar);
    if (written.ok()) written = engine::WriteKeyframesCsv(out + "keyframes.csv", run->keyframes);
    if (written.ok()) {
        written = io::WriteFileAtomically(out + "odometry_config.yaml",
                                          frontend::OdometryConfigYaml(config));
    }
    if (written.ok()) written = io::WriteFileAtomically(out + "report.json", j.dump(2) + "\n");
    if (!written.ok()) return Fail(written);
    std::printf(
        "odometry of %zu scans (%zu registered, %zu skipped, %zu VIO fallbacks, %zu gyro)\n"
        "  %.1f scans/s, %.1f points/scan, %.2f ICP iterations, threshold %.3f m\n",
        s.scans, s.registered, s.skipped, s.fallbacks, s.gyro_scans, s.scans_per_s, s.mean_points,
        s.mean_iterations, s.final_threshold_m);
    if (j.contains("groundtruth")) {
        std::printf("  RTE %.3f %%, ATE %.3f m, z RMSE %.3f m over %.1f m\n",
                    j["groundtruth"]["rte_percent"].get<double>(),
                    j["groundtruth"]["ate_rmse_m"].get<double>(),
                    j["groundtruth"]["z_rmse_m"].get<double>(),
                    j["groundtruth"]["path_length_m"].get<double>());
    }
    out_folder->Keep();
    return kExitOk;
}

}  // namespace

void AddOdometryCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<OdometryArgs>();
    CLI::App* sub = app.add_subcommand(
        "odometry", "Sonar odometry (ICP with motion priors and depth) over a dataset folder");
    sub->add_option("dataset", args->dataset, "Dataset folder")->required();
    sub->add_option("--out", args->out_dir,
                    "Folder for odometry.tum, keyframes.csv, odometry_config.yaml, report.json")
        ->required();
    sub->add_option("--prior", args->prior, "Motion prior: none (constant velocity) or vio")
        ->check(CLI::IsMember({"none", "vio"}))
        ->capture_default_str();
    sub->add_option("--depth", args->depth, "Pressure-depth constraint on z")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    sub->add_option("--sonar", args->sonar, "off: poses from the VIO prior alone (a baseline)")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    sub->add_option("--gyro", args->gyro,
                    "off: ignore the dataset's gyro.csv (on: where the prior.gyro_* keys say)")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    sub->add_option("--config", args->config_file, "Odometry config YAML (docs/odometry.md)");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    commands->emplace_back(sub, [args] { return RunOdometryCommand(*args); });
}

}  // namespace sonarmap::cli
