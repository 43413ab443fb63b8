// A pose graph over keyframe poses T_world_node, solved with Ceres.
//
// Relative-pose edge a -> b with measurement T_ab (= T_world_a^-1 T_world_b when perfect):
//   e_p = R_a^T (p_b - p_a) - p_ab                      (translation, metres, frame a)
//   e_q = 2 vec(q_ab^-1 (q_a^-1 q_b))                    (small-angle rotation, radians)
//   r   = S [e_p; e_q],   S^T S = Omega (the 6 x 6 information of [e_p; e_q])
// S must be the *upper* Cholesky factor U of Omega = L L^T = U^T U, so that r^T r =
// e^T Omega e. (Ceres' pose_graph_3d example takes L, which gives e^T L L^T e only when Omega
// is diagonal.) Loop edges carry a robust loss so a wrong loop is down-weighted: Huber first
// (convex, so a good loop far off after a long drift still pulls), then Cauchy from there.
// Depth factor on node i:  r = (z_i - z_measured) / sigma_z.
// Tilt factor on node i:   r = (R_i^T e_z - u_measured) / sigma   (3 residuals; u a unit
// vector: the world's up in the node's frame, from gravity; yaw about e_z leaves it unchanged)
// Rotation factor a -> b (a relative rotation R_ab alone, e.g. the odometry's over a span of
// keyframes):  r = 2 vec(q_ab^-1 (q_a^-1 q_b)) / sigma   (3 residuals)
// VIO rotation factor a -> b (the VIO's rotation R_ab over dt seconds, its heading drifting at a
// yaw rate beta about the world's vertical that the graph estimates, one for the whole graph):
// a VIO whose heading psi drifts, R_vio,k = Rz(psi_k) R_k, measures
//   R_a^T Rz(psi_b - psi_a) R_b = R_ab Exp((psi_b - psi_a) u_b),   u_b = R_b^T e_z,
// so with psi_b - psi_a = beta dt + noise
//   e = 2 vec((R_ab,vio Exp(-beta dt u_b))^-1 (q_a^-1 q_b)),   r = e / sigma      (3 residuals)
// and beta has the prior r_beta = beta / sigma_beta (SetYawRateBiasPrior; without one beta
// stays 0). The yaw rate is in rad/s; the sign follows the world's z (up).
// Quaternions are stored Eigen-style (x, y, z, w) on Ceres' EigenQuaternionManifold.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace sonarmap::backend {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Diagonal information from standard deviations of translation (m) and rotation (rad).
Matrix6d InformationFromSigmas(double sigma_translation_m, double sigma_rotation_rad);

struct PoseGraphOptions {
    double loop_loss_scale = 3.0;  // Huber/Cauchy scale on whitened loop residuals (sigmas)
    int max_iterations = 100;
    double function_tolerance = 1e-9;
    int num_threads = 1;  // Ceres threads; the caller owns the machine's budget
};

struct PoseGraphSummary {
    int iterations = 0;
    double initial_cost = 0.0;
    double final_cost = 0.0;
    double solve_s = 0.0;
    bool converged = false;
    std::string report;  // Ceres' one-line summary
};

class PoseGraph {
  public:
    PoseGraph();
    ~PoseGraph();
    PoseGraph(const PoseGraph&) = delete;
    PoseGraph& operator=(const PoseGraph&) = delete;

    // Adds a node with its initial pose; returns its id (0, 1, 2, ...). Node 0 is held fixed.
    int AddNode(const Eigen::Isometry3d& T_world_node);
    size_t NodeCount() const;
    Eigen::Isometry3d NodePose(int id) const;
    void SetNodePose(int id, const Eigen::Isometry3d& T_world_node);

    // Edges: T_a_b measured, `information` of [e_p; e_q] (symmetric positive definite).
    [[nodiscard]] Status AddOdometryEdge(int a, int b, const Eigen::Isometry3d& T_a_b,
                                         const Matrix6d& information);
    [[nodiscard]] Status AddLoopEdge(int a, int b, const Eigen::Isometry3d& T_a_b,
                                     const Matrix6d& information);
    // z_world of node `id` measured with standard deviation sigma_m (pressure depth).
    [[nodiscard]] Status AddDepthFactor(int id, double z_world_m, double sigma_m);
    // The world's up measured in node `id`'s frame (unit length; normalised here), standard
    // deviation sigma_rad of its direction (roll and pitch from gravity).
    [[nodiscard]] Status AddTiltFactor(int id, const Eigen::Vector3d& up_in_node, double sigma_rad);
    // The rotation R_a_b alone measured, standard deviation sigma_rad (header).
    [[nodiscard]] Status AddRotationFactor(int a, int b, const Eigen::Matrix3d& R_a_b,
                                           double sigma_rad);
    size_t RotationFactorCount() const;  // added so far (the indices are 0, 1, ...)
    // A new sigma for rotation factor `index` (positive, finite), for the next Optimize.
    [[nodiscard]] Status SetRotationFactorSigma(size_t index, double sigma_rad);
    // The VIO's rotation R_a_b measured over dt_s seconds, standard deviation sigma_rad (header).
    [[nodiscard]] Status AddVioRotationFactor(int a, int b, const Eigen::Matrix3d& R_a_b,
                                              double dt_s, double sigma_rad);
    // Estimate the VIO factors' heading drift rate beta with this prior sigma (rad/s; 0: beta
    // held at 0, the default). YawRateBias() is the estimate after Optimize.
    [[nodiscard]] Status SetYawRateBiasPrior(double sigma_rad_s);
    double YawRateBias() const;
    size_t LoopEdgeCount() const;  // added so far, taken out or not (the ids are 0, 1, ...)

    // Loop edge `loop_index` at the current poses: E = T_ab^-1 (T_world_a^-1 T_world_b), the
    // translation and rotation by which the graph misses the measurement.
    struct LoopResidual {
        double translation_m = 0.0;
        double rotation_deg = 0.0;
    };
    LoopResidual LoopEdgeResidual(size_t loop_index) const;
    // The loop edge in the graph whose residual scores worst above 1, where the score is
    // max(rotation_deg / max_rotation_deg, translation_m / max_translation_m) and a limit of 0
    // leaves its term out; none when every loop scores 1 or less.
    std::optional<size_t> WorstLoopOver(double max_rotation_deg, double max_translation_m) const;
    // Takes loop edge `loop_index` out of the graph (the later optimisations leave it out; its
    // id stays taken). False when there is no such loop edge in the graph.
    bool RemoveLoopEdge(size_t loop_index);
    bool LoopEdgeInGraph(size_t loop_index) const;

    [[nodiscard]] Result<PoseGraphSummary> Optimize(const PoseGraphOptions& options);

    // Whitened residual norm of loop edge i at the current poses (in sigmas).
    double LoopResidualSigmas(size_t loop_index) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace sonarmap::backend
