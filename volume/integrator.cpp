// Integration of one scan, block by block (8^3 voxels, one OpenVDB leaf).
//
// The blocks of the frustum's bounding box are classified (volume/block_classifier.hpp): skipped,
// free as a whole, or mixed. Free blocks without TSDF data become one 8^3 occupancy tile
// (coarse carving); mixed blocks are split into 4^3 and 2^3 octants, classified the same way,
// and only mixed 2^3 cubes visit voxels. A voxel at p_sonar (distance d, fractional pixel
// (fx, fy), nearest pixel p) gets
//   occupancy (Eq. 2)  from the cone window of p (volume/cone_window.hpp): the hit spread over
//                      the footprint, misses from the cone interiors before the echoes
//   TSDF (Eq. 3)       from the surface p's cone saw (volume/surface_fit.hpp, Eq. 3a):
//                      sdf = a_p + bx_p (fx - px) + by_p (fy - py) - d, when |sdf| <= truncation,
//                      with weight w_p (Eq. 5): D <- (W D + w sdf) / (W + w), W <- min(W + w,
//                      W_max)
//   gating (Eq. 4)     volume/voxel_update.hpp
// so the surface comes from the cone's fitted plane (sharp: first-order exact on oblique walls)
// while the cone's spread feeds only the occupancy evidence.
#include "volume/integrator.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "volume/block_classifier.hpp"
#include "volume/block_updater.hpp"
#include "volume/grids.hpp"
#include "volume/image_projection.hpp"

namespace sonarmap::volume {
namespace {

using openvdb::Coord;
constexpr int kDim = 8;

struct CoarseBlock {
    Coord origin;
    float delta_log_odds;
};

}  // namespace

BlockCounts IntegrateScan(const PreparedScan& scan, const SensorModel& sensor,
                          const VolumeConfig& config, const BeamCone& cone, Grids* grids,
                          const Shortcuts& shortcuts) {
    BlockCounts counts;
    const double vs = config.voxel_size_m;
    const double trunc = config.TruncationM();
    // How far this scan says anything: the farthest echo, or range_max when a pixel is silent.
    float far_echo = 0.0f;
    bool any_silent = false;
    for (const PreparedScan::Tile& t : scan.tiles) {
        far_echo = std::max({far_echo, t.max_range_m, t.ghost_max_m});
        any_silent = any_silent || t.no_returns > 0;
    }
    const bool carve = config.carve != CarveMode::kNone;
    const float range_far_m = static_cast<float>(
        std::max<double>(far_echo + trunc, carve && any_silent ? sensor.range_max_m : 0.0));
    if (range_far_m <= trunc) return counts;

    // Axis-aligned box of the frustum, in block coordinates.
    Eigen::Vector3d lo = scan.T_world_sonar.translation(), hi = lo;
    for (int a = 0; a <= 4; ++a) {
        for (int b = 0; b <= 4; ++b) {
            const Eigen::Vector3d p =
                scan.T_world_sonar * sensor.PixelToPoint(a / 4.0 * (sensor.width - 1),
                                                         b / 4.0 * (sensor.height - 1),
                                                         range_far_m);
            lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        }
    }
    const double block_m = kDim * vs;
    const Eigen::Vector3i b_lo = (lo / block_m).array().floor().cast<int>();
    const Eigen::Vector3i b_hi = (hi / block_m).array().floor().cast<int>();
    const Eigen::Isometry3f T_sonar_world = scan.T_world_sonar.inverse().cast<float>();
    const float radius = static_cast<float>(0.5 * std::sqrt(3.0) * block_m);
    const ImageProjection projection(sensor);
    const BlockClassifier classifier(scan, sensor, config, cone, projection, range_far_m,
                                     shortcuts);
    const BlockUpdater updater(scan, sensor, config, classifier, projection, range_far_m,
                               shortcuts);

    // Classify the blocks in parallel (read-only), then create the leaves serially.
    const Eigen::Vector3i n_blocks = b_hi - b_lo + Eigen::Vector3i::Ones();
    const size_t block_count = static_cast<size_t>(n_blocks.prod());
    std::vector<BallClass> balls(block_count);
    const auto block_origin = [&](size_t b) {
        const int bx = b_lo.x() + static_cast<int>(b / (n_blocks.y() * n_blocks.z()));
        const int by = b_lo.y() + static_cast<int>((b / n_blocks.z()) % n_blocks.y());
        const int bz = b_lo.z() + static_cast<int>(b % n_blocks.z());
        return Coord(bx * kDim, by * kDim, bz * kDim);
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, block_count, 64),
                      [&](const tbb::blocked_range<size_t>& range) {
                          for (size_t b = range.begin(); b != range.end(); ++b) {
                              const Coord o = block_origin(b);
                              const Eigen::Vector3f c_world =
                                  static_cast<float>(vs) *
                                  (Eigen::Vector3f(o.x(), o.y(), o.z()).array() + 3.5f).matrix();
                              balls[b] = classifier.Classify(T_sonar_world * c_world, radius);
                          }
                      });
    std::vector<FineBlock> fine;
    std::vector<CoarseBlock> coarse;
    // Blocks without TSDF data that no surface of this scan reaches read these two leaves
    // (weight 0: VoxelUpdate::Apply writes neither) instead of allocating leaves to drop again.
    LeafT no_tsdf(Coord(0), static_cast<float>(trunc), false), no_weight(Coord(0), 0.0f, false);
    auto tsdf_acc = grids->tsdf->getAccessor();
    auto weight_acc = grids->weight->getAccessor();
    auto occ_acc = grids->occupancy->getAccessor();
    for (size_t b = 0; b < block_count; ++b) {
        const BallClass& ball = balls[b];
        if (ball.region == Region::kSkip) continue;
        const Coord origin = block_origin(b);
        const bool has_tsdf = tsdf_acc.probeConstLeaf(origin) != nullptr;
        if (ball.region == Region::kFree && !has_tsdf && config.carve == CarveMode::kCoarse) {
            coarse.push_back({origin, ball.free_dl});
            continue;
        }
        const bool tsdf = has_tsdf || ball.tsdf_reach;
        const BlockLeaves leaves{tsdf ? tsdf_acc.touchLeaf(origin) : &no_tsdf,
                                 tsdf ? weight_acc.touchLeaf(origin) : &no_weight,
                                 occ_acc.touchLeaf(origin)};
        fine.push_back({origin, leaves, ball});
    }

