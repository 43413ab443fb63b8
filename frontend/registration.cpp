#include "frontend/registration.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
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

// The weighted sums of Eq. (4) kept in the compact form J_i's structure allows: with
// S = [p]_x, J^T J = [[I, -S], [S, S^T S]] and S^T S = |p|^2 I - p p^T, J^T r = (r, p x r).
// Per point that is 19 multiply-adds instead of the 6 x 3 x 6 product.
struct MomentSums {
    double w = 0.0;
    Eigen::Vector3d wp = Eigen::Vector3d::Zero();
    Eigen::Matrix3d wppT = Eigen::Matrix3d::Zero();  // lower triangle only until Expand
    Eigen::Vector3d wr = Eigen::Vector3d::Zero();
    Eigen::Vector3d wpxr = Eigen::Vector3d::Zero();
    // Point-to-plane rows, J = (n, p x n), summed as they are.
    Matrix6d plane_JTJ = Matrix6d::Zero();
    Vector6d plane_JTr = Vector6d::Zero();
    int count = 0;

    MomentSums& operator+=(const MomentSums& o) {
        plane_JTJ += o.plane_JTJ;
        plane_JTr += o.plane_JTr;
        w += o.w;
        wp += o.wp;
        wppT += o.wppT;
        wr += o.wr;
        wpxr += o.wpxr;
        count += o.count;
        return *this;
    }
};

struct NormalEquations {
    Matrix6d JTJ = Matrix6d::Zero();
    Vector6d JTr = Vector6d::Zero();
    int count = 0;
};

NormalEquations Expand(const MomentSums& m) {
    NormalEquations eq;
    Eigen::Matrix3d wppT = m.wppT;
    wppT(0, 1) = wppT(1, 0);
    wppT(0, 2) = wppT(2, 0);
    wppT(1, 2) = wppT(2, 1);
    const Eigen::Matrix3d S = Skew(m.wp);
    eq.JTJ.topLeftCorner<3, 3>() = m.w * Eigen::Matrix3d::Identity();
    eq.JTJ.topRightCorner<3, 3>() = -S;
    eq.JTJ.bottomLeftCorner<3, 3>() = S;
    eq.JTJ.bottomRightCorner<3, 3>() = wppT.trace() * Eigen::Matrix3d::Identity() - wppT;
    eq.JTr.head<3>() = m.wr;
    eq.JTr.tail<3>() = m.wpxr;
    eq.JTJ += m.plane_JTJ;
    eq.JTr += m.plane_JTr;
    eq.count = m.count;
    return eq;
}

// Eqs. (1), (2): association and the weighted sums over a range of source points.
// Eq. (2) for a residual of squared norm r2.
inline double GemanMcClure(double r2, double kernel_m) {
    const double s = kernel_m + r2;
    return kernel_m * kernel_m / (s * s);
}

void AddPointToPoint(const Eigen::Vector3d& p, const Eigen::Vector3d& q, double kernel_m,
                     MomentSums* sums) {
    const Eigen::Vector3d r = p - q;
    const double w = GemanMcClure(r.squaredNorm(), kernel_m);
    const Eigen::Vector3d wp = w * p;
    sums->w += w;
    sums->wp += wp;
    sums->wppT(0, 0) += wp.x() * p.x();
    sums->wppT(1, 0) += wp.y() * p.x();
    sums->wppT(2, 0) += wp.z() * p.x();
    sums->wppT(1, 1) += wp.y() * p.y();
    sums->wppT(2, 1) += wp.z() * p.y();
    sums->wppT(2, 2) += wp.z() * p.z();
    sums->wr += w * r;
    sums->wpxr += wp.cross(r);
}

// Eq. (1b): r = n . (p - q), J = (n, p x n).
void AddPointToPlane(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& n,
                     double kernel_m, MomentSums* sums) {
    const double r = n.dot(p - q);
    const double w = GemanMcClure(r * r, kernel_m);
    Vector6d J;
    J.head<3>() = n;
    J.tail<3>() = p.cross(n);
    sums->plane_JTJ.noalias() += (w * J) * J.transpose();
    sums->plane_JTr.noalias() += (w * r) * J;
}

