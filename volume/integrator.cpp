// Integration of one scan, block by block (8^3 voxels, one OpenVDB leaf).
//
// A voxel at p_sonar (distance d, fractional pixel (fx, fy)) is seen by the pixels i of its beam
// cone (volume/beam_cone.hpp), each with angular weight g_i (Eq. 1) and range r_i. Per pixel:
//   echo, d < r_i - band          free (the cone interior before the echo)     -> miss
//   echo, |d - r_i| <= band        the surface is somewhere on this footprint   -> hit
//   echo, d > r_i + band           hidden                                       -> nothing
//   no return, d < range_max       weak free                                    -> no-return
// Occupancy (Eq. 2), the hit spread over the footprint by g:
//   dL = (sum_hit g_i L_hit + sum_miss g_i L_miss + sum_noret g_i L_noret) / sum_i g_i
//   L <- clamp(L + dL, L_min, L_max)
// TSDF (Eq. 3), over the pixels with |r_i - d| <= truncation and g_i >= 0.5, weights g_i w_i:
//   sdf = sum g_i w_i (r_i - d) / sum g_i w_i,  D <- (W D + w sdf) / (W + w),  W <- min(W + w,
//   W_max)
// Occupancy gating (Eq. 4): a voxel that occupancy holds free (L < L_decay) while its TSDF says
// "at or behind a surface" (D < band) loses weight, W <- free_decay W: ghosts that later views
// see through fade out of the TSDF.
// Rejected ghosts (Eq. 2b): an echo the raycast validation rejected is counter-evidence at its
// own range: the voxels of its hit band get L_ghost instead of L_hit, so a ghost integrated
// before the wall in front of it was known is erased when it comes back.
// Coarse carving: a block whose whole extent lies before every echo of the pixels covering it
// (d_max < min r_i - band) and holds no TSDF data gets dL once, as an 8^3 occupancy tile.
#include "volume/integrator.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "volume/grids.hpp"

namespace sonarmap::volume {
namespace {

using openvdb::Coord;
using LeafT = openvdb::FloatTree::LeafNodeType;
constexpr int kDim = 8;
constexpr double kDegToRad = M_PI / 180.0;
// The TSDF (Eq. 3) takes only the pixels whose -3 dB beam holds the voxel (g >= 0.5): the
// cone rims spread occupancy evidence (Eq. 2) but smear the distance field.
constexpr float kTsdfMinBeamWeight = 0.5f;

// atan2 to ~1e-5 rad (minimax polynomial of atan on [0, 1]).
inline float FastAtan2(float y, float x) {
    const float ax = std::abs(x), ay = std::abs(y);
    const float mx = std::max(ax, ay);
    if (mx == 0.0f) return 0.0f;
    const float a = std::min(ax, ay) / mx;
    const float s = a * a;
    float r =
        a * (0.99997726f +
             s * (-0.33262347f +
                  s * (0.19354346f + s * (-0.11643287f + s * (0.05265332f - s * 0.01172120f)))));
    if (ay > ax) r = 1.57079637f - r;
    if (x < 0.0f) r = 3.14159274f - r;
    return y < 0.0f ? -r : r;
}

struct Geometry {
    float half_fov_h, half_fov_v, inv_step_h, inv_step_v, step_h, step_v;
    float range_far_m;  // beyond this no pixel says anything
};

// What the pixels covering a region (a sphere around a block of voxels) say about all of it.
enum class Region {
    kSkip,   // outside the cones, hidden behind every echo, or (band only) before every band
    kFree,   // entirely before every echo covering it: one log-odds change for all its voxels
    kMixed,  // near or across an echo: voxel by voxel
};

struct FineBlock {
    Coord origin;
    LeafT* tsdf;
    LeafT* weight;
    LeafT* occupancy;
    Region region;  // kFree: every voxel gets delta_log_odds
    float delta_log_odds;
};

struct CoarseBlock {
    Coord origin;
    float delta_log_odds;
};

class BlockUpdater {
  public:
    BlockUpdater(const PreparedScan& scan, const SensorModel& sensor, const VolumeConfig& config,
                 const BeamCone& cone, const Geometry& geometry)
        : scan_(scan), sensor_(sensor), config_(config), cone_(cone), geo_(geometry) {
        T_sonar_world_ = scan.T_world_sonar.inverse().cast<float>();
        cone_h_ = static_cast<float>(cone.HalfWindowPxX()) * geo_.step_h;
        cone_v_ = static_cast<float>(cone.HalfWindowPxY()) * geo_.step_v;
    }

