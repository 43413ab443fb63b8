// sonarmap simulate --scene NAME --seed N --out DIR [--duration-s S] [--length-m L]
//                   [--subrays WxH] [--quiet]
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/cli/progress.hpp"
#include "io/atomic_file.hpp"
#include "sim/simulate.hpp"

namespace sonarmap::cli {
namespace {

// CLI11's NonNegativeNumber prints the whole double range on failure; say it plainly.
const CLI::Validator kNotNegative(
    [](std::string& text) -> std::string {
        try {
            size_t used = 0;
            const double value = std::stod(text, &used);
            if (used == text.size() && value >= 0.0 && std::isfinite(value)) return "";
        } catch (const std::exception&) {
        }
        return "'" + text + "' must be a number >= 0";
    },
    "NUMBER >= 0");

// "WxH": the footprint's sub-rays across yaw x across pitch, each 1..9 ("1x1": one ray a beam).
bool ParseSubrays(const std::string& text, int* across_yaw, int* across_pitch) {
    int w = 0, h = 0;
    char x = 0, rest = 0;
    if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || x != 'x') return false;
    if (w < 1 || w > 9 || h < 1 || h > 9) return false;
    *across_yaw = w;
    *across_pitch = h;
    return true;
}

struct SimulateArgs {
    sim::SimulateOptions options;
    std::string out_dir;
    bool quiet = false;
};

nlohmann::json SummaryJson(const sim::SimulateSummary& s) {
    nlohmann::json j;
    j["scene"] = s.scene;
    j["seed"] = s.seed;
    j["scans"] = s.scans;
    j["duration_s"] = s.duration_s;
    j["route_length_m"] = s.route_length_m;
    j["triangles"] = s.triangles;
    j["pixels"] = s.labels.total();
    j["fraction_no_return"] = s.Fraction(s.labels.none);
    j["fraction_direct"] = s.Fraction(s.labels.direct);
    j["fraction_multipath"] = s.Fraction(s.labels.multipath);
    j["fraction_noise"] = s.Fraction(s.labels.noise);
    j["vio_failures"] = s.vio_failures;
    j["prior_samples"] = s.prior_samples;
    j["depth_samples"] = s.depth_samples;
    j["gyro_samples"] = s.gyro_samples;
    j["wall_s"] = s.wall_s;
    j["scans_per_s"] = s.scans_per_s;
    j["bytes"] = s.bytes_written;
    return j;
}

nlohmann::json SonarJson(const sim::SonarSimConfig& sonar) {
    nlohmann::json j;
    j["subrays_horizontal"] = sonar.subrays_horizontal;
    j["subrays_vertical"] = sonar.subrays_vertical;
    return j;
}

int RunSimulate(const SimulateArgs& args) {
    Progress progress("scans", ProgressWanted(args.quiet));
    const Result<sim::SimulateSummary> summary =
        sim::Simulate(args.options, args.out_dir,
                      [&](size_t done, size_t total) { progress.Update(done, total); });
    progress.Finish();
    if (!summary.ok()) {
        std::fprintf(stderr, "sonarmap simulate: %s\n", summary.status().ToString().c_str());
        return kExitBadInput;
    }
    const sim::SimulateSummary& s = *summary;
    nlohmann::json j = SummaryJson(s);
    j["sonar"] = SonarJson(args.options.sonar);
    // Written beside the dataset (not part of the format): what this run measured.
    const Status written =
        io::WriteFileAtomically(args.out_dir + "/simulation.json", j.dump(2) + "\n");
    if (!written.ok()) {
        std::fprintf(stderr, "sonarmap simulate: %s\n", written.ToString().c_str());
        return kExitBadInput;
    }
    std::printf(
        "simulated %s (seed %llu) into %s\n"
        "  %zu scans over %.1f s, route %.1f m, scene %zu triangles\n"
        "  pixels: %.1f%% no return, %.1f%% direct, %.2f%% multipath, %.2f%% noise\n"
        "  prior: %zu VIO samples, %d tracking failures; depth: %zu samples; gyro: %zu samples\n"
        "  %.1f s wall, %.1f scans/s, %.1f MB written\n",
        s.scene.c_str(), static_cast<unsigned long long>(s.seed), args.out_dir.c_str(), s.scans,
        s.duration_s, s.route_length_m, s.triangles, 100.0 * s.Fraction(s.labels.none),
        100.0 * s.Fraction(s.labels.direct), 100.0 * s.Fraction(s.labels.multipath),
        100.0 * s.Fraction(s.labels.noise), s.prior_samples, s.vio_failures, s.depth_samples,
        s.gyro_samples, s.wall_s, s.scans_per_s, s.bytes_written / 1e6);
    return kExitOk;
}

}  // namespace

void AddSimulateCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<SimulateArgs>();
    CLI::App* sub = app.add_subcommand(
        "simulate", "Simulate a Sonar 3D-15 dive through a scene into a dataset folder");
    std::string scenes;
    for (const std::string& name : sim::SceneNames()) scenes += (scenes.empty() ? "" : ", ") + name;
    sub->add_option("--scene", args->options.scene, "Scene: " + scenes)
        ->check(CLI::IsMember(sim::SceneNames()))
        ->capture_default_str();
    sub->add_option("--seed", args->options.seed, "Random seed (same seed, same bytes)")
        ->capture_default_str();
    sub->add_option("--out", args->out_dir, "Dataset folder to write")->required();
    sub->add_option("--duration-s", args->options.duration_s,
                    "Stop after this many seconds of the route (0 = whole route)")
        ->check(kNotNegative);
    sub->add_option("--length-m", args->options.length_m,
                    "Total route length in metres (0 = the scene's default)")
        ->check(kNotNegative);
    sub->add_option_function<std::string>(
           "--subrays",
           [args](const std::string& text) {
               sim::SonarSimConfig& sonar = args->options.sonar;
               if (!ParseSubrays(text, &sonar.subrays_horizontal, &sonar.subrays_vertical)) {
                   throw CLI::ValidationError("--subrays",
                                              "'" + text + "' must be WxH, each 1..9 (e.g. 3x5)");
               }
           },
           "Footprint sub-rays across yaw x pitch (default 3x5; 1x1: one ray a beam, no footprint)")
        ->type_name("WxH");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    commands->emplace_back(sub, [args] { return RunSimulate(*args); });
}

}  // namespace sonarmap::cli
