// Trajectory accuracy against ground truth: KITTI-style relative translation error (RTE),
// absolute trajectory error (ATE) after SE(3) Umeyama alignment and anchored at the first pose,
// z RMSE and end-point error. Both trajectories hold T_world_sonar; poses are matched by stamp.
//
// RTE (Geiger et al. 2012, the KITTI odometry devkit): for every start i (every `step_poses`-th
// pose) and each length L in 10, 20, ..., 100 m, j is the first pose with path length
// s_j - s_i >= L along the ground truth;
//   E_ij = (T_gt,i^-1 T_gt,j)^-1 (T_est,i^-1 T_est,j),   e = |translation(E_ij)| / L       (11)
// averaged over all (i, L), in percent. It does not depend on either world frame.
// ATE: p_gt ~ R p_est + t with (R, t) by Umeyama (1991) without scale, RMSE of the residuals;
// anchored: T_gt,0 T_est,0^-1 applied to the estimate instead.
// z RMSE: z_est - z_gt after removing the first pose's z offset. Meaningful when both world
// frames are gravity-aligned (z up), which the odometry's is when it starts from the VIO
// prior's gravity (docs/odometry.md).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/status.hpp"
#include "core/trajectory.hpp"

namespace sonarmap::engine {

struct TrajectoryMetrics {
    size_t matched_poses = 0;
    double path_length_m = 0.0;                  // of the ground truth over the matched poses
    double rte_percent = 0.0;                    // Eq. (11), all segment lengths averaged
    size_t rte_segments = 0;                     // (i, L) pairs averaged; 0 when the path is < 10 m
    std::vector<double> rte_percent_by_length;   // one per L = 10, 20, ... 100 m (0: none)
    std::vector<size_t> rte_segments_by_length;  // (i, L) pairs behind each of those
    double ate_rmse_m = 0.0;                     // after SE(3) Umeyama alignment
    double ate_anchored_rmse_m = 0.0;            // after aligning the first poses
    double z_rmse_m = 0.0;                       // after removing the first pose's z offset
    double end_point_error_m = 0.0;              // anchored, last pose
    // The two alignments above: estimate world -> ground-truth world.
    Eigen::Isometry3d T_truth_estimate_aligned = Eigen::Isometry3d::Identity();   // Umeyama
    Eigen::Isometry3d T_truth_estimate_anchored = Eigen::Isometry3d::Identity();  // first pose
};

// Matches `estimate` to `ground_truth` by stamp (within `max_stamp_offset_s`); fewer than 2
// matches is an InvalidArgument.
[[nodiscard]] Result<TrajectoryMetrics> EvaluateTrajectory(const Trajectory& estimate,
                                                           const Trajectory& ground_truth,
                                                           double max_stamp_offset_s = 1e-3,
                                                           size_t step_poses = 1);

}  // namespace sonarmap::engine