    // Classifies the ball (centre c in the sonar frame, radius) from the tile summaries of the
    // pixels whose cones can reach it; `dl` receives the free-space change for kFree.
    Region Classify(const Eigen::Vector3f& c, float radius, float* dl) const {
        const float dc = c.norm();
        if (dc - radius > geo_.range_far_m) return Region::kSkip;
        int x0 = 0, x1 = scan_.width - 1, y0 = 0, y1 = scan_.height - 1;
        if (dc > 1.05f * radius) {
            const float alpha = std::asin(radius / dc);
            const float yaw = FastAtan2(c.y(), c.x());
            const float pitch = FastAtan2(-c.z(), std::sqrt(c.x() * c.x() + c.y() * c.y()));
            const float ah = alpha / std::cos(std::min(std::abs(pitch) + alpha, 1.4f)) + cone_h_;
            const float av = alpha + cone_v_;
            const float fx0 = (yaw - ah + geo_.half_fov_h) * geo_.inv_step_h;
            const float fx1 = (yaw + ah + geo_.half_fov_h) * geo_.inv_step_h;
            const float fy0 = (pitch - av + geo_.half_fov_v) * geo_.inv_step_v;
            const float fy1 = (pitch + av + geo_.half_fov_v) * geo_.inv_step_v;
            if (fx1 < 0 || fx0 > scan_.width - 1 || fy1 < 0 || fy0 > scan_.height - 1) {
                return Region::kSkip;
            }
            x0 = std::max(0, static_cast<int>(std::floor(fx0)));
            x1 = std::min(scan_.width - 1, static_cast<int>(std::ceil(fx1)));
            y0 = std::max(0, static_cast<int>(std::floor(fy0)));
            y1 = std::min(scan_.height - 1, static_cast<int>(std::ceil(fy1)));
        }
        const bool carve = config_.carve != CarveMode::kNone;
        const PreparedScan::Tile s = scan_.Summarize(x0, y0, x1, y1);
        const float trunc = static_cast<float>(config_.TruncationM());
        const float band = static_cast<float>(config_.noise_band_m);
        const float dmin = dc - radius, dmax = dc + radius;
        if (s.ghosts > 0 && dmax >= s.ghost_min_m - band && dmin <= s.ghost_max_m + band) {
            return Region::kMixed;  // counter-evidence at a rejected ghost (Eq. 2b)
        }
        if (s.echoes == 0 && (s.no_returns == 0 || !carve)) return Region::kSkip;
        const bool hidden_by_echoes = s.echoes == 0 || dmin > s.max_range_m + trunc;
        const bool hidden_by_silence =
            !carve || s.no_returns == 0 || dmin > static_cast<float>(sensor_.range_max_m);
        if (hidden_by_echoes && hidden_by_silence) return Region::kSkip;
        if (!carve) return dmax < s.min_range_m - trunc ? Region::kSkip : Region::kMixed;
        if (s.echoes > 0 && dmax >= s.min_range_m - band) return Region::kMixed;
        const float n = static_cast<float>(s.echoes + s.no_returns);
        *dl = (s.echoes * static_cast<float>(config_.log_odds_miss) +
               s.no_returns * static_cast<float>(config_.log_odds_no_return)) /
              n;
        return Region::kFree;
    }

    // Eqs. (2)-(4) for the 512 voxels of one block; returns the voxels changed.
    size_t Update(const FineBlock& block) const {
        const float vs = static_cast<float>(config_.voxel_size_m);
        const Eigen::Matrix3f R = T_sonar_world_.linear();
        Frame f;
        f.p0 = T_sonar_world_ *
               (vs * Eigen::Vector3f(block.origin.x(), block.origin.y(), block.origin.z()));
        f.ax = vs * R.col(0), f.ay = vs * R.col(1), f.az = vs * R.col(2);
        if (block.region == Region::kFree) {
            return UniformFree(block, 0, 0, 0, kDim, block.delta_log_odds);
        }
        if (config_.carve == CarveMode::kFine) return Voxels(block, f, 0, 0, 0, kDim);
        // Mixed block: classify its eight 4^3 and then 2^3 octants before visiting voxels.
        size_t changed = 0;
        for (int o = 0; o < 8; ++o) {
            changed += Octant(block, f, 4 * (o & 1), 4 * ((o >> 1) & 1), 4 * (o >> 2), 4);
        }
        return changed;
    }

