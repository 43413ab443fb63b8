#include "frontend/registration.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cmath>

namespace sonarmap::frontend {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return m;
}

struct NormalEquations {
    Matrix6d JTJ = Matrix6d::Zero();
    Vector6d JTr = Vector6d::Zero();
    int count = 0;

    NormalEquations& operator+=(const NormalEquations& o) {
        JTJ += o.JTJ;
        JTr += o.JTr;
        count += o.count;
        return *this;
    }
};

// Eqs. (1), (2): association and the weighted sums over a range of source points.
NormalEquations BuildNormalEquations(const std::vector<Eigen::Vector3d>& source_sonar,
                                     const VoxelHashMap& map, const Eigen::Isometry3d& T,
                                     double max_correspondence_m, double kernel_m) {
    const double kappa2 = kernel_m * kernel_m;
    constexpr size_t kGrain = 512;
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<size_t>(0, source_sonar.size(), kGrain), NormalEquations{},
        [&](const tbb::blocked_range<size_t>& range, NormalEquations sums) {
            Eigen::Vector3d q;
            double distance_m = 0.0;
            Eigen::Matrix<double, 3, 6> J;
            J.leftCols<3>().setIdentity();
            for (size_t i = range.begin(); i != range.end(); ++i) {
                const Eigen::Vector3d p_world = T * source_sonar[i];
                if (!map.ClosestNeighbour(p_world, &q, &distance_m) ||
                    distance_m > max_correspondence_m) {
                    continue;
                }
                const Eigen::Vector3d r = p_world - q;
                const double s = kernel_m + r.squaredNorm();
                const double w = kappa2 / (s * s);
                J.rightCols<3>() = -Skew(p_world);
                sums.JTJ.noalias() += w * J.transpose() * J;
                sums.JTr.noalias() += w * J.transpose() * r;
                ++sums.count;
            }
            return sums;
        },
        [](NormalEquations a, const NormalEquations& b) { return a += b; });
}

}  // namespace

Eigen::Isometry3d ExpSe3(const Vector6d& dx) {
    const Eigen::Vector3d rho = dx.head<3>();
    const Eigen::Vector3d phi = dx.tail<3>();
    const double theta = phi.norm();
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Matrix3d V = Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d K = Skew(phi);
    if (theta < 1e-10) {
        R += K;
        V += 0.5 * K;
    } else {
        const double a = std::sin(theta) / theta;
        const double b = (1.0 - std::cos(theta)) / (theta * theta);
        const double c = (theta - std::sin(theta)) / (theta * theta * theta);
        R += a * K + b * K * K;
        V += b * K + c * K * K;
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    T.translation() = V * rho;
    return T;
}

RegistrationResult RegisterScan(const std::vector<Eigen::Vector3d>& source_sonar,
                                const VoxelHashMap& map, const Eigen::Isometry3d& T_initial,
                                double max_correspondence_m, double kernel_m,
                                const RegistrationConfig& config,
                                const std::optional<DepthObservation>& depth) {
    RegistrationResult result;
    result.T_world_sonar = T_initial;
    if (map.empty() || source_sonar.empty()) return result;
    for (int iteration = 0; iteration < config.max_iterations; ++iteration) {
        NormalEquations eq = BuildNormalEquations(source_sonar, map, result.T_world_sonar,
                                                  max_correspondence_m, kernel_m);
        result.iterations = iteration + 1;
        result.correspondences = eq.count;
        if (eq.count < config.min_correspondences) return result;
        if (depth.has_value() && depth->weight > 0.0) {
            // Eq. (3).
            const Eigen::Vector3d t = result.T_world_sonar.translation();
            Vector6d J_d;
            J_d << 0, 0, 1, t.y(), -t.x(), 0;
            const double r_d = t.z() - depth->z_world_m;
            eq.JTJ.noalias() += depth->weight * J_d * J_d.transpose();
            eq.JTr.noalias() += depth->weight * J_d * r_d;
        }
        // Eq. (4).
        const Vector6d dx = eq.JTJ.ldlt().solve(-eq.JTr);
        if (!dx.allFinite()) return result;
        result.T_world_sonar = ExpSe3(dx) * result.T_world_sonar;
        if (dx.norm() < config.convergence_step) {
            result.converged = true;
            break;
        }
    }
    return result;
}

}  // namespace sonarmap::frontend
