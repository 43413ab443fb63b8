#include "engine/sensor_aiding.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "frontend/motion_prior.hpp"

namespace sonarmap::engine {
namespace {

std::string Stamp(double stamp_s) {
    char text[48];
    std::snprintf(text, sizeof(text), "%.6f s", stamp_s);
    return text;
}

// Erases the samples before the last one with a stamp before `stamp_s`.
template <typename Sample>
void KeepFromLastBefore(double stamp_s, std::vector<Sample>* samples) {
    const auto first_not_before =
        std::lower_bound(samples->begin(), samples->end(), stamp_s,
                         [](const Sample& s, double t) { return s.stamp_s < t; });
    if (first_not_before - samples->begin() > 1) {
        samples->erase(samples->begin(), first_not_before - 1);
    }
}

}  // namespace

std::optional<double> DepthZ(const std::vector<io::DepthSample>& samples, double z_surface_m,
                             double stamp_s) {
    auto it = std::lower_bound(samples.begin(), samples.end(), stamp_s,
                               [](const io::DepthSample& s, double t) { return s.stamp_s < t; });
    if (it == samples.end() || it == samples.begin()) {
        if (it != samples.end() && std::abs(it->stamp_s - stamp_s) < 1e-6) {
            return z_surface_m - it->depth_m;
        }
        return std::nullopt;
    }
    const io::DepthSample& b = *it;
    const io::DepthSample& a = *(it - 1);
    if (b.stamp_s - a.stamp_s > 1.0) return std::nullopt;
    const double u = (stamp_s - a.stamp_s) / (b.stamp_s - a.stamp_s);
    return z_surface_m - (a.depth_m + u * (b.depth_m - a.depth_m));
}

SensorAiding::SensorAiding(const frontend::MotionPriorConfig& prior,
                           const Eigen::Isometry3d& T_sonar_camera, double z_surface_m)
    : prior_config_(prior), T_sonar_camera_(T_sonar_camera), z_surface_m_(z_surface_m) {}

Status SensorAiding::PushPrior(double stamp_s, const Eigen::Isometry3d& T_odom_camera) {
    if (!std::isfinite(stamp_s)) return InvalidArgument("prior pose: the stamp is not finite");
    if (!priors_.empty() && !(stamp_s > priors_.back().stamp_s)) {
        return InvalidArgument("prior pose at " + Stamp(stamp_s) +
                               ": not after the previous one (" + Stamp(priors_.back().stamp_s) +
                               ")");
    }
    if (!IsValidPose(T_odom_camera)) {
        return InvalidArgument("prior pose at " + Stamp(stamp_s) +
                               ": not a finite rigid motion (NaN, or a rotation that is not one)");
    }
    priors_.push_back({stamp_s, T_odom_camera});
    return Status::Ok();
}

Status SensorAiding::PushDepth(double stamp_s, double depth_m) {
    if (!std::isfinite(stamp_s)) return InvalidArgument("depth sample: the stamp is not finite");
    if (!depth_.empty() && !(stamp_s > depth_.back().stamp_s)) {
        return InvalidArgument("depth sample at " + Stamp(stamp_s) +
                               ": not after the previous one (" + Stamp(depth_.back().stamp_s) +
                               ")");
    }
    if (!std::isfinite(depth_m)) {
        return InvalidArgument("depth sample at " + Stamp(stamp_s) + ": the depth is not finite");
    }
    if (const std::string why = io::DepthProblem(depth_m); !why.empty()) {
        return InvalidArgument("depth sample at " + Stamp(stamp_s) + ": " + why);
    }
    depth_.push_back({stamp_s, depth_m});
    return Status::Ok();
}

Status SensorAiding::PushGyro(double stamp_s, const Eigen::Vector3d& rate_rad_s) {
    if (!std::isfinite(stamp_s)) return InvalidArgument("gyro sample: the stamp is not finite");
    if (!gyro_.empty() && !(stamp_s > gyro_.back().stamp_s)) {
        return InvalidArgument("gyro sample at " + Stamp(stamp_s) +
                               ": not after the previous one (" + Stamp(gyro_.back().stamp_s) +
                               ")");
    }
    if (!rate_rad_s.allFinite()) {
        return InvalidArgument("gyro sample at " + Stamp(stamp_s) + ": the rate is not finite");
    }
    for (int axis = 0; axis < 3; ++axis) {
        if (const std::string why = io::GyroRateProblem(rate_rad_s[axis]); !why.empty()) {
            return InvalidArgument("gyro sample at " + Stamp(stamp_s) + ": " + "xyz"[axis] +
                                   " rate " + why);
        }
    }
    gyro_.push_back({stamp_s, rate_rad_s});
    return Status::Ok();
}

std::optional<Eigen::Matrix3d> SensorAiding::GyroRotation(double from_s, double to_s) const {
    if (!(to_s > from_s) || gyro_.empty() || gyro_.front().stamp_s > from_s ||
        gyro_.back().stamp_s < to_s) {
        return std::nullopt;
    }
    auto it = std::upper_bound(gyro_.begin(), gyro_.end(), from_s,
                               [](double t, const io::GyroSample& s) { return t < s.stamp_s; });
    --it;  // the last sample at or before from_s
    const auto rate_at = [](const io::GyroSample& a, const io::GyroSample& b, double t) {
        const double u = (t - a.stamp_s) / (b.stamp_s - a.stamp_s);
        return Eigen::Vector3d((1.0 - u) * a.rate_rad_s + u * b.rate_rad_s);
    };
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    double t = from_s;
    for (; t < to_s && it + 1 != gyro_.end(); ++it) {
        const io::GyroSample& a = *it;
        const io::GyroSample& b = *(it + 1);
        if (b.stamp_s - a.stamp_s > prior_config_.max_gap_s) return std::nullopt;
        const double end = std::min(b.stamp_s, to_s);
        if (end <= t) continue;
        // The rate at the piece's middle over the piece: exact for a rate linear in time up
        // to the second-order term of the non-commuting axes.
        const Eigen::Vector3d w = rate_at(a, b, 0.5 * (t + end)) * (end - t);
        const double angle = w.norm();
        if (angle > 0.0) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle));
        t = end;
    }
    if (t < to_s) return std::nullopt;
    return q.normalized().toRotationMatrix();
}

