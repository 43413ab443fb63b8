// Point-to-point ICP against the local map: Gauss-Newton on SE(3) with a Geman-McClure kernel
// (KISS-ICP, Vizzo et al. 2023, Eqs. (5)-(7)), plus an optional pressure-depth residual.
//
// Residual of source point p (sonar frame) and its map neighbour q (world frame), with the
// current estimate T = T_world_sonar and a left perturbation T <- Exp(dx) T, dx = (rho, phi):
//   r_i = T p_i - q_i,      J_i = [ I_3 , -[T p_i]_x ]                                 (1)
// Geman-McClure weight with kernel scale kappa (KISS-ICP: kappa = sigma / 3):
//   w_i = kappa^2 / (kappa + |r_i|^2)^2                                                (2)
// Depth residual (z up; t = translation of T, the sonar origin in the world):
//   r_d = t_z - z_depth,    J_d = [ 0 0 1 , t_y  -t_x  0 ]                             (3)
// (from t' = t + phi x t + rho, so dt'_z / dphi = t x e_z). Normal equations, one step:
//   (sum w_i J_i^T J_i + w_d J_d^T J_d) dx = -(sum w_i J_i^T r_i + w_d J_d^T r_d)      (4)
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
                                              const std::optional<DepthObservation>& depth);

// Exp of se(3) with dx = (rho, phi): rotation Exp(phi), translation V(phi) rho.
Eigen::Isometry3d ExpSe3(const Eigen::Matrix<double, 6, 1>& dx);

}  // namespace sonarmap::frontend
