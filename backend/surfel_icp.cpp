#include "backend/surfel_icp.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/nearest_two.hpp"
#include "frontend/registration.hpp"

namespace sonarmap::backend {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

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

// MurmurHash3's finaliser: every bit of the key reaches the low bits that pick the slot. (A
// multiply and shift kept only z and the low bits of y there: voxels along x, a tunnel's axis in
// the submap's frame, shared a slot and the probes ran along the whole tunnel.)
size_t Hash(std::uint64_t key) {
    key ^= key >> 33;
    key *= 0xff51afd7ed558ccdull;
    key ^= key >> 33;
    key *= 0xc4ceb9fe1a85ec53ull;
    key ^= key >> 33;
    return static_cast<size_t>(key);
}

// Eq. (2)'s sums over a range of source points.
struct PlaneSums {
    Matrix6d H = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    double sum_sq = 0.0, sum_range = 0.0;
    int count = 0;
    PlaneSums& operator+=(const PlaneSums& o) {
        H += o.H;
        g += o.g;
        sum_sq += o.sum_sq;
        sum_range += o.sum_range;
        count += o.count;
        return *this;
    }
};

// The 27 voxel offsets in the order Nearest visits them: ring 0 (own), 1 (faces), 2 (edges),
// 3 (corners), each ring in dx, dy, dz order.
constexpr std::array<std::array<int, 3>, 27> RingOrder() {
    std::array<std::array<int, 3>, 27> order{};
    size_t n = 0;
    for (int ring = 0; ring <= 3; ++ring) {
        for (int dx = -1; dx <= 1; ++dx) {
            for (int dy = -1; dy <= 1; ++dy) {
                for (int dz = -1; dz <= 1; ++dz) {
                    const int r = (dx < 0 ? -dx : dx) + (dy < 0 ? -dy : dy) + (dz < 0 ? -dz : dz);
                    if (r == ring) order[n++] = {dx, dy, dz};
                }
            }
        }
    }
    return order;
}
constexpr std::array<std::array<int, 3>, 27> kRingOrder = RingOrder();

}  // namespace

SurfelMap::SurfelMap(const std::vector<Eigen::Vector3d>& points, double voxel_m, double sample_m,
                     int min_points)
    : voxel_m_(voxel_m) {
    Build(points, nullptr, sample_m, min_points);
}

SurfelMap::SurfelMap(const std::vector<Eigen::Vector3d>& points,
                     const std::vector<Eigen::Vector3d>& viewpoints, double voxel_m,
                     double sample_m, int min_points)
    : voxel_m_(voxel_m), oriented_(viewpoints.size() == points.size()) {
    assert(oriented_ && "SurfelMap: one viewpoint a point");
    Build(points, oriented_ ? &viewpoints : nullptr, sample_m, min_points);
}

void SurfelMap::Build(const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>* viewpoints, double sample_m,
                      int min_points) {
    // Thin to one point a sample cell (the first), then group by voxel; `towards` sums the
    // directions to the sensors that saw a voxel's points. The sample cells seen so far are an
    // open-addressing set (Key() leaves the top bit clear, so ~0 marks a free slot): a submap
    // holds ~10^5 points, and a node-based set allocated one node each (the same loops;
    // cave300_s2's verification 1-7 % faster, docs/benchmarks.md "Session 40").
    struct Members {
        std::vector<Eigen::Vector3d> points;
        Eigen::Vector3d towards = Eigen::Vector3d::Zero();
    };
    constexpr std::uint64_t kFree = ~std::uint64_t{0};
    size_t sample_slots = 16;
    while (sample_slots < 2 * points.size()) sample_slots *= 2;
    std::vector<std::uint64_t> sampled(sample_slots, kFree);
    std::unordered_map<std::uint64_t, Members> voxels;
    for (size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d& p = points[i];
        const Eigen::Vector3i cell = VoxelOf(p, sample_m);
        const std::uint64_t cell_key = Key(cell.x(), cell.y(), cell.z());
        size_t slot = Hash(cell_key) & (sample_slots - 1);
        while (sampled[slot] != kFree && sampled[slot] != cell_key) {
            slot = (slot + 1) & (sample_slots - 1);
        }
        if (sampled[slot] == cell_key) continue;
        sampled[slot] = cell_key;
        const Eigen::Vector3i v = VoxelOf(p, voxel_m_);
        Members& m = voxels[Key(v.x(), v.y(), v.z())];
        m.points.push_back(p);
        if (viewpoints != nullptr) m.towards += ((*viewpoints)[i] - p).normalized();
    }
    std::vector<std::uint64_t> keys;  // of surfels_
    for (auto& [key, voxel] : voxels) {
        std::vector<Eigen::Vector3d>& members = voxel.points;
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
        Eigen::Vector3d normal = eigen.eigenvectors().col(0);
        if (normal.dot(voxel.towards) < 0.0) normal = -normal;  // towards the sensors
        keys.push_back(key);
        const double view_cos =
            viewpoints != nullptr ? normal.dot(voxel.towards) / static_cast<double>(members.size())
                                  : 1.0;
        surfels_.push_back({normal, std::move(members), view_cos});
    }
    size_t size = 16;
    while (size < 2 * keys.size()) size *= 2;
    table_.assign(size, Slot{});
    for (size_t i = 0; i < keys.size(); ++i) {
        size_t slot = Hash(keys[i]) & (size - 1);
        while (table_[slot].surfel >= 0) slot = (slot + 1) & (size - 1);
        table_[slot] = Slot{keys[i], static_cast<int>(i)};
    }
}

