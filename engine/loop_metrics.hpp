// Accepted loops against the ground truth: how far each verified relative pose T_target_query
// (loops.csv of `sonarmap map`) is from the true one, and how many are false. Issue 5's rule: a
// loop whose relative pose is more than 0.5 m or 2 deg off the truth counts as false.
// docs/metrics.md defines the figures; `sonarmap eval` and the benchmark harness report them.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "core/trajectory.hpp"

namespace sonarmap::engine {

struct LoopErrorOptions {
    double false_translation_m = 0.5;  // more than this off the truth: a false loop
    double false_rotation_deg = 2.0;   // or more than this
    double max_stamp_offset_s = 1e-3;  // a scan's stamp matches a ground-truth pose this close
};

struct LoopError {
    size_t query_scan = 0, target_scan = 0;  // scan indices of the dataset
    double translation_error_m = 0.0;        // |t_est - t_true| of T_target_query
    double rotation_error_deg = 0.0;         // angle of R_true^T R_est
    bool is_false = false;
};

struct LoopMetrics {
    size_t candidates = 0;  // rows of loops.csv
    size_t accepted = 0;
    size_t false_loops = 0;
    // Over the accepted loops (0 when there are none).
    double max_translation_error_m = 0.0, median_translation_error_m = 0.0;
    double max_rotation_error_deg = 0.0, median_rotation_error_deg = 0.0;
    LoopErrorOptions options;
    std::vector<LoopError> loops;  // one per accepted loop, in file order
};

// Scores `loops_csv` against `truth`, matched at the stamps of the scans it names
// (`scan_stamps_s[i]` is scan i's stamp). A scan index out of range, a stamp without a
// ground-truth pose, a malformed row or a zero quaternion is an error naming the file and line.
[[nodiscard]] Result<LoopMetrics> EvaluateLoops(const std::string& loops_csv,
                                                const std::vector<double>& scan_stamps_s,
                                                const Trajectory& truth,
                                                const LoopErrorOptions& options = {});

}  // namespace sonarmap::engine
