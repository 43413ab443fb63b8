#include "frontend/depth_leveling.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace sonarmap::frontend {

bool DepthLevelingConfig::IsValid(std::string* why) const {
    std::string problem;
    const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    if (!(gain >= 0.0 && gain <= 1.0)) problem = "depth.level_gain must be in [0, 1]";
    if (!positive(window_m)) problem = "depth.level_window_m must be > 0";
    if (every_scans < 1) problem = "depth.level_every_scans must be >= 1";
    if (!positive(sigma_m)) problem = "depth.level_sigma_m must be > 0";
    if (!positive(prior_deg)) problem = "depth.level_prior_deg must be > 0";
    if (!positive(max_step_deg)) problem = "depth.level_max_step_deg must be > 0";
    if (!(std::isfinite(min_span_m) && min_span_m >= 0.0)) {
        problem = "depth.level_min_span_m must be >= 0";
    }
    if (!(std::isfinite(min_lever_m) && min_lever_m >= 0.0)) {
        problem = "depth.level_min_lever_m must be >= 0";
    }
    if (why != nullptr) *why = problem;
    return problem.empty();
}

void DepthLeveler::Add(const Eigen::Vector3d& p_world, double z_world_depth_m) {
    if (!window_.empty()) path_m_ += (p_world - window_.back().p_world).norm();
    window_.push_back({p_world, z_world_depth_m, path_m_});
    while (window_.size() > 2 && path_m_ - window_[1].path_m > config_.window_m) {
        window_.pop_front();
    }
    ++since_solve_;
}

std::optional<Eigen::Isometry3d> DepthLeveler::Correction() {
    if (config_.gain <= 0.0 || since_solve_ < config_.every_scans || window_.size() < 3) {
        return std::nullopt;
    }
    if (path_m_ - window_.front().path_m < config_.min_span_m) return std::nullopt;
    since_solve_ = 0;

    // Eq. (3c) normal equations, residuals over sigma_m, tilt prior over prior_deg.
    const Eigen::Vector3d p_n = window_.back().p_world;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const double w = 1.0 / (config_.sigma_m * config_.sigma_m);
    for (const Sample& s : window_) {
        const Eigen::Vector3d v = s.p_world - p_n;
        const Eigen::Vector3d a(v.y(), -v.x(), 1.0);
        const double y = s.z_depth_m - p_n.z() - v.z();
        H += w * a * a.transpose();
        g += w * a * y;
    }
    const double prior_rad = config_.prior_deg * M_PI / 180.0;
    H(0, 0) += 1.0 / (prior_rad * prior_rad);
    H(1, 1) += 1.0 / (prior_rad * prior_rad);
    Eigen::Vector3d x = H.ldlt().solve(g);
    if (!x.allFinite()) return std::nullopt;
    // A tilt is measured only through a lever arm across its axis: keep the part of theta
    // about axes e_z x e_k for the horizontal spread directions e_k whose rms spread is at
    // least min_lever_m (on a straight run: the pitch along it, not the roll about it).
    Eigen::Matrix2d spread = Eigen::Matrix2d::Zero();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Sample& s : window_) mean += s.p_world.head<2>();
    mean /= static_cast<double>(window_.size());
    for (const Sample& s : window_) {
        const Eigen::Vector2d d = s.p_world.head<2>() - mean;
        spread += d * d.transpose();
    }
    spread /= static_cast<double>(window_.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(spread);
    Eigen::Vector2d kept = Eigen::Vector2d::Zero();
    for (int k = 0; k < 2; ++k) {
        if (std::sqrt(std::max(0.0, eigen.eigenvalues()(k))) < config_.min_lever_m) continue;
        const Eigen::Vector2d e = eigen.eigenvectors().col(k);
        const Eigen::Vector2d axis(-e.y(), e.x());  // e_z x e_k
        kept += axis * axis.dot(x.head<2>());
    }
    x.head<2>() = kept;
    last_tilt_rad_ = x.head<2>();

    Eigen::Vector3d rotation(config_.gain * x(0), config_.gain * x(1), 0.0);
    const double max_rad = config_.max_step_deg * M_PI / 180.0;
    if (rotation.norm() > max_rad) rotation *= max_rad / rotation.norm();
    Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
    if (rotation.norm() > 0.0) {
        C.linear() = Eigen::AngleAxisd(rotation.norm(), rotation.normalized()).toRotationMatrix();
    }
    // About p_n, then dz along z: q -> p_n + R (q - p_n) + gain dz e_z.
    C.translation() = p_n - C.linear() * p_n + Eigen::Vector3d(0.0, 0.0, config_.gain * x(2));
    for (Sample& s : window_) s.p_world = C * s.p_world;
    ++corrections_;
    return C;
}

}  // namespace sonarmap::frontend