// Every `stride`-th source point takes part.
// memos[i]: source point i's last nearest-point answer (VoxelHashMap::NearestMemo), one per
// source point; each range of the reduction touches only its own points' entries.
NormalEquations BuildNormalEquations(const std::vector<Eigen::Vector3d>& source_sonar,
                                     size_t stride, const VoxelHashMap& map,
                                     const Eigen::Isometry3d& T, double max_correspondence_m,
                                     double kernel_m, bool point_to_plane,
                                     std::vector<VoxelHashMap::NearestMemo>* memos) {
    constexpr size_t kGrain = 512;
    const size_t n = (source_sonar.size() + stride - 1) / stride;
    const MomentSums total = tbb::parallel_deterministic_reduce(
        tbb::blocked_range<size_t>(0, n, std::max<size_t>(1, kGrain / stride)), MomentSums{},
        [&](const tbb::blocked_range<size_t>& range, MomentSums sums) {
            Eigen::Vector3d q, normal;
            double distance_m = 0.0;
            for (size_t k = range.begin(); k != range.end(); ++k) {
                const Eigen::Vector3d p = T * source_sonar[k * stride];
                VoxelHashMap::NearestMemo* memo = &(*memos)[k * stride];
                if (point_to_plane) {
                    if (!map.ClosestSurface(p, &q, &normal, &distance_m, memo) ||
                        distance_m > max_correspondence_m) {
                        continue;
                    }
                    // Voxels without a plane (too few points, edges, clutter) give no residual:
                    // a point-to-point one there would bring back its sampling bias.
                    if (normal.squaredNorm() < 0.5) continue;
                    AddPointToPlane(p, q, normal, kernel_m, &sums);
                } else {
                    if (!map.ClosestNeighbour(p, &q, &distance_m, memo) ||
                        distance_m > max_correspondence_m) {
                        continue;
                    }
                    AddPointToPoint(p, q, kernel_m, &sums);
                }
                ++sums.count;
            }
            return sums;
        },
        [](MomentSums a, const MomentSums& b) { return a += b; });
    return Expand(total);
}

// Eqs. (3), (3b) and (3c) into the normal equations at the estimate T.
void AddAiding(const Eigen::Isometry3d& T, const RegistrationAiding& aiding, NormalEquations* eq) {
    if (aiding.depth && aiding.depth->weight > 0.0) {
        const Eigen::Vector3d t = T.translation();
        Vector6d J_d;
        J_d << 0, 0, 1, t.y(), -t.x(), 0;
        const double r_d = t.z() - aiding.depth->z_world_m;
        eq->JTJ.noalias() += aiding.depth->weight * J_d * J_d.transpose();
        eq->JTr.noalias() += aiding.depth->weight * J_d * r_d;
    }
    if (aiding.gravity && aiding.gravity->weight > 0.0) {
        const Eigen::Matrix3d Rt = T.linear().transpose();
        const Eigen::Vector3d r_g = Rt.col(2) - aiding.gravity->up_sonar;
        const Eigen::Matrix3d J_g = Rt * Skew(Eigen::Vector3d::UnitZ());
        eq->JTJ.bottomRightCorner<3, 3>().noalias() +=
            aiding.gravity->weight * J_g.transpose() * J_g;
        eq->JTr.tail<3>().noalias() += aiding.gravity->weight * J_g.transpose() * r_g;
    }
    if (aiding.motion) {
        const MotionPriorObservation& m = *aiding.motion;
        const Eigen::Vector3d t = T.translation();
        const Eigen::Vector3d r_t = t - m.T_world_sonar.translation();
        Eigen::Matrix<double, 3, 6> J_t;
        J_t.leftCols<3>().setIdentity();
        J_t.rightCols<3>() = -Skew(t);
        eq->JTJ.noalias() += m.translation_weight * J_t.transpose() * J_t;
        eq->JTr.noalias() += m.translation_weight * J_t.transpose() * r_t;
        const Eigen::AngleAxisd r_R(T.linear() * m.T_world_sonar.linear().transpose());
        eq->JTJ.bottomRightCorner<3, 3>().diagonal().array() += m.rotation_weight;
        eq->JTr.tail<3>().noalias() += m.rotation_weight * r_R.angle() * r_R.axis();
    }
}

// |dx| as the sonar sees it: its origin moves by rho + phi x t (the left perturbation turns
// about the world origin), it turns by phi. Unlike |dx| itself this does not grow with the
// distance from the world origin: 1e-5 rad at 200 m is 2 mm of rho but no motion of the sonar.
Vector6d SensorStep(const Vector6d& dx, const Eigen::Vector3d& t) {
    Vector6d local;
    local.head<3>() = dx.head<3>() + dx.tail<3>().cross(t);
    local.tail<3>() = dx.tail<3>();
    return local;
}