size_t SurfelMap::LongestProbe() const {
    const size_t mask = table_.size() - 1;
    size_t longest = 0;
    for (size_t slot = 0; slot < table_.size(); ++slot) {
        if (table_[slot].surfel < 0) continue;
        longest = std::max(longest, ((slot - Hash(table_[slot].key)) & mask) + 1);
    }
    return longest;
}

int SurfelMap::Find(std::uint64_t key) const {
    const size_t mask = table_.size() - 1;
    for (size_t slot = Hash(key) & mask;; slot = (slot + 1) & mask) {
        if (table_[slot].surfel < 0) return -1;
        if (table_[slot].key == key) return table_[slot].surfel;
    }
}

bool SurfelMap::SurfaceAt(const Eigen::Vector3d& p, Eigen::Vector3d* normal,
                          double* view_cos) const {
    const Eigen::Vector3i v = VoxelOf(p, voxel_m_);
    const int found = Find(Key(v.x(), v.y(), v.z()));
    if (found < 0) return false;
    const Surfel& s = surfels_[static_cast<size_t>(found)];
    *normal = s.normal;
    if (view_cos != nullptr) *view_cos = s.view_cos;
    return true;
}

// The 27 voxels around p's, its own first: a neighbour whose nearest face or edge or corner is
// already farther than the best point cannot hold a nearer one and is skipped (the same answer
// as visiting all 27). With `memo`, its answer is reused while it holds (NearestMemo).
bool SurfelMap::Nearest(const Eigen::Vector3d& p, Eigen::Vector3d* point, Eigen::Vector3d* normal,
                        double* distance_m, NearestMemo* memo, double* view_cos) const {
    const Eigen::Vector3i v = VoxelOf(p, voxel_m_);
    const std::uint64_t own = Key(v.x(), v.y(), v.z());
    if (memo != nullptr && memo->surfel >= 0 && memo->voxel == own &&
        (p - memo->from).squaredNorm() < memo->margin * memo->margin) {
        const Surfel& s = surfels_[static_cast<size_t>(memo->surfel)];
        *point = s.points[static_cast<size_t>(memo->point)];
        *normal = s.normal;
        *distance_m = (*point - p).norm();
        if (view_cos) *view_cos = s.view_cos;
        return true;
    }
    // Squared distance from p to the voxel's lower and upper face along each axis.
    const Eigen::Vector3d offset = p / voxel_m_ - v.cast<double>();
    Eigen::Vector3d below2, above2;
    for (int a = 0; a < 3; ++a) {
        below2(a) = std::pow(offset(a) * voxel_m_, 2);
        above2(a) = std::pow((1.0 - offset(a)) * voxel_m_, 2);
    }
    NearestTwo<double> nearest{std::numeric_limits<double>::infinity(),
                               std::numeric_limits<double>::infinity()};
    int best_surfel = -1, best_point = -1;
    // Own voxel, then the 6 face, 12 edge and 8 corner neighbours.
    for (const std::array<int, 3>& d : kRingOrder) {
        double bound2 = 0.0;
        for (int a = 0; a < 3; ++a) {
            bound2 += d[a] < 0 ? below2(a) : d[a] > 0 ? above2(a) : 0.0;
        }
        if (bound2 >= nearest.best2) {
            nearest.Bound(bound2);
            continue;
        }
        const int found = Find(Key(v.x() + d[0], v.y() + d[1], v.z() + d[2]));
        if (found < 0) continue;
        const Surfel& s = surfels_[static_cast<size_t>(found)];
        for (size_t i = 0; i < s.points.size(); ++i) {
            const bool nearer = nearest.Offer((s.points[i] - p).squaredNorm());
            best_surfel = nearer ? found : best_surfel;
            best_point = nearer ? static_cast<int>(i) : best_point;
        }
    }
    const double best2 = nearest.best2, second2 = nearest.second2;
    if (memo != nullptr) {
        memo->surfel = best_surfel;
        memo->point = best_point;
        memo->voxel = own;
        memo->from = p;
        // Slightly under the bound, for rounding.
        memo->margin = best_surfel < 0 ? 0.0 : 0.499 * (std::sqrt(second2) - std::sqrt(best2));
    }
    if (best_surfel < 0) return false;
    const Surfel& s = surfels_[static_cast<size_t>(best_surfel)];
    *point = s.points[static_cast<size_t>(best_point)];
    *normal = s.normal;
    *distance_m = std::sqrt(best2);
    if (view_cos) *view_cos = s.view_cos;
    return true;
}

