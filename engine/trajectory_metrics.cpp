#include "engine/trajectory_metrics.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

namespace sonarmap::engine {
namespace {

struct Matched {
    std::vector<Eigen::Isometry3d> est, gt;
};

Matched Match(const Trajectory& estimate, const Trajectory& ground_truth, double max_offset_s) {
    Matched m;
    for (const StampedPose& e : estimate.poses()) {
        const auto gt = ground_truth.Nearest(e.stamp_s, max_offset_s);
        if (!gt) continue;
        m.est.push_back(e.pose);
        m.gt.push_back(*gt);
    }
    return m;
}

double Rmse(double sum2, size_t n) { return n > 0 ? std::sqrt(sum2 / n) : 0.0; }

// Umeyama (1991) without scale: R, t minimising sum |gt_i - (R est_i + t)|^2.
Eigen::Isometry3d Umeyama(const std::vector<Eigen::Vector3d>& est,
                          const std::vector<Eigen::Vector3d>& gt) {
    Eigen::Vector3d mean_e = Eigen::Vector3d::Zero(), mean_g = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < est.size(); ++i) mean_e += est[i], mean_g += gt[i];
    mean_e /= est.size();
    mean_g /= gt.size();
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < est.size(); ++i) cov += (gt[i] - mean_g) * (est[i] - mean_e).transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) S(2, 2) = -1.0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = svd.matrixU() * S * svd.matrixV().transpose();
    T.translation() = mean_g - T.linear() * mean_e;
    return T;
}

}  // namespace

Result<TrajectoryMetrics> EvaluateTrajectory(const Trajectory& estimate,
                                             const Trajectory& ground_truth,
                                             double max_stamp_offset_s, size_t step_poses) {
    const Matched m = Match(estimate, ground_truth, max_stamp_offset_s);
    const size_t n = m.est.size();
    if (n < 2) {
        return InvalidArgument("only " + std::to_string(n) +
                               " poses of the estimate match ground-truth stamps");
    }
    TrajectoryMetrics metrics;
    metrics.matched_poses = n;
    std::vector<double> s(n, 0.0);  // path length along the ground truth
    for (size_t i = 1; i < n; ++i) {
        s[i] = s[i - 1] + (m.gt[i].translation() - m.gt[i - 1].translation()).norm();
    }
    metrics.path_length_m = s.back();

    // Eq. (11).
    constexpr int kLengths = 10;
    std::vector<double> sum_by_length(kLengths, 0.0);
    std::vector<size_t> count_by_length(kLengths, 0);
    double sum = 0.0;
    const size_t step = step_poses > 0 ? step_poses : 1;
    for (size_t i = 0; i < n; i += step) {
        size_t j = i;
        for (int k = 0; k < kLengths; ++k) {
            const double length_m = 10.0 * (k + 1);
            while (j < n && s[j] - s[i] < length_m) ++j;
            if (j >= n) break;
            const Eigen::Isometry3d gt_rel = m.gt[i].inverse() * m.gt[j];
            const Eigen::Isometry3d est_rel = m.est[i].inverse() * m.est[j];
            const double e = (gt_rel.inverse() * est_rel).translation().norm() / length_m;
            sum += e;
            sum_by_length[k] += e;
            ++count_by_length[k];
            ++metrics.rte_segments;
        }
    }
    if (metrics.rte_segments > 0) metrics.rte_percent = 100.0 * sum / metrics.rte_segments;
    for (int k = 0; k < kLengths; ++k) {
        metrics.rte_percent_by_length.push_back(
            count_by_length[k] > 0 ? 100.0 * sum_by_length[k] / count_by_length[k] : 0.0);
        metrics.rte_segments_by_length.push_back(count_by_length[k]);
    }

    std::vector<Eigen::Vector3d> p_est(n), p_gt(n);
    for (size_t i = 0; i < n; ++i)
        p_est[i] = m.est[i].translation(), p_gt[i] = m.gt[i].translation();
    const Eigen::Isometry3d T_align = Umeyama(p_est, p_gt);
    const Eigen::Isometry3d T_anchor = m.gt.front() * m.est.front().inverse();
    double ate2 = 0.0, anchored2 = 0.0, z2 = 0.0;
    const double z_offset = p_est.front().z() - p_gt.front().z();
    for (size_t i = 0; i < n; ++i) {
        ate2 += (T_align * p_est[i] - p_gt[i]).squaredNorm();
        anchored2 += (T_anchor * p_est[i] - p_gt[i]).squaredNorm();
        const double dz = p_est[i].z() - z_offset - p_gt[i].z();
        z2 += dz * dz;
    }
    metrics.ate_rmse_m = Rmse(ate2, n);
    metrics.ate_anchored_rmse_m = Rmse(anchored2, n);
    metrics.z_rmse_m = Rmse(z2, n);
    metrics.end_point_error_m = (T_anchor * p_est.back() - p_gt.back()).norm();
    metrics.T_truth_estimate_aligned = T_align;
    metrics.T_truth_estimate_anchored = T_anchor;
    return metrics;
}

}  // namespace sonarmap::engine