double SensorStepNorm(const Vector6d& dx, const Eigen::Vector3d& t) {
    return SensorStep(dx, t).norm();
}

// Point-to-point ICP creeps along smooth walls: successive Gauss-Newton steps point the same
// way and shrink by a near-constant ratio rho (0.8-0.9 in the simulated tunnels), a linear
// convergence whose remaining path is the geometric series step / (1 - rho). When the last two
// fine steps are that parallel, this is the factor that takes the series' sum at once (Aitken's
// extrapolation), capped; 1 otherwise. The convergence test still uses the plain step, so the
// result is the same fixed point, reached in fewer iterations.
double ExtrapolationFactor(const Vector6d& step, const Vector6d& previous, double max_factor) {
    const double previous2 = previous.squaredNorm();
    const double step2 = step.squaredNorm();
    if (!(max_factor > 1.0) || previous2 <= 0.0 || step2 <= 0.0) return 1.0;
    const double dot = step.dot(previous);
    if (dot * dot < 0.9 * step2 * previous2 || dot <= 0.0) return 1.0;  // cos < 0.95
    const double rho = dot / previous2;
    if (rho >= 1.0) return 1.0;
    return std::min(1.0 / (1.0 - rho), max_factor);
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
                                const RegistrationAiding& aiding) {
    RegistrationResult result;
    result.T_world_sonar = T_initial;
    if (map.empty() || source_sonar.empty()) return result;
    // Coarse to fine: while the steps are large, every coarse_stride-th point gives the same
    // direction at a fraction of the cost; the steps that decide the result use every point.
    size_t stride = static_cast<size_t>(std::max(1, config.coarse_stride));
    Vector6d previous_step = Vector6d::Zero();  // the last fine step, at the sonar
    bool have_previous = false;
    double previous_norm = 0.0;  // the last fine Gauss-Newton step's sensor norm
    std::vector<VoxelHashMap::NearestMemo> memos(source_sonar.size());
    for (int iteration = 0; iteration < config.max_iterations; ++iteration) {
        NormalEquations eq =
            BuildNormalEquations(source_sonar, stride, map, result.T_world_sonar,
                                 max_correspondence_m, kernel_m, config.point_to_plane, &memos);
        result.iterations = iteration + 1;
        result.correspondences = eq.count * static_cast<int>(stride);
        if (result.correspondences < config.min_correspondences) return result;
        AddAiding(result.T_world_sonar, aiding, &eq);
        // Eq. (4).
        const Vector6d dx = eq.JTJ.ldlt().solve(-eq.JTr);
        if (!dx.allFinite()) return result;
        const double step = SensorStepNorm(dx, result.T_world_sonar.translation());
        result.T_world_sonar = ExpSe3(dx) * result.T_world_sonar;
        if (stride > 1) {
            // Halve the stride once the step is below coarse_step (stride / coarse_stride)^2:
            // 1 cm on every 4th point, 2.5 mm on every 2nd, then every point to convergence.
            const double level = static_cast<double>(stride) / std::max(1, config.coarse_stride);
            if (step < config.coarse_step * level * level) stride /= 2;
            continue;
        }
        // With converge_on_remaining, what is left of a series shrinking by rho (config.hpp).
        const double ratio = previous_norm > 0.0 ? step / previous_norm : 1.0;
        const double remaining = config.converge_on_remaining && ratio < 1.0
                                     ? step / (1.0 - std::min(ratio, 0.95))
                                     : step;
        previous_norm = step;
        if (remaining < config.convergence_step) {
            result.converged = true;
            break;
        }
        const Vector6d sensor_step = SensorStep(dx, result.T_world_sonar.translation());
        const double factor = have_previous ? ExtrapolationFactor(sensor_step, previous_step,
                                                                  config.max_extrapolation)
                                            : 1.0;
        if (factor > 1.0) {
            result.T_world_sonar = ExpSe3((factor - 1.0) * dx) * result.T_world_sonar;
            have_previous = false;  // the next step starts a new series
        } else {
            previous_step = sensor_step;
            have_previous = true;
        }
    }
    return result;
}

}  // namespace sonarmap::frontend
