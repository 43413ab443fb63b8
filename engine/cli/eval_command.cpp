// sonarmap eval OUT_DIR --truth DATASET [--json FILE] [--trajectory FILE.tum] [--no-mesh]
//               [--mesh-align se3|anchored|none] [--rte-step N] [--quiet]
// Scores what map / odometry / integrate wrote into OUT_DIR against the dataset's ground truth
// (engine/eval_run.hpp; every figure is defined in docs/metrics.md). Prints a short table and
// writes OUT_DIR/eval.json (or --json FILE), atomically.
#include <cstdio>
#include <memory>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/cli/progress.hpp"
#include "engine/eval_run.hpp"

namespace sonarmap::cli {
namespace {

struct EvalArgs {
    std::string out_dir;
    std::string dataset;
    std::string json_file;
    std::string trajectory;
    std::string mesh_align = "se3";
    size_t rte_step = 1;
    bool no_mesh = false;
    bool quiet = false;
};

int Fail(const Status& status) {
    std::fprintf(stderr, "sonarmap eval: %s\n", status.ToString().c_str());
    return kExitBadInput;
}

void PrintTable(const engine::EvalReport& r, const std::string& json_path) {
    const engine::TrajectoryMetrics& t = r.trajectory;
    std::printf("eval of %s against %s: %zu of %zu poses matched, %.1f m of true path\n",
                r.estimate_file.c_str(), r.truth_file.c_str(), t.matched_poses, r.estimate_poses,
                t.path_length_m);
    std::printf("  ATE          %.4f m SE(3)-aligned, %.4f m anchored at the first pose\n",
                t.ate_rmse_m, t.ate_anchored_rmse_m);
    if (t.rte_segments > 0) {
        std::printf("  RTE          %.3f %% over %zu segments;", t.rte_percent, t.rte_segments);
        for (size_t k = 0; k < t.rte_percent_by_length.size(); ++k) {
            if (t.rte_segments_by_length[k] == 0) continue;
            std::printf(" %zu m %.2f %%", 10 * (k + 1), t.rte_percent_by_length[k]);
        }
        std::printf("\n");
    } else {
        std::printf("  RTE          none: the true path is shorter than 10 m\n");
    }
    std::printf("  end point    %.4f m (anchored), z RMSE %.4f m\n", t.end_point_error_m,
                t.z_rmse_m);
    if (r.mesh) {
        const engine::MeshEvaluation& m = *r.mesh;
        std::printf(
            "  mesh         accuracy mean %.4f m, median %.4f m, p95 %.4f m over %zu vertices "
            "(alignment: %s)\n",
            m.mean_distance_m, m.median_distance_m, m.p95_distance_m, m.vertices,
            engine::MeshAlignmentName(r.mesh_alignment));
        std::printf("               completeness %.1f %% of %zu true points", 100 * m.completeness,
                    m.direct_points);
        if (m.ghost_points > 0) {
            std::printf(", ghost survival %.1f %% of %zu ghosts\n", 100 * m.ghost_survival,
                        m.ghost_points);
        } else {
            std::printf(", no ghost echoes in the labels\n");
        }
    }
    if (r.loops) {
        const engine::LoopMetrics& l = *r.loops;
        std::printf(
            "  loops        %zu accepted of %zu candidates, %zu false (> %.2g m or > %.2g deg "
            "off the truth)",
            l.accepted, l.candidates, l.false_loops, l.options.false_translation_m,
            l.options.false_rotation_deg);
        if (l.accepted > 0) {
            std::printf("; error max %.3f m / %.2f deg, median %.3f m / %.2f deg",
                        l.max_translation_error_m, l.max_rotation_error_deg,
                        l.median_translation_error_m, l.median_rotation_error_deg);
        }
        std::printf("\n");
    }
    if (!r.mesh_note.empty()) std::printf("  note         %s\n", r.mesh_note.c_str());
    std::printf("  written      %s\n", json_path.c_str());
}

int RunEval(const EvalArgs& args) {
    engine::EvalOptions options;
    options.trajectory = args.trajectory;
    options.mesh = !args.no_mesh;
    options.rte_step_poses = args.rte_step;
    options.mesh_alignment = args.mesh_align == "none"       ? engine::MeshAlignment::kNone
                             : args.mesh_align == "anchored" ? engine::MeshAlignment::kAnchored
                                                             : engine::MeshAlignment::kSe3;
    if (args.rte_step < 1) return Fail(InvalidArgument("--rte-step must be >= 1"));
    Progress progress("scans scored", ProgressWanted(args.quiet));
    const Result<engine::EvalReport> report =
        engine::EvaluateRun(args.out_dir, args.dataset, options,
                            [&](size_t done, size_t total) { progress.Update(done, total); });
    progress.Finish();
    if (!report.ok()) return Fail(report.status());
    const std::string json_path =
        args.json_file.empty() ? args.out_dir + "/eval.json" : args.json_file;
    const Status written = engine::WriteEvalJson(json_path, *report);
    if (!written.ok()) return Fail(written);
    PrintTable(*report, json_path);
    return kExitOk;
}

}  // namespace

void AddEvalCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<EvalArgs>();
    CLI::App* sub = app.add_subcommand(
        "eval", "Score a run's trajectory and mesh against a simulated dataset's ground truth");
    sub->add_option("out_dir", args->out_dir, "Output folder of map, odometry or integrate")
        ->required();
    sub->add_option("--truth", args->dataset, "Dataset folder with groundtruth.tum (simulated)")
        ->required();
    sub->add_option("--json", args->json_file, "Where to write the figures (OUT_DIR/eval.json)");
    sub->add_option("--trajectory", args->trajectory,
                    "Estimated T_world_sonar (TUM) instead of OUT_DIR/trajectory.tum or "
                    "odometry.tum (integrate folders: the poses they were made from)");
    sub->add_flag("--no-mesh", args->no_mesh, "Trajectory metrics only, even with a mesh.ply");
    sub->add_option("--mesh-align", args->mesh_align,
                    "Mesh into the true world by: se3 (the ATE alignment), anchored (first "
                    "pose), none (already there)")
        ->check(CLI::IsMember({"se3", "anchored", "none"}))
        ->capture_default_str();
    sub->add_option("--rte-step", args->rte_step, "RTE segments start at every N-th pose")
        ->capture_default_str();
    sub->add_flag("--quiet", args->quiet, "No progress line");
    commands->emplace_back(sub, [args] { return RunEval(*args); });
}

}  // namespace sonarmap::cli
