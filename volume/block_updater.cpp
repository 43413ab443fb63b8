#include "volume/block_updater.hpp"

#include <cmath>

namespace sonarmap::volume {
namespace {

constexpr int kDim = 8;

inline openvdb::Index Offset(int i, int j, int k) {
    return static_cast<openvdb::Index>((i << 6) | (j << 3) | k);
}

}  // namespace

BlockUpdater::BlockUpdater(const PreparedScan& scan, const SensorModel& sensor,
                           const VolumeConfig& config, const BlockClassifier& classifier,
                           const ImageProjection& projection, float range_far_m)
    : scan_(scan),
      config_(config),
      classifier_(classifier),
      projection_(projection),
      update_(config),
      T_sonar_world_(scan.T_world_sonar.inverse().cast<float>()),
      range_far_m_(range_far_m),
      min_range_m_(static_cast<float>(0.5 * sensor.range_min_m)) {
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
    if (block.region == Region::kFree) {
        return UniformFree(block.leaves, 0, 0, 0, kDim, block.delta_log_odds);
    }
    if (config_.carve == CarveMode::kFine) return Voxels(block.leaves, f, 0, 0, 0, kDim);
    size_t changed = 0;
    for (int o = 0; o < 8; ++o) {
        changed += Octant(block.leaves, f, 4 * (o & 1), 4 * ((o >> 1) & 1), 4 * (o >> 2), 4);
    }
    return changed;
}

// Octants of a mixed block, classified like blocks (header).
size_t BlockUpdater::Octant(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0,
                            int size) const {
    const float half = 0.5f * (size - 1);
    const Eigen::Vector3f c = f.p0 + (i0 + half) * f.ax + (j0 + half) * f.ay + (k0 + half) * f.az;
    const float radius = 0.5f * std::sqrt(3.0f) * size * static_cast<float>(config_.voxel_size_m);
    float dl = 0.0f;
    switch (classifier_.Classify(c, radius, &dl)) {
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
        changed += Octant(b, f, i0 + h * (o & 1), j0 + h * ((o >> 1) & 1), k0 + h * (o >> 2), h);
    }
    return changed;
}

// Free space over a cube of voxels: Eq. (2) with one dL, and Eq. (4).
size_t BlockUpdater::UniformFree(const BlockLeaves& b, int i0, int j0, int k0, int size,
                                 float dl) const {
    for (int i = i0; i < i0 + size; ++i) {
        for (int j = j0; j < j0 + size; ++j) {
            for (int k = k0; k < k0 + size; ++k) update_.Apply(b, Offset(i, j, k), dl, 0, 0);
        }
    }
    return static_cast<size_t>(size * size * size);
}

// Eqs. (2)-(4) voxel by voxel over a cube (volume/integrator.cpp).
size_t BlockUpdater::Voxels(const BlockLeaves& b, const Frame& f, int i0, int j0, int k0,
                            int size) const {
    const ConeWindows& cones = scan_.cones;
    const SurfaceFit& surface = scan_.surface;
    const float band = params_.band_m, trunc = params_.truncation_m;
    const float range_max = params_.range_max_m;
    const bool carve = params_.carve;
    const int w = scan_.width, h = scan_.height;
    size_t changed = 0;
    for (int i = i0; i < i0 + size; ++i) {
        for (int j = j0; j < j0 + size; ++j) {
            Eigen::Vector3f p = f.p0 + float(i) * f.ax + float(j) * f.ay + float(k0) * f.az;
            for (int k = k0; k < k0 + size; ++k, p += f.az) {
                const float d2 = p.squaredNorm();
                if (p.x() <= 0.0f || d2 < min_range_m_ * min_range_m_) continue;
                const float d = std::sqrt(d2);
                if (d > range_far_m_) continue;
                const float fx = projection_.PixelX(projection_.Yaw(p));
                const float fy = projection_.PixelY(projection_.Pitch(p));
                const int px = static_cast<int>(std::floor(fx + 0.5f));
                const int py = static_cast<int>(std::floor(fy + 0.5f));
                if (px < 0 || px >= w || py < 0 || py >= h) continue;
                const int pix = py * w + px;
                const size_t ps = static_cast<size_t>(pix);
                // Eq. (3) from the surface of p's cone (Eq. 3a).
                float w_new = 0.0f, sdf = 0.0f;
                if (surface.range_m[ps] > 0.0f) {
                    const float s = surface.RangeAt(pix, fx - px, fy - py) - d;
                    if (std::abs(s) <= trunc) w_new = surface.weight[ps], sdf = s;
                }
                // Eq. (2) from p's cone window: the two common cases precomputed.
                const float near = cones.near_m[ps], far = cones.far_m[ps];
                bool speaks = false;
                float dl = 0.0f;
                if (carve && (near <= 0.0f || d < near - band)) {
                    speaks = d < range_max && (near > 0.0f || cones.silent_g[ps] > 0.0f);
                    dl = cones.free_dl[ps];
                } else if (near > 0.0f && d > far + band) {
                    speaks = carve && cones.silent_g[ps] > 0.0f && d < range_max;
                    dl = cones.behind_dl[ps];
                } else if (near > 0.0f && (carve || d >= near - trunc)) {
                    speaks = cones.DeltaLogOdds(pix, d, params_, &dl);
                }
                if (!speaks && w_new <= 0.0f) continue;
                update_.Apply(b, Offset(i, j, k), speaks ? dl : 0.0f, w_new, sdf);
                ++changed;
            }
        }
    }
    return changed;
}

}  // namespace sonarmap::volume
