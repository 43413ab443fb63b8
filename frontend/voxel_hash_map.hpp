// The local map: world-frame points in a voxel hash map with a cap on points per voxel, and
// removal of voxels far from the sonar (KISS-ICP's VoxelHashMap, scaled for a 15 m sonar).
// Storage is flat for speed (nearest-neighbour queries were ~85 % of the odometry's time before
// NearestMemo let ICP's later iterations skip most of them): an
// open-addressing table (linear probing, power-of-two size) from the packed voxel key to a
// block of max_points_per_voxel float points. Each voxel also keeps the moments of every point
// that ever fell in it (beyond the cap), and from them a surface normal where the points are
// planar, for point-to-plane registration.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sonarmap::frontend {

using Voxel = Eigen::Vector3i;

inline Voxel ToVoxel(const Eigen::Vector3d& p, double voxel_m) {
    return Voxel(static_cast<int>(std::floor(p.x() / voxel_m)),
                 static_cast<int>(std::floor(p.y() / voxel_m)),
                 static_cast<int>(std::floor(p.z() / voxel_m)));
}

// Teschner et al. 2003 spatial hash, as KISS-ICP.
struct VoxelHash {
    size_t operator()(const Voxel& v) const {
        const auto x = static_cast<std::uint32_t>(v.x()), y = static_cast<std::uint32_t>(v.y()),
                   z = static_cast<std::uint32_t>(v.z());
        return static_cast<size_t>((x * 73856093u) ^ (y * 19349669u) ^ (z * 83492791u));
    }
};

class VoxelHashMap {
  public:
    // What a nearest-point search found, kept per source point so that the next query for
    // the same point can skip the search: ICP's fine iterations move each point by a fraction
    // of a millimetre, and the nearest point cannot change while the query stays in the
    // same half-voxel cell (which picks the 8 voxels searched) and within `margin` of `from`:
    // margin = (second nearest - nearest) / 2 over the searched points, since a query moved
    // by delta is at most nearest + delta from the old nearest point and at least
    // second - delta from any other. The answer is a fresh search's.
    struct NearestMemo {
        std::ptrdiff_t index = -1;  // the point found; -1: search
        std::uint64_t cell = 0;     // the half-voxel cell searched from
        Eigen::Vector3f from = Eigen::Vector3f::Zero();
        float margin = 0.0f;
    };

    // `with_normals`: keep the voxel moments and normals ClosestSurface needs (point-to-plane
    // registration); without them AddPoints does no per-voxel work beyond storing points.
    VoxelHashMap(double voxel_size_m, double max_distance_m, int max_points_per_voxel,
                 bool with_normals = false);

    bool empty() const { return counts_.empty(); }
    size_t VoxelCount() const { return counts_.size(); }

    // Adds p_world points (voxels already holding max_points_per_voxel ignore new ones), then
    // removes voxels whose first point is farther than max_distance_m from `origin_world`.
    void Update(const std::vector<Eigen::Vector3d>& points_world,
                const Eigen::Vector3d& origin_world);
    void AddPoints(const std::vector<Eigen::Vector3d>& points_world);
    void RemoveFarAway(const Eigen::Vector3d& origin_world);

    // The closest map point to `p_world` among the 8 voxels nearest to it; false when none.
    // `memo` (optional): the last answer for this query point, used and updated (NearestMemo).
    bool ClosestNeighbour(const Eigen::Vector3d& p_world, Eigen::Vector3d* closest,
                          double* distance_m, NearestMemo* memo = nullptr) const;

    // As ClosestNeighbour, and the closest point's voxel normal (unit; zero where the voxel's
    // points are not planar or too few, and always zero on a map built without normals).
    bool ClosestSurface(const Eigen::Vector3d& p_world, Eigen::Vector3d* closest,
                        Eigen::Vector3d* normal, double* distance_m,
                        NearestMemo* memo = nullptr) const;

    std::vector<Eigen::Vector3d> Points() const;

    // Moves every point by T_new_old and rebuilds the voxels (and normals) around them: a
    // voxel may now receive more than max_points_per_voxel old points, the extra are dropped.
    void Transform(const Eigen::Isometry3d& T_new_old);

  private:
    // Sums over every point added to a voxel, relative to its first point (no cancellation).
    struct Moments {
        int n = 0;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    };

    static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
    // Index into points_ of the closest point to p among the 8 nearest voxels, or -1; with
    // `memo`, from it when it still holds, and recorded in it after a search.
    std::ptrdiff_t Closest(const Eigen::Vector3d& p_world, float* distance2,
                           NearestMemo* memo) const;
    void UpdateNormal(size_t block);
    // Defined here so that Closest's inner loop inlines them (out of line they were ~10 % of the
    // sonar-only odometry's time).
    static std::uint64_t Key(const Voxel& v) {
        // 21 bits an axis: +-1 M voxels, +-157 km at 0.15 m.
        constexpr std::uint64_t kMask = (std::uint64_t{1} << 21) - 1;
        return ((static_cast<std::uint64_t>(v.x()) & kMask) << 42) |
               ((static_cast<std::uint64_t>(v.y()) & kMask) << 21) |
               (static_cast<std::uint64_t>(v.z()) & kMask);
    }
    // Block index of voxel `key`, or -1.
    int Find(std::uint64_t key, size_t hash) const {
        const size_t mask = table_.size() - 1;
        for (size_t slot = hash & mask;; slot = (slot + 1) & mask) {
            if (table_[slot].key == key) return table_[slot].block;
            if (table_[slot].key == kEmpty) return -1;
        }
    }
    // The slot holding `key`, which must be in the table.
    size_t SlotOf(std::uint64_t key, size_t hash) const {
        const size_t mask = table_.size() - 1;
        size_t slot = hash & mask;
        while (table_[slot].key != key) slot = (slot + 1) & mask;
        return slot;
    }
    // Frees `slot`, moving back the entries after it whose probe passed it (linear probing's
    // deletion), so that every other key is still found from its hash.
    void EraseSlot(size_t slot);
    void Rehash(size_t table_size);

    double voxel_m_;
    double max_distance_m_;
    int max_points_;
    bool with_normals_;
    struct Slot {
        std::uint64_t key = kEmpty;  // kEmpty = free slot
        int block = -1;
    };
    std::vector<Slot> table_;               // key and block side by side: one cache line per probe
    std::vector<std::uint64_t> keys_;       // per block
    std::vector<size_t> hashes_;            // per block
    std::vector<int> counts_;               // per block
    std::vector<Eigen::Vector3f> points_;   // block b holds [b * max_points_, + counts_[b])
    std::vector<Moments> moments_;          // per block
    std::vector<Eigen::Vector3f> normals_;  // per block, zero: none
};

}  // namespace sonarmap::frontend
