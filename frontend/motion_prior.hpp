// Motion priors: the initial guess of scan n's pose from what came before.
//
// Constant velocity (KISS-ICP):
//   T_init,n = T_{n-1} (T_{n-2}^-1 T_{n-1})                                               (8)
// optionally with the increment's tilt rate damped: with (w_x, w_y, w_z) the rotation vector of
// T_{n-2}^-1 T_{n-1} in the sonar frame (x forward, z up: w_x roll, w_y pitch for a level
// sonar) and d = cv_tilt_rate_damping, the predicted increment turns by
// ((1 - d) w_x, (1 - d) w_y, w_z) and moves by the same translation.                      (8b)
// d = 1 predicts no roll or pitch rate: the vehicle holds its tilt, as a trimmed ROV or diver
// does, while its heading rate carries on.
// Visual-inertial: the camera's VIO gives T_odom_camera(t); conjugated by the extrinsic
//   sT(t) = T_sonar_camera T_odom_camera(t) T_sonar_camera^-1                             (9)
// its increment sT(t_{n-1})^-1 sT(t_n) = T_sonar_camera T_c(n-1)_c(n) T_camera_sonar is the
// sonar's own motion T_sonar(n-1)_sonar(n), so
//   T_init,n = T_{n-1} (sT(t_{n-1})^-1 sT(t_n))                                           (10)
// with T_odom_camera interpolated at the scan stamps (or the nearest sample, as published).
// Where the VIO has a gap between t_{n-1} and t_n, or the increment is faster than the
// vehicle can move (a re-initialisation jump), the VIO gives nothing and the caller falls
// back to Eq. (8).
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "core/trajectory.hpp"
#include "frontend/config.hpp"

namespace sonarmap::frontend {

// Eq. (8), with Eq. (8b)'s tilt-rate damping d in [0, 1] (0: plain constant velocity).
Eigen::Isometry3d ConstantVelocityPrediction(const Eigen::Isometry3d& T_world_sonar_nm2,
                                             const Eigen::Isometry3d& T_world_sonar_nm1,
                                             double tilt_rate_damping = 0.0);

class VioPrior {
  public:
    // Takes the VIO trajectory T_odom_camera (owned copy) and the extrinsic camera -> sonar.
    VioPrior(Trajectory T_odom_camera, const Eigen::Isometry3d& T_sonar_camera,
             const MotionPriorConfig& config);

    // sT(t) of Eq. (9): T_sonar_camera T_odom_camera(t) T_sonar_camera^-1; empty outside the
    // trajectory or inside a gap.
    std::optional<Eigen::Isometry3d> SonarPoseAt(double stamp_s) const;

    // The sonar motion T_sonar(prev)_sonar(now) of Eq. (10); empty on a gap or a jump.
    std::optional<Eigen::Isometry3d> Increment(double prev_stamp_s, double stamp_s) const;

    // T_odom_sonar(t) = T_odom_camera(t) T_sonar_camera^-1: the sonar pose in the VIO's
    // gravity-aligned frame (used to initialise the first pose's rotation).
    std::optional<Eigen::Isometry3d> OdomSonarAt(double stamp_s) const;

    // The world's up (the VIO frame's z) in the sonar frame at `stamp_s`: R_odom_sonar^T e_z.
    // Unaffected by the VIO's yaw drift; empty where OdomSonarAt is.
    std::optional<Eigen::Vector3d> UpInSonarAt(double stamp_s) const;

  private:
    std::optional<Eigen::Isometry3d> CameraAt(double stamp_s) const;
    bool HasGap(double from_s, double to_s) const;

    Trajectory T_odom_camera_;
    Eigen::Isometry3d T_sonar_camera_;
    MotionPriorConfig config_;
};

}  // namespace sonarmap::frontend
