// Point-to-point ICP against the local map: Gauss-Newton on SE(3) with a Geman-McClure kernel
// (KISS-ICP, Vizzo et al. 2023, Eqs. (5)-(7)), plus an optional pressure-depth residual.
//
// Residual of source point p (sonar frame) and its map neighbour q (world frame), with the
// current estimate T = T_world_sonar and a left perturbation T <- Exp(dx) T, dx = (rho, phi):
//   r_i = T p_i - q_i,      J_i = [ I_3 , -[T p_i]_x ]                                 (1)
// or, with config.point_to_plane, against q_i's voxel normal n_i where the voxel is planar:
//   r_i = n_i . (T p_i - q_i),    J_i = [ n_i^T , (T p_i x n_i)^T ]                     (1b)
// Geman-McClure weight with kernel scale kappa (KISS-ICP: kappa = sigma / 3):
//   w_i = kappa^2 / (kappa + |r_i|^2)^2                                                (2)
// The first steps use every registration.coarse_stride-th source point, then every 2nd, ...
// (coarse to fine, config.hpp).
// Depth residual (z up; t = translation of T, the sonar origin in the world):
//   r_d = t_z - z_depth,    J_d = [ 0 0 1 , t_y  -t_x  0 ]                             (3)
// (from t' = t + phi x t + rho, so dt'_z / dphi = t x e_z). Gravity residual (the world's up
// in the sonar frame, u = R^T e_z, against the inertial sensor's u_g; yaw is unobservable):
//   r_g = R^T e_z - u_g,    J_g = [ 0_3 , R^T [e_z]_x ]                                (3b)
// (from R' = Exp(phi) R, so u' = R^T Exp(-phi) e_z = u + R^T (e_z x phi)). Motion-prior
// residual (the predicted pose T_p = (R_p, t_p) as a soft constraint, so that directions the
// scan does not determine, such as sliding along a smooth tunnel, keep the prediction):
//   r_t = t - t_p,          J_t = [ I_3 , -[t]_x ]
//   r_R = Log(R R_p^T),     J_R = [ 0_3 , I_3 ]    (first order in r_R)                (3c)
// Normal equations, the aiding terms summed with their weights W:
//   (sum w_i J_i^T J_i + sum_aiding J^T W J) dx = -(sum w_i J_i^T r_i + sum_aiding J^T W r) (4)
// Association and the sums of (4) run in one TBB deterministic reduction over the source.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "frontend/config.hpp"
#include "frontend/voxel_hash_map.hpp"

namespace sonarmap::frontend {

struct DepthObservation {
    double z_world_m = 0.0;  // z of the sonar origin from the pressure sensor (z up)
    double weight = 0.0;     // w_d of Eq. (4), 1 / m^2
};

// Where the inertial sensor says the world's up is, in the sonar frame. A VIO's roll and
// pitch are observable (gravity), so they do not drift as ICP's do in a tunnel, where the
// 40 deg vertical field sees little floor and ceiling.
struct GravityObservation {
    Eigen::Vector3d up_sonar = Eigen::Vector3d::UnitZ();  // unit vector
    double weight = 0.0;                                  // w_g of Eq. (4), 1 / rad^2
};

// The predicted pose as a soft constraint (Eq. 3c).
struct MotionPriorObservation {
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();
    double translation_weight = 0.0;  // 1 / m^2
    double rotation_weight = 0.0;     // 1 / rad^2
};

// The aiding residuals added to the ICP normal equations; each may be absent.
struct RegistrationAiding {
    std::optional<DepthObservation> depth;
    std::optional<GravityObservation> gravity;
    std::optional<MotionPriorObservation> motion;
};

struct RegistrationResult {
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();
    int iterations = 0;
    int correspondences = 0;  // in the last iteration
    bool converged = false;   // |dx| fell below the convergence step
};

// Registers `source_sonar` (sonar frame) against `map`, starting from `T_initial`.
// `max_correspondence_m` gates associations; `kernel_m` is kappa of Eq. (2). Fewer than
// config.min_correspondences associations leave the estimate where it is (correspondences
// tells). Never produces a non-finite pose: a singular or non-finite step ends the loop.
[[nodiscard]] RegistrationResult RegisterScan(const std::vector<Eigen::Vector3d>& source_sonar,
                                              const VoxelHashMap& map,
                                              const Eigen::Isometry3d& T_initial,
                                              double max_correspondence_m, double kernel_m,
                                              const RegistrationConfig& config,
                                              const RegistrationAiding& aiding = {});

// Exp of se(3) with dx = (rho, phi): rotation Exp(phi), translation V(phi) rho.
Eigen::Isometry3d ExpSe3(const Eigen::Matrix<double, 6, 1>& dx);

}  // namespace sonarmap::frontend
