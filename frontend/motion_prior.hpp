// Motion priors: the initial guess of scan n's pose from what came before.
//
// Constant velocity (KISS-ICP):
//   T_init,n = T_{n-1} (T_{n-2}^-1 T_{n-1})                                               (8)
// optionally with the increment's tilt rate damped: with (w_x, w_y, w_z) the rotation vector of
// T_{n-2}^-1 T_{n-1} in the sonar frame (x forward, z up: w_x roll, w_y pitch for a level
// sonar) and d = cv_tilt_rate_damping, the predicted increment turns by
// ((1 - d) w_x, (1 - d) w_y, w_z) and moves by the same translation.                      (8b)
// d = 1 predicts no roll or pitch rate: the vehicle holds its tilt, as a trimmed ROV or diver
// does, while its heading rate carries on. The roll about the boresight alone may be damped
// too, d_r = cv_roll_rate_damping, on top of (8b):
//   the increment turns by ((1 - d_r)(1 - d) w_x, (1 - d) w_y, w_z).                    (8c)
// Roll about the boresight is what a tunnel's walls fix worst (a near-circular section is a
// near-symmetry), so that is where ICP leaves most of a scan's error, and Eq. (8) carries it
// into the next prediction as a roll rate. Unlike (8b), (8c) keeps the pitch rate, and with a
// sonar pitched down by tau it takes only the sin(tau) share of a heading rate that lies along
// the boresight (0.34 at the pier's and container's 20 deg), not the pitch part as well.
// Visual-inertial: the camera's VIO gives T_odom_camera(t); conjugated by the extrinsic
//   sT(t) = T_sonar_camera T_odom_camera(t) T_sonar_camera^-1                             (9)
// its increment sT(t_{n-1})^-1 sT(t_n) = T_sonar_camera T_c(n-1)_c(n) T_camera_sonar is the
// sonar's own motion T_sonar(n-1)_sonar(n), so
//   T_init,n = T_{n-1} (sT(t_{n-1})^-1 sT(t_n))                                           (10)
// with T_odom_camera interpolated at the scan stamps (or the nearest sample, as published).
// Where the VIO has a gap between t_{n-1} and t_n, or the increment is faster than the
// vehicle can move (a re-initialisation jump), the VIO gives nothing and the caller falls
// back to Eq. (8).
// The VIO's scale: its translations are (1 + s) times the truth, s a few per cent and slow to
// change. The increment's translation is scaled by a learnt correction c,
//   t_init = c t_VIO,                                                                     (10b)
// (the lever arm between camera and sonar is scaled with it: at 0.11 m and ~1 deg a scan that is
// under 2 mm of a step, times |c - 1|). After each registered scan with |t_init| >= min_step,
// with t_reg the registered increment's translation and r = t_reg . t_init / |t_init|^2 - 1
// what ICP added along the step (clamped to +-0.2: a bad registration teaches little),
//   c <- c (1 + r |t_init| / window),   c within 1 +- max_error.                          (10c)
// Where the view fixes the motion along the path, r averages to c_true / c - 1 and c follows;
// where it does not, ICP stops near the guess, r is ~0 and c holds. Its fixed point is the
// scale at which ICP stops correcting the VIO on average, so the share ICP leaves undone (a
// tunnel's) does not bias it; it only slows it.
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "core/trajectory.hpp"
#include "frontend/config.hpp"

namespace sonarmap::frontend {

// Eq. (8), with Eq. (8b)'s tilt-rate damping d and Eq. (8c)'s roll-rate damping d_r, both in
// [0, 1] (0: plain constant velocity).
Eigen::Isometry3d ConstantVelocityPrediction(const Eigen::Isometry3d& T_world_sonar_nm2,
                                             const Eigen::Isometry3d& T_world_sonar_nm1,
                                             double tilt_rate_damping = 0.0,
                                             double roll_rate_damping = 0.0);

// Eq. (10b, 10c): the correction c of the VIO's translations.
class VioScaleCorrection {
  public:
    explicit VioScaleCorrection(const MotionPriorConfig& config);

    bool enabled() const { return window_m_ > 0.0; }
    double scale() const { return scale_; }
    // Eq. (10b): `increment` with its translation times c.
    Eigen::Isometry3d Apply(Eigen::Isometry3d increment) const;
    // Eq. (10c) from the translations of the predicted (already scaled) and the registered
    // increments, both T_sonar(n-1)_sonar(n). Non-finite input teaches nothing.
    void Learn(const Eigen::Vector3d& predicted_m, const Eigen::Vector3d& registered_m);

  private:
    double window_m_;
    double min_step_m_;
    double max_error_;
    double scale_ = 1.0;
};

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
