// CSV outputs of the mapping commands: keyframes.csv and loops.csv.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "backend/loop_closure.hpp"
#include "core/status.hpp"
#include "frontend/keyframes.hpp"

namespace sonarmap::engine {

// index,timestamp_s,tx,ty,tz,qx,qy,qz,qw (quaternion x y z w, w >= 0): each keyframe's scan
// index and stamp with `T_world_keyframe` (same length), or its own pose when that is empty.
[[nodiscard]] Status WriteKeyframesCsv(const std::string& path,
                                       const std::vector<frontend::Keyframe>& keyframes,
                                       const std::vector<Eigen::Isometry3d>& T_world_keyframe = {});

// query,target,query_scan,target_scan,distance_m,accepted,reason,inlier_ratio,overlap,
// constraint_ratio,iterations,tx,ty,tz,qx,qy,qz,qw (the verified T_target_query),sigma_m,
// sigma_deg (the loop edge's largest standard deviations in translation and rotation, from the
// inverse of its information; empty when the candidate was never registered).
[[nodiscard]] Status WriteLoopsCsv(const std::string& path,
                                   const std::vector<frontend::Keyframe>& keyframes,
                                   const std::vector<backend::LoopCandidate>& candidates);

}  // namespace sonarmap::engine
