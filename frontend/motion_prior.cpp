#include "frontend/motion_prior.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace sonarmap::frontend {

Eigen::Isometry3d ConstantVelocityPrediction(const Eigen::Isometry3d& T_world_sonar_nm2,
                                             const Eigen::Isometry3d& T_world_sonar_nm1,
                                             double tilt_rate_damping, double roll_rate_damping) {
    Eigen::Isometry3d increment = T_world_sonar_nm2.inverse() * T_world_sonar_nm1;  // Eq. (8)
    if (tilt_rate_damping > 0.0 || roll_rate_damping > 0.0) {  // Eqs. (8b), (8c)
        const Eigen::AngleAxisd turn(increment.linear());
        Eigen::Vector3d w = turn.angle() * turn.axis();
        w.head<2>() *= 1.0 - tilt_rate_damping;
        w.x() *= 1.0 - roll_rate_damping;
        const double angle = w.norm();
        increment.linear() = angle > 0.0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                         : Eigen::Matrix3d::Identity();
    }
    return T_world_sonar_nm1 * increment;
}

VioScaleCorrection::VioScaleCorrection(const MotionPriorConfig& config)
    : window_m_(config.vio_scale_window_m),
      min_step_m_(config.vio_scale_min_step_m),
      max_error_(config.vio_scale_max_error) {}

Eigen::Isometry3d VioScaleCorrection::Apply(Eigen::Isometry3d increment) const {
    increment.translation() *= scale_;  // Eq. (10b)
    return increment;
}

void VioScaleCorrection::Learn(const Eigen::Vector3d& predicted_m,
                               const Eigen::Vector3d& registered_m) {
    constexpr double kMaxShare = 0.2;
    if (!enabled() || !predicted_m.allFinite() || !registered_m.allFinite()) return;
    const double step_m = predicted_m.norm();
    if (!(step_m >= min_step_m_)) return;
    const double added =
        std::clamp(registered_m.dot(predicted_m) / (step_m * step_m) - 1.0, -kMaxShare, kMaxShare);
    const double gain = std::min(1.0, step_m / window_m_);
    scale_ = std::clamp(scale_ * (1.0 + added * gain), 1.0 - max_error_,
                        1.0 + max_error_);  // Eq. (10c)
}

VioPrior::VioPrior(Trajectory T_odom_camera, const Eigen::Isometry3d& T_sonar_camera,
                   const MotionPriorConfig& config)
    : T_odom_camera_(std::move(T_odom_camera)), T_sonar_camera_(T_sonar_camera), config_(config) {}

std::optional<Eigen::Isometry3d> VioPrior::CameraAt(double stamp_s) const {
    if (T_odom_camera_.empty()) return std::nullopt;
    if (config_.nearest_sample) return T_odom_camera_.Nearest(stamp_s, config_.max_gap_s);
    return T_odom_camera_.Interpolate(stamp_s, config_.max_gap_s);
}

// Whether two consecutive VIO samples around [from_s, to_s] are more than max_gap_s apart.
bool VioPrior::HasGap(double from_s, double to_s) const {
    const auto& poses = T_odom_camera_.poses();
    if (poses.empty() || from_s < poses.front().stamp_s - config_.max_gap_s ||
        to_s > poses.back().stamp_s + config_.max_gap_s) {
        return true;
    }
    auto less = [](const StampedPose& p, double t) { return p.stamp_s < t; };
    auto first = std::lower_bound(poses.begin(), poses.end(), from_s, less);
    auto last = std::lower_bound(poses.begin(), poses.end(), to_s, less);
    if (first != poses.begin()) --first;
    if (last == poses.end()) --last;
    for (auto it = first; it != last; ++it) {
        if ((it + 1)->stamp_s - it->stamp_s > config_.max_gap_s) return true;
    }
    return false;
}

std::optional<Eigen::Isometry3d> VioPrior::SonarPoseAt(double stamp_s) const {
    const auto T_odom_camera = CameraAt(stamp_s);
    if (!T_odom_camera) return std::nullopt;
    return T_sonar_camera_ * *T_odom_camera * T_sonar_camera_.inverse();  // Eq. (9)
}

std::optional<Eigen::Isometry3d> VioPrior::OdomSonarAt(double stamp_s) const {
    const auto T_odom_camera = CameraAt(stamp_s);
    if (!T_odom_camera) return std::nullopt;
    return *T_odom_camera * T_sonar_camera_.inverse();
}

std::optional<Eigen::Isometry3d> VioPrior::Increment(double prev_stamp_s, double stamp_s) const {
    if (!(stamp_s > prev_stamp_s) || HasGap(prev_stamp_s, stamp_s)) return std::nullopt;
    const auto a = SonarPoseAt(prev_stamp_s);
    const auto b = SonarPoseAt(stamp_s);
    if (!a || !b) return std::nullopt;
    const Eigen::Isometry3d delta = a->inverse() * *b;  // Eq. (10)
    const double dt = stamp_s - prev_stamp_s;
    const double angle_deg = Eigen::AngleAxisd(delta.rotation()).angle() * 180.0 / M_PI;
    if (!delta.matrix().allFinite() || delta.translation().norm() > config_.max_speed_m_s * dt ||
        angle_deg > config_.max_rate_deg_s * dt) {
        return std::nullopt;
    }
    return delta;
}

std::optional<Eigen::Vector3d> VioPrior::UpInSonarAt(double stamp_s) const {
    const auto T_odom_sonar = OdomSonarAt(stamp_s);
    if (!T_odom_sonar) return std::nullopt;
    return Eigen::Vector3d(T_odom_sonar->linear().row(2).transpose().normalized());
}

}  // namespace sonarmap::frontend
