// The trajectory metrics as they appear in report.json (the commands and engine::Pipeline).
#pragma once

#include <nlohmann/json.hpp>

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

}  // namespace sonarmap::engine
