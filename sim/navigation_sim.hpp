// Navigation sensors beside the sonar: a visual-inertial odometry (VIO) prior of a camera
// rigidly mounted on the sonar, and a pressure depth sensor.
//
// VIO model. VIO integrates relative camera motion, so its error grows with distance: we
// dead-reckon the true camera increments dp_k (world frame) through a corrupted estimator
//   p_k = p_{k-1} + Rz(psi_k) (1 + s) dp_k + n_k,   n_k ~ N(0, sigma_t^2 |dp_k|)
//   R_k = Rz(psi_k) R_true,k  (roll and pitch stay observable from gravity)
//   psi_k = psi_{k-1} + b dt + N(0, sigma_psi^2 dt)
// with a per-run scale error s, a slow yaw bias b and a yaw random walk. Tracking failures
// are gaps without output; when tracking resumes the estimate jumps (a re-initialisation
// offset in position and yaw that stays). The output is T_odom_camera in the VIO's own
// gravity-aligned frame whose origin and heading are the camera's first pose.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/trajectory.hpp"
#include "io/dataset.hpp"

namespace sonarmap::sim {

struct VioSimConfig {
    double rate_hz = 30.0;              // camera rate
    double scale_error_sigma = 0.012;   // per-run scale error s ~ N(0, sigma)
    double yaw_bias_deg_per_min = 0.6;  // magnitude of the slow yaw drift (sign is random)
    double yaw_walk_deg_per_sqrt_s = 0.02;
    double translation_noise_m_per_sqrt_m = 0.01;
    double failures_per_min = 0.4;  // expected tracking failures per minute
    double failure_min_s = 1.0, failure_max_s = 4.0;
    double jump_max_m = 0.8;  // position jump when tracking resumes (uniform up to)
    double jump_max_yaw_deg = 3.0;
    double start_offset_s = 0.013;  // camera clock phase against the sonar's
};

struct VioSimResult {
    Trajectory T_odom_camera;
    int failures = 0;  // gaps in the output, each followed by a jump
};

// `T_world_sonar` is the ground truth (densely sampled); T_sonar_camera maps camera points
// to the sonar frame.
[[nodiscard]] Result<VioSimResult> SimulateVio(const Trajectory& T_world_sonar,
                                               const Eigen::Isometry3d& T_sonar_camera,
                                               const VioSimConfig& config, std::uint64_t seed);

struct DepthSimConfig {
    double rate_hz = 10.0;
    double noise_sigma_m = 0.02;
};

// Depth of the sonar origin, positive down: depth = z_surface - z_world, plus noise.
std::vector<io::DepthSample> SimulateDepth(const Trajectory& T_world_sonar, double z_surface_m,
                                           const DepthSimConfig& config, std::uint64_t seed);

// Gyro model: the rate channels of a MEMS IMU in the sonar housing (gyro frame = sonar frame).
// The true body rate of truth samples k, k+1 (dt apart) is w_k = log(R_k^T R_k+1) / dt, stamped
// at their midpoint; the gyro reads
//   w~_k = w_k + b + b_k + n_k,   b ~ N(0, bias_sigma^2) per axis and run (what is left after the
//   usual at-rest start-up calibration), b_k a random walk of bias_walk per sqrt(s),
//   n_k ~ N(0, noise_density^2 rate_hz) (white rate noise).
// Unlike the VIO, the gyro has no tracking failures: it keeps its rate through the VIO's gaps,
// as a real VIO's IMU does.
struct GyroSimConfig {
    double rate_hz = 100.0;                      // at most the truth's sample rate
    double noise_density_deg_s_sqrt_hz = 0.014;  // a BMI088-class gyro
    double bias_sigma_deg_s = 0.05;
    double bias_walk_deg_s_sqrt_s = 0.002;
};

std::vector<io::GyroSample> SimulateGyro(const Trajectory& T_world_sonar,
                                         const GyroSimConfig& config, std::uint64_t seed);

// The default extrinsic: camera 0.10 m above and 0.05 m behind the sonar's origin, optical
// axis (z) along the sonar's x, image x along sonar y, image y along sonar z.
Eigen::Isometry3d DefaultSonarCamera();

}  // namespace sonarmap::sim
