#include "backend/surfel_icp.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "frontend/registration.hpp"

namespace sonarmap::backend {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

constexpr double kDegenerateRatio = 0.003;  // eigenvalues below this share of the largest

std::uint64_t Key(int x, int y, int z) {
    // 21 bits a coordinate, offset so negative voxels stay distinct.
    const auto part = [](int v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFF; };
    return part(x) << 42 | part(y) << 21 | part(z);
}

Eigen::Vector3i VoxelOf(const Eigen::Vector3d& p, double voxel_m) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / voxel_m)),
                           static_cast<int>(std::floor(p.y() / voxel_m)),
                           static_cast<int>(std::floor(p.z() / voxel_m)));
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
    Eigen::Matrix3d s;
    s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return s;
}

}  // namespace

SurfelMap::SurfelMap(const std::vector<Eigen::Vector3d>& points, double voxel_m, double sample_m,
                     int min_points)
    : voxel_m_(voxel_m) {
    // Thin to one point a sample cell (the first), then group by voxel.
    std::unordered_map<std::uint64_t, std::vector<Eigen::Vector3d>> voxels;
    std::unordered_map<std::uint64_t, bool> sampled;
    for (const Eigen::Vector3d& p : points) {
        const Eigen::Vector3i cell = VoxelOf(p, sample_m);
        if (!sampled.emplace(Key(cell.x(), cell.y(), cell.z()), true).second) continue;
        const Eigen::Vector3i v = VoxelOf(p, voxel_m);
        voxels[Key(v.x(), v.y(), v.z())].push_back(p);
    }
    for (auto& [key, members] : voxels) {
        if (static_cast<int>(members.size()) < min_points) continue;
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (const Eigen::Vector3d& p : members) centroid += p;
        centroid /= static_cast<double>(members.size());
        Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
        for (const Eigen::Vector3d& p : members) {
            covariance += (p - centroid) * (p - centroid).transpose();
        }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
        const Eigen::Vector3d lambda = eigen.eigenvalues();  // ascending
        // A surface patch: thin in one direction against the other two.
        if (!(lambda(0) < 0.1 * lambda(1))) continue;
        index_.emplace_back(key, static_cast<int>(surfels_.size()));
        surfels_.push_back({eigen.eigenvectors().col(0), std::move(members)});
    }
    std::sort(index_.begin(), index_.end());
}

bool SurfelMap::Nearest(const Eigen::Vector3d& p, Eigen::Vector3d* point, Eigen::Vector3d* normal,
                        double* distance_m) const {
    const Eigen::Vector3i v = VoxelOf(p, voxel_m_);
    double best = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d* best_point = nullptr;
    const Eigen::Vector3d* best_normal = nullptr;
    for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dz = -1; dz <= 1; ++dz) {
                const std::uint64_t key = Key(v.x() + dx, v.y() + dy, v.z() + dz);
                const auto it = std::lower_bound(index_.begin(), index_.end(), key,
                                                 [](const std::pair<std::uint64_t, int>& e,
                                                    std::uint64_t k) { return e.first < k; });
                if (it == index_.end() || it->first != key) continue;
                const Surfel& s = surfels_[it->second];
                for (const Eigen::Vector3d& q : s.points) {
                    const double d = (q - p).squaredNorm();
                    if (d < best) best = d, best_point = &q, best_normal = &s.normal;
                }
            }
        }
    }
    if (best_point == nullptr) return false;
    *point = *best_point;
    *normal = *best_normal;
    *distance_m = std::sqrt(best);
    return true;
}

SurfelIcpResult AlignPointToPlane(const std::vector<Eigen::Vector3d>& source, const SurfelMap& map,
                                  const Eigen::Isometry3d& T_initial, double max_distance_m,
                                  int max_iterations, const GravityConstraint& gravity) {
    SurfelIcpResult result;
    result.T = T_initial;
    const double kappa = 0.5 * map.voxel_m();  // Geman-McClure scale of Eq. (2)
    Matrix6d H = Matrix6d::Zero();
    for (int iteration = 0; iteration < max_iterations; ++iteration) {
        H.setZero();
        Vector6d g = Vector6d::Zero();
        double sum_sq = 0.0, sum_range = 0.0;
        int count = 0;
        for (const Eigen::Vector3d& p : source) {
            const Eigen::Vector3d q = result.T * p;
            Eigen::Vector3d c, n;
            double d = 0.0;
            if (!map.Nearest(q, &c, &n, &d) || d > max_distance_m) continue;
            const double r = n.dot(q - c);
            Eigen::Matrix<double, 1, 6> J;
            J.head<3>() = n.transpose();
            J.tail<3>() = -n.transpose() * Skew(q);
            const double w = kappa * kappa / ((kappa + r * r) * (kappa + r * r));
            H += w * J.transpose() * J;
            g += w * J.transpose() * r;
            sum_sq += r * r;
            sum_range += q.norm();
            ++count;
        }
        result.correspondences = count;
        result.iterations = iteration + 1;
        if (count < 6) break;
        result.rms_m = std::sqrt(sum_sq / count);
        // Degeneracy-aware step (Zhang, Kaess and Singh 2016): move only along directions
        // the geometry constrains; along the others (a tunnel's axis, its roll) the initial
        // estimate stands instead of drifting on noise.
        // Rotations are scaled by the mean lever arm so both halves are in metres.
        Matrix6d H_step = H;
        if (gravity.weight > 0.0) {  // Eq. (3)
            const Eigen::Matrix3d Rt = result.T.linear().transpose();
            const Eigen::Vector3d r_g = Rt * gravity.up_target - gravity.up_source;
            const Eigen::Matrix3d J_g = Rt * Skew(gravity.up_target);
            H_step.bottomRightCorner<3, 3>() += gravity.weight * J_g.transpose() * J_g;
            g.tail<3>() += gravity.weight * J_g.transpose() * r_g;
        }
        const double lever_m = std::max(1.0, sum_range / count);
        Vector6d scale;
        scale << 1.0, 1.0, 1.0, lever_m, lever_m, lever_m;
        const Matrix6d H_scaled =
            scale.asDiagonal().inverse() * H_step * scale.asDiagonal().inverse();
        const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(H_scaled);
        const Vector6d lambda = eigen.eigenvalues();
        const Matrix6d V = eigen.eigenvectors();
        const Vector6d projected = V.transpose() * (-g.cwiseQuotient(scale));
        Vector6d step = Vector6d::Zero();
        for (int k = 0; k < 6; ++k) {
            if (lambda(k) > kDegenerateRatio * lambda(5)) step(k) = projected(k) / lambda(k);
        }
        const Vector6d dx = (V * step).cwiseQuotient(scale);
        if (!dx.allFinite()) break;
        result.T = frontend::ExpSe3(dx) * result.T;
        if (dx.norm() < 1e-4) {  // 0.1 mm and 0.006 deg
            result.converged = true;
            break;
        }
    }
    result.hessian = H;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(H.topLeftCorner<3, 3>());
    const Eigen::Vector3d lambda = eigen.eigenvalues();
    result.constraint_ratio = lambda(2) > 0.0 ? lambda(0) / lambda(2) : 0.0;
    return result;
}

}  // namespace sonarmap::backend
