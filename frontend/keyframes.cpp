#include "frontend/keyframes.hpp"

#include <cmath>

namespace sonarmap::frontend {

bool KeyframeSelector::IsKeyframe(const Eigen::Isometry3d& T_world_sonar, double stamp_s) const {
    if (!last_pose_) return true;
    const Eigen::Isometry3d delta = last_pose_->inverse() * T_world_sonar;
    const double angle_deg = Eigen::AngleAxisd(delta.rotation()).angle() * 180.0 / M_PI;
    return delta.translation().norm() >= config_.distance_m || angle_deg >= config_.rotation_deg ||
           stamp_s - last_stamp_s_ >= config_.interval_s;
}

void KeyframeSelector::Accept(const Eigen::Isometry3d& T_world_sonar, double stamp_s) {
    last_pose_ = T_world_sonar;
    last_stamp_s_ = stamp_s;
}

void KeyframeSelector::Transform(const Eigen::Isometry3d& T_new_old) {
    if (last_pose_) last_pose_ = T_new_old * *last_pose_;
}

}  // namespace sonarmap::frontend