  private:
    struct Frame {
        Eigen::Vector3f p0, ax, ay, az;  // sonar-frame position of voxel (0,0,0) and steps
    };

    size_t Octant(const FineBlock& b, const Frame& f, int i0, int j0, int k0, int size) const {
        const float half = 0.5f * (size - 1);
        const Eigen::Vector3f c =
            f.p0 + (i0 + half) * f.ax + (j0 + half) * f.ay + (k0 + half) * f.az;
        const float radius =
            0.5f * std::sqrt(3.0f) * size * static_cast<float>(config_.voxel_size_m);
        float dl = 0.0f;
        switch (Classify(c, radius, &dl)) {
            case Region::kSkip:
                return 0;
            case Region::kFree:
                return UniformFree(b, i0, j0, k0, size, dl);
            case Region::kMixed:
                break;
        }
        if (size <= 2) return Voxels(b, f, i0, j0, k0, size);
        size_t changed = 0;
        const int h = size / 2;
        for (int o = 0; o < 8; ++o) {
            changed +=
                Octant(b, f, i0 + h * (o & 1), j0 + h * ((o >> 1) & 1), k0 + h * (o >> 2), h);
        }
        return changed;
    }

    // Free space over a cube of voxels: Eq. (2) with one dL, and Eq. (4).
    size_t UniformFree(const FineBlock& b, int i0, int j0, int k0, int size, float dl) const {
        for (int i = i0; i < i0 + size; ++i) {
            for (int j = j0; j < j0 + size; ++j) {
                for (int k = k0; k < k0 + size; ++k) {
                    Apply(b, static_cast<openvdb::Index>((i << 6) | (j << 3) | k), dl, 0.0f, 0.0f);
                }
            }
        }
        return static_cast<size_t>(size * size * size);
    }

