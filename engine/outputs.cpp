#include "engine/outputs.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "io/csv.hpp"

namespace sonarmap::engine {
namespace {

std::string Num(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.9g", v);
    return buffer;
}

void AppendPose(const Eigen::Isometry3d& T, std::vector<std::string>* row) {
    const Eigen::Vector3d t = T.translation();
    Eigen::Quaterniond q(T.rotation());
    if (q.w() < 0.0) q.coeffs() *= -1.0;
    for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) row->push_back(Num(v));
}

// The largest standard deviations of a verified loop's translation (m) and rotation (deg):
// the square roots of the largest eigenvalues of the two diagonal blocks of the covariance,
// the inverse of its information. Empty for a candidate never registered.
std::pair<std::string, std::string> LoopSigmas(const backend::LoopCandidate& c) {
    if (c.iterations <= 0) return {"", ""};
    const Eigen::Matrix<double, 6, 6> covariance = c.information.inverse();
    const auto largest = [](const Eigen::Matrix3d& block) {
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(block, Eigen::EigenvaluesOnly);
        return std::sqrt(std::max(0.0, solver.eigenvalues()(2)));
    };
    return {Num(largest(covariance.topLeftCorner<3, 3>())),
            Num(largest(covariance.bottomRightCorner<3, 3>()) * 180.0 / M_PI)};
}

}  // namespace

Status WriteKeyframesCsv(const std::string& path, const std::vector<frontend::Keyframe>& keyframes,
                         const std::vector<Eigen::Isometry3d>& T_world_keyframe) {
    if (!T_world_keyframe.empty() && T_world_keyframe.size() != keyframes.size()) {
        return InvalidArgument("keyframes.csv: one pose per keyframe expected");
    }
    std::vector<std::vector<std::string>> rows;
    for (size_t k = 0; k < keyframes.size(); ++k) {
        std::vector<std::string> row = {std::to_string(keyframes[k].scan_index),
                                        Num(keyframes[k].stamp_s)};
        AppendPose(T_world_keyframe.empty() ? keyframes[k].T_world_sonar : T_world_keyframe[k],
                   &row);
        rows.push_back(std::move(row));
    }
    return io::WriteCsv(path, {"index", "timestamp_s", "tx", "ty", "tz", "qx", "qy", "qz", "qw"},
                        rows);
}

Status WriteLoopsCsv(const std::string& path, const std::vector<frontend::Keyframe>& keyframes,
                     const std::vector<backend::LoopCandidate>& candidates) {
    std::vector<std::vector<std::string>> rows;
    for (const backend::LoopCandidate& c : candidates) {
        std::string reason = c.reason;
        for (char& ch : reason) {
            if (ch == ',') ch = ';';  // one field
        }
        std::vector<std::string> row = {std::to_string(c.query),
                                        std::to_string(c.target),
                                        std::to_string(keyframes[c.query].scan_index),
                                        std::to_string(keyframes[c.target].scan_index),
                                        Num(c.distance_m),
                                        c.accepted ? "1" : "0",
                                        reason,
                                        Num(c.inlier_ratio),
                                        Num(c.overlap),
                                        Num(c.constraint_ratio),
                                        std::to_string(c.iterations)};
        AppendPose(c.T_target_query, &row);
        const auto [sigma_m, sigma_deg] = LoopSigmas(c);
        row.push_back(sigma_m);
        row.push_back(sigma_deg);
        rows.push_back(std::move(row));
    }
    return io::WriteCsv(path,
                        {"query",      "target", "query_scan",   "target_scan", "distance_m",
                         "accepted",   "reason", "inlier_ratio", "overlap",     "constraint_ratio",
                         "iterations", "tx",     "ty",           "tz",          "qx",
                         "qy",         "qz",     "qw",           "sigma_m",     "sigma_deg"},
                        rows);
}

}  // namespace sonarmap::engine
