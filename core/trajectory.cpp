#include "core/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace sonarmap {

bool IsValidRotation(const Eigen::Matrix3d& r) {
    return r.allFinite() && (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
           std::abs(r.determinant() - 1.0) < 1e-6;
}

bool IsValidPose(const Eigen::Isometry3d& pose) {
    return pose.matrix().allFinite() && IsValidRotation(pose.linear());
}

Status Trajectory::Append(double stamp_s, const Eigen::Isometry3d& pose) {
    if (!std::isfinite(stamp_s)) {
        return InvalidArgument("pose stamp is not finite");
    }
    if (!poses_.empty() && !(stamp_s > poses_.back().stamp_s)) {
        std::ostringstream text;
        text.precision(17);
        text << "pose stamp " << stamp_s << " is not after the previous stamp "
             << poses_.back().stamp_s;
        return InvalidArgument(text.str());
    }
    if (!IsValidPose(pose)) {
        return InvalidArgument("pose is not finite or its rotation is not orthonormal");
    }
    poses_.push_back({stamp_s, pose});
    return Status::Ok();
}

Eigen::Isometry3d InterpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                  double t) {
    const Eigen::Quaterniond qa(a.linear());
    const Eigen::Quaterniond qb(b.linear());
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear() = qa.slerp(t, qb).normalized().toRotationMatrix();
    out.translation() = (1.0 - t) * a.translation() + t * b.translation();
    return out;
}

std::optional<Eigen::Isometry3d> Trajectory::Interpolate(double stamp_s, double max_gap_s) const {
    if (poses_.empty() || !(stamp_s >= StartS()) || !(stamp_s <= EndS())) return std::nullopt;
    const auto upper =
        std::lower_bound(poses_.begin(), poses_.end(), stamp_s,
                         [](const StampedPose& p, double t) { return p.stamp_s < t; });
    if (upper->stamp_s == stamp_s) return upper->pose;
    const auto lower = upper - 1;
    const double span = upper->stamp_s - lower->stamp_s;
    if (span > max_gap_s) return std::nullopt;
    return InterpolatePose(lower->pose, upper->pose, (stamp_s - lower->stamp_s) / span);
}

std::optional<Eigen::Isometry3d> Trajectory::Nearest(double stamp_s, double max_offset_s) const {
    if (poses_.empty() || !std::isfinite(stamp_s)) return std::nullopt;
    const auto upper =
        std::lower_bound(poses_.begin(), poses_.end(), stamp_s,
                         [](const StampedPose& p, double t) { return p.stamp_s < t; });
    const StampedPose* best = nullptr;
    if (upper != poses_.end()) best = &*upper;
    if (upper != poses_.begin()) {
        const StampedPose& before = *(upper - 1);
        if (best == nullptr || stamp_s - before.stamp_s < best->stamp_s - stamp_s) best = &before;
    }
    if (std::abs(best->stamp_s - stamp_s) > max_offset_s) return std::nullopt;
    return best->pose;
}

double Trajectory::PathLengthM() const {
    double length = 0.0;
    for (size_t i = 1; i < poses_.size(); ++i) {
        length += (poses_[i].pose.translation() - poses_[i - 1].pose.translation()).norm();
    }
    return length;
}

}  // namespace sonarmap