    // Eqs. (2)-(4) voxel by voxel over a cube.
    size_t Voxels(const FineBlock& block, const Frame& f, int i0, int j0, int k0, int size) const {
        const float band = static_cast<float>(config_.noise_band_m);
        const float trunc = static_cast<float>(config_.TruncationM());
        const bool carve = config_.carve != CarveMode::kNone;
        const float hx = static_cast<float>(cone_.HalfWindowPxX());
        const float hy = static_cast<float>(cone_.HalfWindowPxY());
        const float l_hit = static_cast<float>(config_.log_odds_hit);
        const float l_miss = static_cast<float>(config_.log_odds_miss);
        const float l_noret = static_cast<float>(config_.log_odds_no_return);
        const float l_ghost = static_cast<float>(config_.log_odds_ghost);
        const float range_max = static_cast<float>(sensor_.range_max_m);
        const float min_d = static_cast<float>(0.5 * sensor_.range_min_m);
        const int w = scan_.width, h = scan_.height;
        size_t changed = 0;
        for (int i = i0; i < i0 + size; ++i) {
            for (int j = j0; j < j0 + size; ++j) {
                Eigen::Vector3f p = f.p0 + float(i) * f.ax + float(j) * f.ay + float(k0) * f.az;
                for (int k = k0; k < k0 + size; ++k, p += f.az) {
                    const float d2 = p.squaredNorm();
                    if (p.x() <= 0.0f || d2 < min_d * min_d) continue;
                    const float d = std::sqrt(d2);
                    if (d > geo_.range_far_m) continue;
                    const float yaw = FastAtan2(p.y(), p.x());
                    const float pitch = FastAtan2(-p.z(), std::sqrt(p.x() * p.x() + p.y() * p.y()));
                    const float fx = (yaw + geo_.half_fov_h) * geo_.inv_step_h;
                    const float fy = (pitch + geo_.half_fov_v) * geo_.inv_step_v;
                    int x0, x1, y0, y1;
                    if (cone_.cones()) {
                        x0 = std::max(0, static_cast<int>(std::ceil(fx - hx)));
                        x1 = std::min(w - 1, static_cast<int>(std::floor(fx + hx)));
                        y0 = std::max(0, static_cast<int>(std::ceil(fy - hy)));
                        y1 = std::min(h - 1, static_cast<int>(std::floor(fy + hy)));
                    } else {
                        x0 = x1 = static_cast<int>(std::lround(fx));
                        y0 = y1 = static_cast<int>(std::lround(fy));
                        if (x0 < 0 || x0 >= w || y0 < 0 || y0 >= h) continue;
                    }
                    if (x0 > x1 || y0 > y1) continue;
                    // Fast path: every pixel that can reach this voxel agrees (hidden / free).
                    const int pn = std::clamp(static_cast<int>(std::lround(fx)), 0, w - 1);
                    const int qn = std::clamp(static_cast<int>(std::lround(fy)), 0, h - 1);
                    const size_t ci = static_cast<size_t>(qn * w + pn);
                    const float c_min = scan_.cone_min_m[ci], c_max = scan_.cone_max_m[ci];
                    const bool silence_reaches = carve && scan_.cone_silent[ci] && d < range_max;
                    if ((c_max <= 0.0f || d > c_max + trunc) && !silence_reaches) continue;
                    if (!carve && (c_max <= 0.0f || d < c_min - trunc)) continue;
                    if (carve && (c_max <= 0.0f || d < c_min - band) &&
                        (silence_reaches || !scan_.cone_silent[ci])) {
                        Apply(block, static_cast<openvdb::Index>((i << 6) | (j << 3) | k),
                              scan_.cone_free_dl[ci], 0.0f, 0.0f);
                        ++changed;
                        continue;
                    }
                    float sum_g = 0.0f, dl = 0.0f, sum_w = 0.0f, sum_ws = 0.0f;
                    for (int py = y0; py <= y1; ++py) {
                        const float gy = cone_.WeightY(float(py) - fy);
                        const int row = py * w;
                        for (int px = x0; px <= x1; ++px) {
                            const float g = gy * cone_.WeightX(float(px) - fx);
                            const float r = scan_.range_m[static_cast<size_t>(row + px)];
                            if (g <= 0.0f) continue;  // outside the cone
                            if (r < 0.0f) {           // a rejected ghost at -r: Eq. (2b)
                                if (std::abs(d + r) <= band) sum_g += g, dl += g * l_ghost;
                                continue;
                            }
                            if (r == 0.0f) {
                                if (carve && d < range_max) sum_g += g, dl += g * l_noret;
                                continue;
                            }
                            const float sdf = r - d;
                            if (sdf > band) {
                                if (carve || sdf <= trunc) sum_g += g, dl += g * l_miss;
                            } else if (sdf >= -band) {
                                sum_g += g, dl += g * l_hit;
                            } else {
                                sum_g += g;  // hidden behind this echo: dilutes only
                            }
                            if (sdf <= trunc && sdf >= -trunc && g >= kTsdfMinBeamWeight) {
                                const float gw = g * scan_.weight[static_cast<size_t>(row + px)];
                                sum_w += gw, sum_ws += gw * sdf;
                            }
                        }
                    }
                    if (sum_g <= 0.0f) continue;
                    const openvdb::Index off = static_cast<openvdb::Index>((i << 6) | (j << 3) | k);
                    Apply(block, off, dl / sum_g, sum_w, sum_w > 0.0f ? sum_ws / sum_w : 0.0f);
                    ++changed;
                }
            }
        }
        return changed;
    }

    void Apply(const FineBlock& b, openvdb::Index off, float dl, float w_new, float sdf) const {
        const float l =
            std::clamp(b.occupancy->getValue(off) + dl, static_cast<float>(config_.log_odds_min),
                       static_cast<float>(config_.log_odds_max));
        b.occupancy->setValueOn(off, l);
        float W = b.weight->getValue(off);
        float D = b.tsdf->getValue(off);
        if (w_new > 0.0f) {  // Eq. (3)
            D = (W * D + w_new * sdf) / (W + w_new);
            W = std::min(W + w_new, static_cast<float>(config_.max_weight));
        } else if (W <= 0.0f) {
            return;
        }
        if (config_.volumetric_multipath && l < config_.decay_below_log_odds &&
            D < config_.noise_band_m) {  // Eq. (4)
            W *= static_cast<float>(config_.free_decay);
        }
        if (W < 1e-3f) {
            b.weight->setValueOff(off, 0.0f);
            b.tsdf->setValueOff(off, static_cast<float>(config_.TruncationM()));
            return;
        }
        b.weight->setValueOn(off, W);
        b.tsdf->setValueOn(off, D);
    }