SurfelIcpResult AlignPointToPlane(const std::vector<Eigen::Vector3d>& source, const SurfelMap& map,
                                  const Eigen::Isometry3d& T_initial, double max_distance_m,
                                  int max_iterations, const GravityConstraint& gravity,
                                  const SurfaceGate& surfaces, double degenerate_ratio) {
    SurfelIcpResult result;
    result.T = T_initial;
    const double kappa = 0.5 * map.voxel_m();  // Geman-McClure scale of Eq. (2)
    Matrix6d H = Matrix6d::Zero();
    std::vector<SurfelMap::NearestMemo> memos(source.size());  // one per source point
    const bool gated = map.oriented() && surfaces.source_normals != nullptr &&
                       surfaces.source_view_cos != nullptr &&
                       surfaces.source_normals->size() == source.size() &&
                       surfaces.source_view_cos->size() == source.size();
    for (int iteration = 0; iteration < max_iterations; ++iteration) {
        const PlaneSums sums = tbb::parallel_deterministic_reduce(
            tbb::blocked_range<size_t>(0, source.size(), 256), PlaneSums{},
            [&](const tbb::blocked_range<size_t>& range, PlaneSums part) {
                for (size_t i = range.begin(); i != range.end(); ++i) {
                    if (gated) {
                        const Eigen::Vector3d& ns = (*surfaces.source_normals)[i];
                        if (ns.isZero() || (*surfaces.source_view_cos)[i] < surfaces.min_view_cos) {
                            continue;
                        }
                    }
                    const Eigen::Vector3d q = result.T * source[i];
                    Eigen::Vector3d c, n;
                    double d = 0.0, view_cos = 1.0;
                    if (!map.Nearest(q, &c, &n, &d, &memos[i], &view_cos) || d > max_distance_m) {
                        continue;
                    }
                    if (gated && (view_cos < surfaces.min_view_cos ||
                                  n.dot(result.T.linear() * (*surfaces.source_normals)[i]) <
                                      surfaces.min_normal_cos)) {
                        continue;
                    }
                    const double r = n.dot(q - c);
                    Eigen::Matrix<double, 1, 6> J;
                    J.head<3>() = n.transpose();
                    J.tail<3>() = -n.transpose() * Skew(q);
                    const double w = kappa * kappa / ((kappa + r * r) * (kappa + r * r));
                    part.H.noalias() += w * J.transpose() * J;
                    part.g.noalias() += w * J.transpose() * r;
                    part.sum_sq += r * r;
                    part.sum_range += q.norm();
                    ++part.count;
                }
                return part;
            },
            [](PlaneSums a, const PlaneSums& b) { return a += b; });
        H = sums.H;
        Vector6d g = sums.g;
        const double sum_sq = sums.sum_sq, sum_range = sums.sum_range;
        const int count = sums.count;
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
            if (lambda(k) > degenerate_ratio * lambda(5)) step(k) = projected(k) / lambda(k);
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
