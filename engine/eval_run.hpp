// Scoring a finished run against a simulated dataset's ground truth: the loop behind
// `sonarmap eval OUT_DIR --truth DATASET` (docs/metrics.md defines every figure).
//
// The estimate is OUT_DIR/trajectory.tum (what `map` optimised), else OUT_DIR/odometry.tum
// (`odometry`), or the file named in EvalOptions::trajectory (`integrate` writes none). It is
// matched by stamp to DATASET/groundtruth.tum and scored by engine/trajectory_metrics.hpp.
// When OUT_DIR/mesh.ply exists, it is moved into the ground-truth world by the trajectory's
// alignment (the estimate's world frame is not the truth's: docs/odometry.md) and scored by
// engine/mesh_metrics.hpp against DATASET/groundtruth_mesh.ply and DATASET/labels/, over the
// scans the run mapped. Without a mesh only the trajectory is scored, and the report says why.
// When OUT_DIR/loops.csv exists (map writes it), every accepted loop's relative pose is scored
// against the truth's (engine/loop_metrics.hpp: false loops, the issue-5 rule).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "core/status.hpp"
#include "engine/loop_metrics.hpp"
#include "engine/mesh_metrics.hpp"
#include "engine/trajectory_metrics.hpp"

namespace sonarmap::engine {

// How the estimate's world is mapped into the ground truth's before the mesh is scored.
enum class MeshAlignment {
    kSe3,       // the Umeyama alignment of the ATE (falls back to kAnchored on a straight path)
    kAnchored,  // the first poses made equal: T_gt,0 T_est,0^-1
    kNone,      // the mesh is already in the ground-truth world (e.g. integrated from it)
};
const char* MeshAlignmentName(MeshAlignment alignment);

struct EvalOptions {
    std::string trajectory;            // estimate TUM; empty: OUT_DIR/trajectory|odometry.tum
    double max_stamp_offset_s = 1e-3;  // an estimate pose matches the truth pose this close
    size_t rte_step_poses = 1;         // RTE segment starts: every n-th matched pose
    bool mesh = true;                  // false: trajectory only, even when there is a mesh
    MeshAlignment mesh_alignment = MeshAlignment::kSe3;
    MeshEvalOptions mesh_options;  // strides, radii, cap (scan_limit is set from the run)
    // Ratio of the second to the first singular value of the true positions' spread below
    // which the path counts as a straight line (its roll about the line is not observable).
    double straight_path_ratio = 1e-3;
    LoopErrorOptions loop_options;  // when a loop counts as false
};

struct EvalReport {
    std::string out_dir, dataset;
    std::string estimate_file, truth_file;  // the two TUM files compared
    size_t estimate_poses = 0, truth_poses = 0;
    TrajectoryMetrics trajectory;
    size_t rte_step_poses = 1;
    double max_stamp_offset_s = 0.0;

    std::string mesh_file;                               // empty when no mesh was scored
    std::optional<MeshEvaluation> mesh;                  // empty: trajectory metrics only
    std::string mesh_note;                               // why there is no mesh score, or a caveat
    MeshAlignment mesh_alignment = MeshAlignment::kSe3;  // the one applied
    Eigen::Isometry3d T_truth_estimate = Eigen::Isometry3d::Identity();  // applied to the mesh
    // The first scans scored (MeshEvalOptions::scan_limit): those up to the estimate's last
    // stamp, and no more than OUT_DIR/report.json's "scans" (what map or integrate mapped).
    size_t mesh_scans = 0;
    MeshEvalOptions mesh_options;  // as used

    std::string loops_file;            // empty when there is no loops.csv
    std::optional<LoopMetrics> loops;  // accepted loops against the truth
};

// Reads and scores; every missing or malformed file is an error naming it. `progress` (may be
// empty) gets (scans evaluated, scans to evaluate) of the mesh evaluation.
[[nodiscard]] Result<EvalReport> EvaluateRun(
    const std::string& out_dir, const std::string& dataset_dir, const EvalOptions& options = {},
    const std::function<void(size_t done, size_t total)>& progress = {});

// eval.json (docs/metrics.md), pretty-printed.
std::string EvalReportJsonText(const EvalReport& report);

// Writes EvalReportJsonText to `path` atomically.
[[nodiscard]] Status WriteEvalJson(const std::string& path, const EvalReport& report);

}  // namespace sonarmap::engine