    // Fine blocks in parallel: each task writes only its own three leaves.
    std::vector<size_t> changed(fine.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, fine.size(), 2),
                      [&](const tbb::blocked_range<size_t>& range) {
                          for (size_t i = range.begin(); i != range.end(); ++i) {
                              changed[i] = updater.Update(fine[i]);
                          }
                      });
    for (size_t i = 0; i < fine.size(); ++i) {
        counts.voxels_updated += changed[i];
        // A block that received no TSDF data goes back to nothing: no empty leaves kept.
        if (fine[i].leaves.weight != &no_weight && fine[i].leaves.weight->isEmpty()) {
            tsdf_acc.addTile(1, fine[i].origin, static_cast<float>(trunc), false);
            weight_acc.addTile(1, fine[i].origin, 0.0f, false);
        }
    }

    // Coarse free space: one tile value per block (or all voxels of an existing leaf).
    const float l_min = static_cast<float>(config.log_odds_min);
    const float l_max = static_cast<float>(config.log_odds_max);
    for (const CoarseBlock& b : coarse) {
        if (LeafT* leaf = occ_acc.probeLeaf(b.origin)) {
            for (auto it = leaf->beginValueAll(); it; ++it) {
                it.setValue(std::clamp(*it + b.delta_log_odds, l_min, l_max));
                it.setValueOn();
            }
        } else {
            const float v = std::clamp(occ_acc.getValue(b.origin) + b.delta_log_odds, l_min, l_max);
            occ_acc.addTile(1, b.origin, v, true);
        }
        counts.voxels_updated += kDim * kDim * kDim;
    }
    counts.fine_blocks = fine.size();
    counts.coarse_blocks = coarse.size();
    return counts;
}

}  // namespace sonarmap::volume
