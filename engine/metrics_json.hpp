// The metrics as they appear in report.json and eval.json (the commands, engine::Pipeline and
// the bench harness): one writer of each object.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "engine/loop_metrics.hpp"
#include "engine/trajectory_metrics.hpp"

namespace sonarmap::engine {

inline nlohmann::json TrajectoryMetricsJson(const TrajectoryMetrics& m) {
    nlohmann::json j;
    j["path_length_m"] = m.path_length_m;
    j["rte_percent"] = m.rte_percent;
    j["rte_percent_by_length"] = m.rte_percent_by_length;
    j["ate_rmse_m"] = m.ate_rmse_m;
    j["ate_anchored_rmse_m"] = m.ate_anchored_rmse_m;
    j["z_rmse_m"] = m.z_rmse_m;
    j["end_point_error_m"] = m.end_point_error_m;
    return j;
}

// eval.json's "loops": the accepted loops of `file` (loops.csv) scored against the truth.
inline nlohmann::json LoopMetricsJson(const LoopMetrics& l, const std::string& file) {
    return {{"file", file},
            {"candidates", l.candidates},
            {"accepted", l.accepted},
            {"false", l.false_loops},
            {"false_translation_m", l.options.false_translation_m},
            {"false_rotation_deg", l.options.false_rotation_deg},
            {"max_translation_error_m", l.max_translation_error_m},
            {"median_translation_error_m", l.median_translation_error_m},
            {"max_rotation_error_deg", l.max_rotation_error_deg},
            {"median_rotation_error_deg", l.median_rotation_error_deg}};
}

}  // namespace sonarmap::engine
