#include "engine/odometry_run.hpp"

#include <algorithm>
#include <chrono>
#include <optional>

#include "frontend/motion_prior.hpp"
#include "frontend/odometry.hpp"

namespace sonarmap::engine {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

// World z of the sonar from the depth samples, linear between the neighbours (<= 1 s apart).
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

}  // namespace

Result<OdometryRunResult> RunOdometry(const io::Dataset& dataset,
                                      const frontend::OdometryConfig& config,
                                      const OdometryProgress& progress) {
    const Clock::time_point start = Clock::now();
    std::string why;
    if (!config.IsValid(&why)) return InvalidArgument("odometry config: " + why);
    const io::DatasetInfo& info = dataset.info();
    std::optional<frontend::VioPrior> vio;
    if (info.prior_odometry) {
        Result<Trajectory> prior = dataset.LoadPriorOdometry();
        if (!prior.ok()) return prior.status();
        vio.emplace(std::move(prior).value(), info.prior_odometry->T_sonar_camera, config.prior);
    } else if (config.prior.kind == frontend::PriorKind::kVio) {
        return InvalidArgument(dataset.directory() +
                               ": --prior vio needs a prior_odometry entry in dataset.yaml, "
                               "and this dataset has none");
    }
    std::vector<io::DepthSample> depth;
    if (config.depth.enabled) {
        if (!info.depth) {
            return InvalidArgument(dataset.directory() +
                                   ": --depth on needs depth.csv, and this dataset has none");
        }
        Result<std::vector<io::DepthSample>> loaded = dataset.LoadDepth();
        if (!loaded.ok()) return loaded.status();
        depth = std::move(loaded).value();
    }
    const double z_surface_m = info.depth ? info.depth->z_surface_m : 0.0;

    OdometryRunResult result;
    if (dataset.ScanCount() == 0) return InvalidArgument(dataset.directory() + ": no scans");
    const double t0 = dataset.scans().front().stamp_s;
    Eigen::Isometry3d T_world_sonar_first = Eigen::Isometry3d::Identity();
    T_world_sonar_first.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    if (vio) {
        if (const auto T_odom_sonar = vio->OdomSonarAt(t0)) {
            T_world_sonar_first.linear() = T_odom_sonar->linear();
        }
    }
    if (config.depth.enabled) {
        if (const auto z0 = DepthZ(depth, z_surface_m, t0)) {
            T_world_sonar_first.translation().z() = *z0;
        }
    }

    frontend::Odometry odometry(config, info.sensor, T_world_sonar_first);
    double odometry_s = 0.0;
    size_t iterations = 0;
    double points = 0.0;
    std::optional<double> prev_stamp_s;
    for (size_t i = 0; i < dataset.ScanCount(); ++i) {
        Result<Scan> scan = dataset.LoadScan(i);
        if (!scan.ok()) return scan.status();
        std::optional<Eigen::Isometry3d> increment;
        if (config.prior.kind == frontend::PriorKind::kVio && prev_stamp_s) {
            increment = vio->Increment(*prev_stamp_s, scan->stamp_s);
        }
        std::optional<double> z_depth;
        if (config.depth.enabled) z_depth = DepthZ(depth, z_surface_m, scan->stamp_s);
        const Clock::time_point before = Clock::now();
        Result<frontend::OdometryStep> step = odometry.Register(*scan, increment, z_depth);
        odometry_s += Seconds(before, Clock::now());
        if (!step.ok()) return step.status();
        SONARMAP_RETURN_IF_ERROR(result.T_world_sonar.Append(scan->stamp_s, step->T_world_sonar));
        OdometryRunSummary& s = result.summary;
        ++s.scans;
        s.registered += step->registered ? 1 : 0;
        s.skipped += step->skipped ? 1 : 0;
        s.fallbacks += step->fallback ? 1 : 0;
        if (step->registered) iterations += static_cast<size_t>(step->iterations);
        points += step->points;
        prev_stamp_s = scan->stamp_s;
        if (progress) progress(i + 1, dataset.ScanCount());
    }
    OdometryRunSummary& s = result.summary;
    result.keyframes = odometry.keyframes();
    s.keyframes = result.keyframes.size();
    s.mean_iterations = s.registered > 0 ? static_cast<double>(iterations) / s.registered : 0.0;
    s.mean_points = s.scans > 0 ? points / s.scans : 0.0;
    s.final_threshold_m = odometry.ThresholdM();
    s.odometry_s = odometry_s;
    s.wall_s = Seconds(start, Clock::now());
    s.scans_per_s = odometry_s > 0.0 ? s.scans / odometry_s : 0.0;
    return result;
}

}  // namespace sonarmap::engine