std::optional<Eigen::Isometry3d> SensorAiding::OdomSonarAt(double stamp_s) const {
    if (priors_.empty()) return std::nullopt;
    Trajectory window;
    for (const StampedPose& p : priors_) (void)window.Append(p.stamp_s, p.pose);  // validated
    return frontend::VioPrior(std::move(window), T_sonar_camera_, prior_config_)
        .OdomSonarAt(stamp_s);
}

std::optional<double> SensorAiding::DepthZAt(double stamp_s) const {
    return DepthZ(depth_, z_surface_m_, stamp_s);
}

frontend::ScanAiding SensorAiding::ForScan(double stamp_s,
                                           const std::optional<double>& previous_stamp_s,
                                           bool use_vio, bool use_depth) const {
    frontend::ScanAiding aiding;
    if (use_vio && !priors_.empty()) {
        Trajectory window;
        for (const StampedPose& p : priors_) (void)window.Append(p.stamp_s, p.pose);
        const frontend::VioPrior vio(std::move(window), T_sonar_camera_, prior_config_);
        if (previous_stamp_s) aiding.vio_increment = vio.Increment(*previous_stamp_s, stamp_s);
        aiding.up_sonar = vio.UpInSonarAt(stamp_s);
    }
    if (use_depth) aiding.z_world_depth_m = DepthZAt(stamp_s);
    if (previous_stamp_s) aiding.gyro_rotation = GyroRotation(*previous_stamp_s, stamp_s);
    return aiding;
}

void SensorAiding::Forget(double stamp_s) {
    KeepFromLastBefore(stamp_s, &priors_);
    KeepFromLastBefore(stamp_s, &depth_);
    KeepFromLastBefore(stamp_s, &gyro_);
}

}  // namespace sonarmap::engine
