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
    depth_.push_back({stamp_s, depth_m});
    return Status::Ok();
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
    return aiding;
}

void SensorAiding::Forget(double stamp_s) {
    KeepFromLastBefore(stamp_s, &priors_);
    KeepFromLastBefore(stamp_s, &depth_);
}

}  // namespace sonarmap::engine
