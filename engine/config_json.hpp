// A run's settings as report.json records them, in the keys the config files take, so that a
// run can be repeated from its report: report.json's "config" -> "graph" is a graph config
// (`sonarmap map --graph-config`; JSON is YAML) that loads back to the same settings, and
// "config" -> "odometry" an odometry config (`--config`), also written as odometry_config.yaml.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/loop_graph.hpp"
#include "frontend/config.hpp"

namespace sonarmap::engine {

// Every key LoadGraphConfig reads, `loop_closure` included, at `graph`'s values. The switches
// the command line sets (loops, depth factors, gravity-aligned keyframes) are not among them.
nlohmann::json GraphConfigJson(const LoopGraphConfig& graph);

// Every key LoadOdometryConfig reads, by section ({"map": {"voxel_size_m": 0.15}, ...}), at
// `odometry`'s values (frontend::OdometryConfigEntries). The prior's kind is the command
// line's (--prior, --mode) and not among them.
nlohmann::json OdometryConfigJson(const frontend::OdometryConfig& odometry);

}  // namespace sonarmap::engine
