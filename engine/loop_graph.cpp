#include "engine/loop_graph.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace sonarmap::engine {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

double Seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Depth at `stamp_s`, linearly interpolated; false outside the samples.
bool DepthAt(const std::vector<io::DepthSample>& depth, double stamp_s, double* depth_m) {
    const auto upper =
        std::lower_bound(depth.begin(), depth.end(), stamp_s,
                         [](const io::DepthSample& s, double t) { return s.stamp_s < t; });
    if (upper == depth.end() || upper == depth.begin()) return false;
    const auto lower = upper - 1;
    const double f = (stamp_s - lower->stamp_s) / (upper->stamp_s - lower->stamp_s);
    *depth_m = lower->depth_m + f * (upper->depth_m - lower->depth_m);
    return true;
}

}  // namespace

Result<LoopGraphResult> CloseLoops(const OdometryRunResult& odometry,
                                   const std::vector<io::DepthSample>* depth, double z_surface_m,
                                   const LoopGraphConfig& config) {
    std::string why;
    if (!config.loops.IsValid(&why)) return InvalidArgument("loop closure: " + why);
    if (config.loops.min_keyframe_gap <= config.loops.submap_window) {
        return InvalidArgument("loop closure: min_keyframe_gap must exceed submap_window");
    }
    const auto& keyframes = odometry.keyframes;
    LoopGraphResult result;
    if (keyframes.empty()) return InvalidArgument("no keyframes: nothing to map");

    std::vector<double> path_m(keyframes.size(), 0.0);
    for (size_t k = 1; k < keyframes.size(); ++k) {
        path_m[k] = path_m[k - 1] + (keyframes[k].T_world_sonar.translation() -
                                     keyframes[k - 1].T_world_sonar.translation())
                                        .norm();
    }
    backend::PoseGraph graph;
    backend::LoopCloser closer(config.loops);
    const backend::Matrix6d loop_information =
        backend::InformationFromSigmas(config.loop_sigma_m, config.loop_sigma_deg * kDegToRad);
    std::vector<Eigen::Isometry3d>& estimate = result.T_world_keyframe;
    for (size_t q = 0; q < keyframes.size(); ++q) {
        const int id = static_cast<int>(q);
        if (q == 0) {
            graph.AddNode(keyframes[0].T_world_sonar);
            estimate.push_back(keyframes[0].T_world_sonar);
        } else {
            // Chain the odometry increment onto the optimised previous keyframe.
            const Eigen::Isometry3d T_rel =
                keyframes[q - 1].T_world_sonar.inverse() * keyframes[q].T_world_sonar;
            graph.AddNode(estimate.back() * T_rel);
            estimate.push_back(estimate.back() * T_rel);
            const double d = path_m[q] - path_m[q - 1];
            SONARMAP_RETURN_IF_ERROR(graph.AddOdometryEdge(
                id - 1, id, T_rel,
                backend::InformationFromSigmas(
                    config.odometry_sigma_m + config.odometry_sigma_per_m * d,
                    (config.odometry_sigma_deg + config.odometry_sigma_deg_per_m * d) *
                        kDegToRad)));
        }
        double depth_m = 0.0;
        if (config.depth_factors && depth != nullptr &&
            DepthAt(*depth, keyframes[q].stamp_s, &depth_m)) {
            SONARMAP_RETURN_IF_ERROR(
                graph.AddDepthFactor(id, z_surface_m - depth_m, config.depth_sigma_m));
        }
        if (!config.loops_enabled) continue;
        const auto search_start = std::chrono::steady_clock::now();
        std::vector<backend::LoopCandidate> tried = closer.Process(keyframes, estimate, path_m, id);
        result.search_verify_s += Seconds(search_start);
        for (const backend::LoopCandidate& candidate : tried) {
            result.candidates.push_back(candidate);
            if (!candidate.accepted) continue;
            SONARMAP_RETURN_IF_ERROR(graph.AddLoopEdge(
                candidate.target, candidate.query, candidate.T_target_query,
                config.loop_information_from_icp ? candidate.information : loop_information));
            ++result.accepted;
            const auto optimize_start = std::chrono::steady_clock::now();
            const auto summary = graph.Optimize(config.graph);
            if (!summary.ok()) return summary.status();
            ++result.optimizations;
            result.optimize_s += Seconds(optimize_start);
            for (size_t k = 0; k <= q; ++k) estimate[k] = graph.NodePose(static_cast<int>(k));
        }
    }
    const auto optimize_start = std::chrono::steady_clock::now();
    const auto summary = graph.Optimize(config.graph);
    if (!summary.ok()) return summary.status();
    ++result.optimizations;
    result.optimize_s += Seconds(optimize_start);
    for (size_t k = 0; k < keyframes.size(); ++k) estimate[k] = graph.NodePose(static_cast<int>(k));

    // Every scan: the keyframe corrections interpolated in time (header).
    std::vector<Eigen::Isometry3d> correction(keyframes.size());
    for (size_t k = 0; k < keyframes.size(); ++k) {
        correction[k] = estimate[k] * keyframes[k].T_world_sonar.inverse();
    }
    size_t next = 0;  // first keyframe after the scan
    for (const StampedPose& scan : odometry.T_world_sonar.poses()) {
        while (next < keyframes.size() && keyframes[next].stamp_s <= scan.stamp_s) ++next;
        Eigen::Isometry3d C;
        if (next == 0) {
            C = correction.front();
        } else if (next == keyframes.size()) {
            C = correction.back();
        } else {
            const double ta = keyframes[next - 1].stamp_s, tb = keyframes[next].stamp_s;
            C = InterpolatePose(correction[next - 1], correction[next],
                                (scan.stamp_s - ta) / (tb - ta));
        }
        SONARMAP_RETURN_IF_ERROR(result.T_world_sonar.Append(scan.stamp_s, C * scan.pose));
    }
    return result;
}

}  // namespace sonarmap::engine