    const PreparedScan& scan_;
    const SensorModel& sensor_;
    const VolumeConfig& config_;
    const BeamCone& cone_;
    Geometry geo_;
    Eigen::Isometry3f T_sonar_world_;
    float cone_h_ = 0.0f, cone_v_ = 0.0f;  // cone half widths, radians
};

}  // namespace

BlockCounts IntegrateScan(const PreparedScan& scan, const SensorModel& sensor,
                          const VolumeConfig& config, const BeamCone& cone, Grids* grids) {
    BlockCounts counts;
    const double vs = config.voxel_size_m;
    const double trunc = config.TruncationM();
    // How far this scan says anything: the farthest echo, or range_max when a pixel is silent.
    float far_echo = 0.0f;
    bool any_silent = false;
    for (const PreparedScan::Tile& t : scan.tiles) {
        far_echo = std::max(far_echo, t.max_range_m);
        any_silent = any_silent || t.no_returns > 0;
    }
    const bool carve = config.carve != CarveMode::kNone;
    Geometry geo;
    geo.step_h = static_cast<float>(sensor.fov_horizontal_deg * kDegToRad / (sensor.width - 1));
    geo.step_v = static_cast<float>(sensor.fov_vertical_deg * kDegToRad / (sensor.height - 1));
    geo.inv_step_h = 1.0f / geo.step_h, geo.inv_step_v = 1.0f / geo.step_v;
    geo.half_fov_h = static_cast<float>(0.5 * sensor.fov_horizontal_deg * kDegToRad);
    geo.half_fov_v = static_cast<float>(0.5 * sensor.fov_vertical_deg * kDegToRad);
    geo.range_far_m = static_cast<float>(
        std::max<double>(far_echo + trunc, carve && any_silent ? sensor.range_max_m : 0.0));
    if (geo.range_far_m <= trunc) return counts;

    // Axis-aligned box of the frustum, in block coordinates.
    Eigen::Vector3d lo = scan.T_world_sonar.translation(), hi = lo;
    for (int a = 0; a <= 4; ++a) {
        for (int b = 0; b <= 4; ++b) {
            const Eigen::Vector3d p =
                scan.T_world_sonar * sensor.PixelToPoint(a / 4.0 * (sensor.width - 1),
                                                         b / 4.0 * (sensor.height - 1),
                                                         geo.range_far_m);
            lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        }
    }
    const double block_m = kDim * vs;
    const Eigen::Vector3i b_lo = (lo / block_m).array().floor().cast<int>();
    const Eigen::Vector3i b_hi = (hi / block_m).array().floor().cast<int>();
    const Eigen::Isometry3f T_sonar_world = scan.T_world_sonar.inverse().cast<float>();
    const float radius = static_cast<float>(0.5 * std::sqrt(3.0) * block_m);
    const BlockUpdater updater(scan, sensor, config, cone, geo);

    std::vector<FineBlock> fine;
    std::vector<CoarseBlock> coarse;
    auto tsdf_acc = grids->tsdf->getAccessor();
    auto weight_acc = grids->weight->getAccessor();
    auto occ_acc = grids->occupancy->getAccessor();
    for (int bx = b_lo.x(); bx <= b_hi.x(); ++bx) {
        for (int by = b_lo.y(); by <= b_hi.y(); ++by) {
            for (int bz = b_lo.z(); bz <= b_hi.z(); ++bz) {
                const Coord origin(bx * kDim, by * kDim, bz * kDim);
                const Eigen::Vector3f c_world =
                    static_cast<float>(vs) *
                    (Eigen::Vector3f(origin.x(), origin.y(), origin.z()).array() + 3.5f).matrix();
                float dl = 0.0f;
                const Region region = updater.Classify(T_sonar_world * c_world, radius, &dl);
                if (region == Region::kSkip) continue;
                const bool has_tsdf = tsdf_acc.probeConstLeaf(origin) != nullptr;
                if (region == Region::kFree && !has_tsdf && config.carve == CarveMode::kCoarse) {
                    coarse.push_back({origin, dl});
                    continue;
                }
                fine.push_back({origin, tsdf_acc.touchLeaf(origin), weight_acc.touchLeaf(origin),
                                occ_acc.touchLeaf(origin),
                                config.carve == CarveMode::kFine ? Region::kMixed : region, dl});
            }
        }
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
        if (fine[i].weight->isEmpty()) {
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
