// The back half of `sonarmap map`: keyframes from an odometry run become a pose graph, loops
// are searched and verified keyframe by keyframe in time order (as they would be online), the
// graph is optimised on every accepted loop and once at the end, and every scan's pose is
// corrected by the optimised keyframes around it.
//
// Odometry edge between consecutive keyframes a, b, d = distance travelled between them:
//   sigma_t = odometry_sigma_m + odometry_sigma_per_m d,
//   sigma_r = odometry_sigma_deg + odometry_sigma_deg_per_m d       (diagonal information)
// Loop edges: the ICP Hessian's information (or loop_sigma_m / loop_sigma_deg) under the pose
// graph's robust loss.
// Depth factors (optional) on each keyframe: z = z_surface - depth(t), depth_sigma_m.
// Scan poses: with C_k = T_opt,k T_odo,k^-1 the correction of keyframe k, a scan at time t
// between keyframes a and b gets T(t) = Interp(C_a, C_b, (t - t_a) / (t_b - t_a)) T_odo(t).
#pragma once

#include <vector>

#include "backend/loop_closure.hpp"
#include "backend/pose_graph.hpp"
#include "core/trajectory.hpp"
#include "engine/odometry_run.hpp"
#include "io/dataset.hpp"

namespace sonarmap::engine {

struct LoopGraphConfig {
    bool loops_enabled = true;
    backend::LoopClosureConfig loops;
    backend::PoseGraphOptions graph;
    double odometry_sigma_m = 0.02;      // per edge, plus per metre travelled:
    double odometry_sigma_per_m = 0.01;  // 1 %: the odometry's drift
    double odometry_sigma_deg = 0.2;
    double odometry_sigma_deg_per_m = 0.1;
    // Loop edges weighted by the verification's ICP Hessian (backend::LoopInformation), or
    // by the fixed sigmas below.
    bool loop_information_from_icp = true;
    double loop_sigma_m = 0.05;   // a verified scan-to-submap match
    double loop_sigma_deg = 3.0;  // verification fixes roll about a tunnel axis poorly
    bool depth_factors = false;
    double depth_sigma_m = 0.03;  // the sensor's 2 cm noise and some margin
};

struct LoopGraphResult {
    std::vector<Eigen::Isometry3d> T_world_keyframe;  // optimised
    std::vector<backend::LoopCandidate> candidates;   // every candidate tried, in order
    int accepted = 0;
    int optimizations = 0;
    double search_verify_s = 0.0;
    double optimize_s = 0.0;
    Trajectory T_world_sonar;  // every scan, corrected
};

// `depth` may be null (no depth factors). Loops need min_keyframe_gap > submap_window.
[[nodiscard]] Result<LoopGraphResult> CloseLoops(const OdometryRunResult& odometry,
                                                 const std::vector<io::DepthSample>* depth,
                                                 double z_surface_m, const LoopGraphConfig& config);

}  // namespace sonarmap::engine
