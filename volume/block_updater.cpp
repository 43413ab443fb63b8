#include "volume/block_updater.hpp"

#include <algorithm>
#include <cmath>

namespace sonarmap::volume {
namespace {

constexpr int kDim = 8;

inline openvdb::Index Offset(int i, int j, int k) {
    return static_cast<openvdb::Index>((i << 6) | (j << 3) | k);
}

// The first voxel of the cube-th 2^3 cube of a size^3 block at (i0, j0, k0), cubes in k-fastest
// order (the order of the leaf's voxel offsets).
inline openvdb::Coord CubeOrigin(int cube, int size, int i0, int j0, int k0) {
    const int half = size / 2;
    return {i0 + 2 * (cube / (half * half)), j0 + 2 * ((cube / half) % half),
            k0 + 2 * (cube % half)};
}

inline int FloorToInt(float v) {  // floor for |v| < 2^31, without a branch
    const int i = static_cast<int>(v);
    return i - (static_cast<float>(i) > v ? 1 : 0);
}

}  // namespace

// The 8 voxels of a 2^3 cube at (i0, j0, k0), lane n = (i0 + (n >> 2), j0 + ((n >> 1) & 1),
// k0 + (n & 1)) (the order of Offset()): squared distance, distance, fractional pixel and
// nearest pixel, computed in loops without branches so that the compiler vectorises them.
struct BlockUpdater::Cube {
    float x[8], y[8], z[8], d2[8], d[8], fx[8], fy[8];
    int px[8], py[8];
    openvdb::Index off[8];
};

void BlockUpdater::ProjectCube(const Frame& f, int i0, int j0, int k0, Cube* c) const {
    for (int n = 0; n < 8; n += 2) {
        const int i = i0 + (n >> 2), j = j0 + ((n >> 1) & 1);
        const Eigen::Vector3f p = f.p0 + float(i) * f.ax + float(j) * f.ay + float(k0) * f.az;
        const Eigen::Vector3f q = p + f.az;
        c->x[n] = p.x(), c->y[n] = p.y(), c->z[n] = p.z();
        c->x[n + 1] = q.x(), c->y[n + 1] = q.y(), c->z[n + 1] = q.z();
        c->off[n] = Offset(i, j, k0), c->off[n + 1] = Offset(i, j, k0 + 1);
    }
    for (int n = 0; n < 8; ++n) {
        const float x = c->x[n], y = c->y[n], z = c->z[n];
        const float rho2 = x * x + y * y;
        c->d2[n] = rho2 + z * z;
        c->d[n] = std::sqrt(c->d2[n]);
        c->fx[n] = projection_.PixelX(FastAtan2Select(y, x));
        c->fy[n] = projection_.PixelY(FastAtan2Select(-z, std::sqrt(rho2)));
        c->px[n] = FloorToInt(c->fx[n] + 0.5f);
        c->py[n] = FloorToInt(c->fy[n] + 0.5f);
    }
}

BlockUpdater::BlockUpdater(const PreparedScan& scan, const SensorModel& sensor,
                           const VolumeConfig& config, const BlockClassifier& classifier,
                           const ImageProjection& projection, float range_far_m,
                           const Shortcuts& shortcuts)
    : scan_(scan),
      config_(config),
      classifier_(classifier),
      projection_(projection),
      update_(config),
      T_sonar_world_(scan.T_world_sonar.inverse().cast<float>()),
      range_far_m_(range_far_m),
      min_range_m_(static_cast<float>(0.5 * sensor.range_min_m)),
      l_min_(static_cast<float>(config.log_odds_min)),
      skip_clamped_(shortcuts.skip_clamped_free && config.log_odds_miss <= 0.0 &&
                    config.log_odds_no_return <= 0.0),
      silence_incidence_(config.silence_incidence && config.log_odds_no_return < 0.0),
      spare_surface_band_(config.spare_surface_band),
      silent_full_cos_(static_cast<float>(std::cos(config.silent_full_deg * M_PI / 180.0))),
      silent_none_cos_(static_cast<float>(std::cos(config.silent_none_deg * M_PI / 180.0))) {
    params_.band_m = static_cast<float>(config.noise_band_m);
    params_.truncation_m = static_cast<float>(config.TruncationM());
    params_.range_max_m = static_cast<float>(sensor.range_max_m);
    params_.l_hit = static_cast<float>(config.log_odds_hit);
    params_.l_miss = static_cast<float>(config.log_odds_miss);
    params_.l_noret = static_cast<float>(config.log_odds_no_return);
    params_.l_ghost = static_cast<float>(config.log_odds_ghost);
    params_.carve = config.carve != CarveMode::kNone;
}

size_t BlockUpdater::Update(const FineBlock& block) const {
    const float vs = static_cast<float>(config_.voxel_size_m);
    const Eigen::Matrix3f R = T_sonar_world_.linear();
    Frame f;
    f.p0 = T_sonar_world_ *
           (vs * Eigen::Vector3f(block.origin.x(), block.origin.y(), block.origin.z()));
    f.ax = vs * R.col(0), f.ay = vs * R.col(1), f.az = vs * R.col(2);
    if (config_.carve == CarveMode::kFine) return Voxels(block.leaves, f, 0, 0, 0, kDim, 0.0f);
    if (block.ball.region == Region::kFree) {
        return UniformFree(block.leaves, f, 0, 0, 0, kDim, block.ball.free_dl,
                           block.ball.free_silent_dl);
    }
    return Split(block.leaves, f, 0, 0, 0, kDim, block.ball.region);
}

// The 8 octants of a cube of side `size`.
size_t BlockUpdater::Split(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                           Region parent) const {
    size_t changed = 0;
    const int h = size / 2;
    for (int o = 0; o < 8; ++o) {
        changed +=
            Octant(b, f, i0 + h * (o & 1), j0 + h * ((o >> 1) & 1), k0 + h * (o >> 2), h, parent);
    }
    return changed;
}

// Octants of a mixed block, classified like blocks (header).
size_t BlockUpdater::Octant(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                            Region parent) const {
    const float half = 0.5f * (size - 1);
    const Eigen::Vector3f c = f.p0 + (i0 + half) * f.ax + (j0 + half) * f.ay + (k0 + half) * f.az;
    const float radius = 0.5f * std::sqrt(3.0f) * size * static_cast<float>(config_.voxel_size_m);
    const BallClass ball = classifier_.Classify(c, radius, parent);
    switch (ball.region) {
        case Region::kSkip:
            return 0;
        case Region::kFree:
            return UniformFree(b, f, i0, j0, k0, size, ball.free_dl, ball.free_silent_dl);
        case Region::kBehind:
            if (size <= 2) return VoxelsBehind(b, f, i0, j0, k0, size);
            break;
        case Region::kMixed:
            if (size <= 2) return Voxels(b, f, i0, j0, k0, size, ball.free_below_m);
            break;
    }
    return Split(b, f, i0, j0, k0, size, ball.region);
}

// Free space over a cube of voxels: Eq. (2) with one dL (Eq. 2c where a surface is held), and
// Eq. (4).
size_t BlockUpdater::UniformFree(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0,
                                 int size, float dl, float silent_dl) const {
    for (int i = i0; i < i0 + size; ++i) {
        for (int j = j0; j < j0 + size; ++j) {
            for (int k = k0; k < k0 + size; ++k) {
                const openvdb::Index off = Offset(i, j, k);
                update_.Apply(b, off, WithSilence(b, f, off, dl, silent_dl), 0, 0);
            }
        }
    }
    return static_cast<size_t>(size * size * size);
}

// Eq. (2c): how strongly a surface held at the voxel would have echoed its beam, from the angle
// between the beam (the voxel's sonar-frame position) and the TSDF gradient (central differences
// over the voxel's own leaf, one-sided at its faces, only neighbours that hold data): 1 up to
// silent_full_deg, 0 beyond silent_none_deg, linear in the cosine between. Without a gradient the
// voxel's surface orientation is unknown and silence counts in full.
float BlockUpdater::SilenceWeight(const BlockLeaves& b, const Frame& f, openvdb::Index off) const {
    const int idx[3] = {static_cast<int>(off >> 6), static_cast<int>((off >> 3) & 7),
                        static_cast<int>(off & 7)};
    const Eigen::Vector3f p =
        f.p0 + float(idx[0]) * f.ax + float(idx[1]) * f.ay + float(idx[2]) * f.az;
    const int stride[3] = {64, 8, 1};
    float g[3];
    for (int a = 0; a < 3; ++a) {
        const bool lo = idx[a] > 0 && b.W[off - stride[a]] > 0.0f;
        const bool hi = idx[a] < kDim - 1 && b.W[off + stride[a]] > 0.0f;
        const float d_lo = lo ? b.D[off - stride[a]] : b.D[off];
        const float d_hi = hi ? b.D[off + stride[a]] : b.D[off];
        g[a] = (lo && hi) ? 0.5f * (d_hi - d_lo) : d_hi - d_lo;
    }
    // Index axes are world axes; the sonar frame's rotation carries the gradient into p's.
    const Eigen::Vector3f n = T_sonar_world_.linear() * Eigen::Vector3f(g[0], g[1], g[2]);
    const float nn = n.squaredNorm(), pp = p.squaredNorm();
    if (!(nn > 1e-12f) || !(pp > 0.0f)) return 1.0f;
    const float cos_incidence = std::abs(n.dot(p)) / std::sqrt(nn * pp);
    return std::clamp((cos_incidence - silent_none_cos_) / (silent_full_cos_ - silent_none_cos_),
                      0.0f, 1.0f);
}

// Eqs. (2)-(4) voxel by voxel over a cube (volume/integrator.cpp). Voxels nearer than
// `free_below_m` only take free space (volume/block_classifier.hpp).
size_t BlockUpdater::Voxels(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0, int size,
                            float free_below_m) const {
    const ConeWindows& cones = scan_.cones;
    const SurfaceFit& surface = scan_.surface;
    const float band = params_.band_m, trunc = params_.truncation_m;
    const float range_max = params_.range_max_m;
    const bool carve = params_.carve;
    const int w = scan_.width, h = scan_.height;
    const float min_d2 = min_range_m_ * min_range_m_;
    size_t changed = 0;
    Cube c;
    for (int cube = 0; cube < (size / 2) * (size / 2) * (size / 2); ++cube) {
        const openvdb::Coord o = CubeOrigin(cube, size, i0, j0, k0);
        ProjectCube(f, o.x(), o.y(), o.z(), &c);
        for (int n = 0; n < 8; ++n) {
            if (c.x[n] <= 0.0f || c.d2[n] < min_d2) continue;
            const float d = c.d[n];
            if (d > range_far_m_) continue;
            const openvdb::Index off = c.off[n];
            if (skip_clamped_ && d < free_below_m && Clamped(b, off)) continue;
            const float fx = c.fx[n], fy = c.fy[n];
            const int px = c.px[n], py = c.py[n];
            if (px < 0 || px >= w || py < 0 || py >= h) continue;
            const int pix = py * w + px;
            const size_t ps = static_cast<size_t>(pix);
            // Eq. (3) from the surface of p's cone (Eq. 3a).
            float w_new = 0.0f, sdf = 0.0f, surface_m = 1e30f;
            if (surface.range_m[ps] > 0.0f) {
                const float at = surface.RangeAt(pix, fx - px, fy - py);
                const float s = at - d;
                if (std::abs(s) <= trunc) w_new = surface.weight[ps], sdf = s;
                if (spare_surface_band_) surface_m = at;
            }
            // Eq. (2) from p's cone window: the two common cases precomputed.
            const float near = cones.near_m[ps], far = cones.far_m[ps];
            bool speaks = false;
            float dl = 0.0f, silent_dl = 0.0f;
            if (carve && (near <= 0.0f || d < near - band) &&
                std::abs(surface_m - d) > band) {  // before every entry, off the surface band
                speaks = d < range_max && (near > 0.0f || cones.silent_g[ps] > 0.0f);
                dl = cones.free_dl[ps], silent_dl = cones.free_silent_dl[ps];
            } else if (near > 0.0f && d > far + band) {
                speaks = carve && cones.silent_g[ps] > 0.0f && d < range_max;
                dl = silent_dl = cones.behind_dl[ps];
            } else if (near > 0.0f && (carve || d >= near - trunc)) {
                speaks = cones.DeltaLogOdds(pix, d, params_, &dl, &silent_dl, surface_m);
            }
            if (!speaks && w_new <= 0.0f) continue;
            if (speaks) {
                dl = WithSilence(b, f, off, dl, silent_dl);
            }
            update_.Apply(b, off, speaks ? dl : 0.0f, w_new, sdf);
            ++changed;
        }
    }
    return changed;
}

// Voxels of a cube behind every echo and ghost of their cone windows by the band and out of
// every TSDF band (volume/block_classifier.hpp): the branch of Voxels() for d > far + band, and
// for nearest pixels whose window holds no echo at all, the free branch. Either way only the
// silent pixels of the window speak (Eq. 2) and Eq. (3) is not reached.
size_t BlockUpdater::VoxelsBehind(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0,
                                  int size) const {
    const ConeWindows& cones = scan_.cones;
    const float range_max = params_.range_max_m;
    const int w = scan_.width, h = scan_.height;
    const float min_d2 = min_range_m_ * min_range_m_;
    size_t changed = 0;
    Cube c;
    for (int cube = 0; cube < (size / 2) * (size / 2) * (size / 2); ++cube) {
        const openvdb::Coord o = CubeOrigin(cube, size, i0, j0, k0);
        const int ci = o.x(), cj = o.y(), ck = o.z();
        if (skip_clamped_) {  // the whole cube at the clamp: not even projected
            bool all = true;
            for (int n = 0; n < 8 && all; ++n) {
                all = Clamped(b, Offset(ci + (n >> 2), cj + ((n >> 1) & 1), ck + (n & 1)));
            }
            if (all) continue;
        }
        ProjectCube(f, ci, cj, ck, &c);
        for (int n = 0; n < 8; ++n) {
            if (c.x[n] <= 0.0f || c.d2[n] < min_d2) continue;
            const float d = c.d[n];
            // Silent pixels speak before range_max only.
            if (d > range_far_m_ || d >= range_max) continue;
            const openvdb::Index off = c.off[n];
            if (skip_clamped_ && Clamped(b, off)) continue;
            const int px = c.px[n], py = c.py[n];
            if (px < 0 || px >= w || py < 0 || py >= h) continue;
            const size_t ps = static_cast<size_t>(py * w + px);
            if (!(cones.silent_g[ps] > 0.0f)) continue;
            const float dl = cones.count[ps] > 0 ? cones.behind_dl[ps] : cones.free_dl[ps];
            update_.Apply(b, off, WithSilence(b, f, off, dl, dl), 0.0f, 0.0f);
            ++changed;
        }
    }
    return changed;
}

}  // namespace sonarmap::volume
