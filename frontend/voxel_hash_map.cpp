#include "frontend/voxel_hash_map.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>

#include "core/nearest_two.hpp"

namespace sonarmap::frontend {

VoxelHashMap::VoxelHashMap(double voxel_size_m, double max_distance_m, int max_points_per_voxel,
                           bool with_normals)
    : voxel_m_(voxel_size_m),
      max_distance_m_(max_distance_m),
      max_points_(max_points_per_voxel),
      with_normals_(with_normals) {
    Rehash(1 << 16);
}

void VoxelHashMap::Rehash(size_t table_size) {
    table_.assign(table_size, Slot{});
    const size_t mask = table_size - 1;
    for (size_t b = 0; b < keys_.size(); ++b) {
        size_t slot = hashes_[b] & mask;
        while (table_[slot].key != kEmpty) slot = (slot + 1) & mask;
        table_[slot] = Slot{keys_[b], static_cast<int>(b)};
    }
}

void VoxelHashMap::Update(const std::vector<Eigen::Vector3d>& points_world,
                          const Eigen::Vector3d& origin_world) {
    AddPoints(points_world);
    RemoveFarAway(origin_world);
}

void VoxelHashMap::AddPoints(const std::vector<Eigen::Vector3d>& points_world) {
    std::vector<int> touched;  // blocks whose normal needs updating
    if (with_normals_) touched.reserve(points_world.size());
    for (const Eigen::Vector3d& p : points_world) {
        const Voxel v = ToVoxel(p, voxel_m_);
        const std::uint64_t key = Key(v);
        const size_t hash = VoxelHash{}(v);
        int block = Find(key, hash);
        if (block < 0) {
            if (2 * (keys_.size() + 1) > table_.size()) Rehash(2 * table_.size());
            block = static_cast<int>(keys_.size());
            keys_.push_back(key);
            hashes_.push_back(hash);
            counts_.push_back(0);
            points_.resize(points_.size() + static_cast<size_t>(max_points_));
            moments_.emplace_back();
            normals_.push_back(Eigen::Vector3f::Zero());
            const size_t mask = table_.size() - 1;
            size_t slot = hash & mask;
            while (table_[slot].key != kEmpty) slot = (slot + 1) & mask;
            table_[slot] = Slot{key, block};
        }
        const size_t b = static_cast<size_t>(block);
        int& count = counts_[b];
        if (count < max_points_) {
            points_[b * max_points_ + count] = p.cast<float>();
            ++count;
        }
        if (!with_normals_) continue;
        Moments& m = moments_[b];
        const Eigen::Vector3d d = p - points_[b * max_points_].cast<double>();
        ++m.n;
        m.sum += d;
        m.outer.noalias() += d * d.transpose();
        touched.push_back(block);
    }
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    for (const int block : touched) UpdateNormal(static_cast<size_t>(block));
}

// The covariance's smallest eigenvector where the points spread over a plane: the smallest
// eigenvalue under a tenth of the middle one (thickness < ~0.3 of the extent), at least 5 points.
void VoxelHashMap::UpdateNormal(size_t block) {
    const Moments& m = moments_[block];
    normals_[block].setZero();
    if (m.n < 5) return;
    const Eigen::Vector3d mean = m.sum / m.n;
    const Eigen::Matrix3d covariance = m.outer / m.n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
    eigen.computeDirect(covariance);
    const Eigen::Vector3d lambda = eigen.eigenvalues();  // ascending
    if (!(lambda(1) > 0.0) || lambda(0) > 0.1 * lambda(1)) return;
    normals_[block] = eigen.eigenvectors().col(0).normalized().cast<float>();
}

void VoxelHashMap::EraseSlot(size_t slot) {
    const size_t mask = table_.size() - 1;
    size_t hole = slot;
    table_[hole] = Slot{};
    for (size_t next = (hole + 1) & mask; table_[next].key != kEmpty; next = (next + 1) & mask) {
        // The entry at `next` may fill the hole only if its home slot is not in (hole, next]:
        // otherwise its probe would no longer pass through where it sits.
        const size_t home = hashes_[static_cast<size_t>(table_[next].block)] & mask;
        const bool home_after_hole =
            hole <= next ? (hole < home && home <= next) : (hole < home || home <= next);
        if (home_after_hole) continue;
        table_[hole] = table_[next];
        table_[next] = Slot{};
        hole = next;
    }
}

// Removes the blocks whose first point is farther than max_distance_m, each replaced by the last
// block (the order of blocks carries no meaning: a voxel is one block). Moving only the removed
// blocks' replacements, not every block behind the first removed one, keeps this cheap: the
// oldest blocks, at the front, are the ones that fall behind. The table loses each removed key
// and has the replacement's slot re-pointed, instead of being rebuilt: the sonar leaves voxels
// behind at nearly every scan, and the rebuild of a whole table was ~5 % of the odometry's time.
void VoxelHashMap::RemoveFarAway(const Eigen::Vector3d& origin_world) {
    const float max_distance2 = static_cast<float>(max_distance_m_ * max_distance_m_);
    const Eigen::Vector3f origin = origin_world.cast<float>();
    const size_t m = static_cast<size_t>(max_points_);
    const size_t before = keys_.size();
    size_t n = before;
    for (size_t b = 0; b < n;) {
        if ((points_[b * m] - origin).squaredNorm() <= max_distance2) {
            ++b;
            continue;
        }
        EraseSlot(SlotOf(keys_[b], hashes_[b]));
        --n;  // block b goes; the last block takes its place and is checked next
        if (b == n) break;
        table_[SlotOf(keys_[n], hashes_[n])].block = static_cast<int>(b);
        keys_[b] = keys_[n];
        hashes_[b] = hashes_[n];
        counts_[b] = counts_[n];
        moments_[b] = moments_[n];
        normals_[b] = normals_[n];
        std::copy(points_.begin() + static_cast<std::ptrdiff_t>(n * m),
                  points_.begin() + static_cast<std::ptrdiff_t>((n + 1) * m),
                  points_.begin() + static_cast<std::ptrdiff_t>(b * m));
    }
    if (n == before) return;
    keys_.resize(n);
    hashes_.resize(n);
    counts_.resize(n);
    moments_.resize(n);
    normals_.resize(n);
    points_.resize(n * m);
}

// Searches the 2 x 2 x 2 voxels nearest to p (its own and, along each axis, the neighbour on
// the side of the voxel's half that p lies in): every map point within voxel_m / 2 of p is
// among them, at 8 look-ups instead of 27. Gates beyond voxel_m / 2 are only needed in the
// first iterations after a poor prediction, where a near-enough neighbour suffices.
std::ptrdiff_t VoxelHashMap::Closest(const Eigen::Vector3d& p_world, float* distance2,
                                     NearestMemo* memo) const {
    const Eigen::Vector3f p = p_world.cast<float>();
    const bool near_memo = memo != nullptr && memo->index >= 0 &&
                           (p - memo->from).squaredNorm() < memo->margin * memo->margin;
    const Eigen::Vector3d scaled = p_world / voxel_m_;
    const Voxel centre(static_cast<int>(std::floor(scaled.x())),
                       static_cast<int>(std::floor(scaled.y())),
                       static_cast<int>(std::floor(scaled.z())));
    const Eigen::Vector3d offset = scaled - centre.cast<double>();  // in [0, 1)^3
    const Voxel side(offset.x() < 0.5 ? -1 : 1, offset.y() < 0.5 ? -1 : 1,
                     offset.z() < 0.5 ? -1 : 1);
    // The half-voxel cell: which 8 voxels are searched.
    const std::uint64_t cell =
        memo != nullptr ? Key(2 * centre + (side.array() > 0).cast<int>().matrix()) : 0;
    if (near_memo && memo->cell == cell) {
        *distance2 = (points_[static_cast<size_t>(memo->index)] - p).squaredNorm();
        return memo->index;
    }
    // Own voxel first; a neighbour whose nearest face is already farther than the best point
    // cannot hold a nearer one and is skipped (the same point as visiting all eight, to float
    // rounding): near a surface that is ~2 look-ups instead of 8.
    Eigen::Vector3f face2;  // squared distance from p to the face shared with each neighbour
    for (int a = 0; a < 3; ++a) {
        const double d = (side(a) < 0 ? offset(a) : 1.0 - offset(a)) * voxel_m_;
        face2(a) = static_cast<float>(d * d);
    }
    // Voxel k of the 8: own (0), then the neighbours across the faces (bits 1, 2, 4) nearest p.
    const auto neighbour = [&](int k) {
        return Voxel(centre.x() + ((k & 1) ? side.x() : 0), centre.y() + ((k & 2) ? side.y() : 0),
                     centre.z() + ((k & 4) ? side.z() : 0));
    };
    // Their first hash slots, fetched ahead: the table is larger than the caches, and the search
    // below visits them one after the other (~4 % of the sonar-only odometry's time).
    const size_t mask = table_.size() - 1;
    size_t hashes[8];
    for (int k = 0; k < 8; ++k) {
        hashes[k] = VoxelHash{}(neighbour(k));
        __builtin_prefetch(&table_[hashes[k] & mask]);
    }
    NearestTwo<float> nearest{std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
    std::ptrdiff_t best = -1;
    for (int k = 0; k < 8; ++k) {
        const float bound2 = ((k & 1) ? face2.x() : 0.0f) + ((k & 2) ? face2.y() : 0.0f) +
                             ((k & 4) ? face2.z() : 0.0f);
        if (bound2 >= nearest.best2) {
            nearest.Bound(bound2);
            continue;
        }
        const int block = Find(Key(neighbour(k)), hashes[k]);
        if (block < 0) continue;
        const size_t first = static_cast<size_t>(block) * max_points_;
        const int count = counts_[static_cast<size_t>(block)];
        for (int i = 0; i < count; ++i) {
            const bool nearer = nearest.Offer((points_[first + i] - p).squaredNorm());
            best = nearer ? static_cast<std::ptrdiff_t>(first + i) : best;
        }
    }
    const float best2 = nearest.best2, second2 = nearest.second2;
    *distance2 = best2;
    if (memo != nullptr) {
        memo->index = best;
        memo->cell = cell;
        memo->from = p;
        // Slightly under the bound, for the float rounding of the distances.
        memo->margin = best < 0 ? 0.0f : 0.499f * (std::sqrt(second2) - std::sqrt(best2));
    }
    return best;
}

// Searches the 2 x 2 x 2 voxels nearest to p (its own and, along each axis, the neighbour on
// the side of the voxel's half that p lies in): every map point within voxel_m / 2 of p is
// among them, at 8 look-ups instead of 27. Gates beyond voxel_m / 2 are only needed in the
// first iterations after a poor prediction, where a near-enough neighbour suffices.
bool VoxelHashMap::ClosestNeighbour(const Eigen::Vector3d& p_world, Eigen::Vector3d* closest,
                                    double* distance_m, NearestMemo* memo) const {
    float distance2 = 0.0f;
    const std::ptrdiff_t best = Closest(p_world, &distance2, memo);
    if (best < 0) return false;
    *closest = points_[static_cast<size_t>(best)].cast<double>();
    *distance_m = std::sqrt(static_cast<double>(distance2));
    return true;
}

bool VoxelHashMap::ClosestSurface(const Eigen::Vector3d& p_world, Eigen::Vector3d* closest,
                                  Eigen::Vector3d* normal, double* distance_m,
                                  NearestMemo* memo) const {
    float distance2 = 0.0f;
    const std::ptrdiff_t best = Closest(p_world, &distance2, memo);
    if (best < 0) return false;
    *closest = points_[static_cast<size_t>(best)].cast<double>();
    *normal = normals_[static_cast<size_t>(best) / static_cast<size_t>(max_points_)].cast<double>();
    *distance_m = std::sqrt(static_cast<double>(distance2));
    return true;
}

std::vector<Eigen::Vector3d> VoxelHashMap::Points() const {
    std::vector<Eigen::Vector3d> points;
    for (size_t b = 0; b < counts_.size(); ++b) {
        for (int i = 0; i < counts_[b]; ++i) {
            points.push_back(points_[b * max_points_ + i].cast<double>());
        }
    }
    return points;
}

void VoxelHashMap::Transform(const Eigen::Isometry3d& T_new_old) {
    std::vector<Eigen::Vector3d> points = Points();
    for (Eigen::Vector3d& p : points) p = T_new_old * p;
    VoxelHashMap moved(voxel_m_, max_distance_m_, max_points_, with_normals_);
    moved.AddPoints(points);
    *this = std::move(moved);
}

}  // namespace sonarmap::frontend
