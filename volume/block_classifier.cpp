#include "volume/block_classifier.hpp"

#include <algorithm>
#include <cmath>

namespace sonarmap::volume {

BlockClassifier::BlockClassifier(const PreparedScan& scan, const SensorModel& sensor,
                                 const VolumeConfig& config, const BeamCone& cone,
                                 const ImageProjection& projection, float range_far_m,
                                 const Shortcuts& shortcuts)
    : scan_(scan),
      projection_(projection),
      range_far_m_(range_far_m),
      range_max_m_(static_cast<float>(sensor.range_max_m)),
      band_m_(static_cast<float>(config.noise_band_m)),
      truncation_m_(static_cast<float>(config.TruncationM())),
      l_miss_(static_cast<float>(config.log_odds_miss)),
      l_noret_(static_cast<float>(config.log_odds_no_return)),
      carve_(config.carve != CarveMode::kNone),
      behind_balls_(shortcuts.behind_balls),
      spare_surface_band_(config.spare_surface_band) {
    cone_h_rad_ = (static_cast<float>(cone.WindowX()) + 0.5f) * projection.step_h;
    cone_v_rad_ = (static_cast<float>(cone.WindowY()) + 0.5f) * projection.step_v;
    half_px_h_rad_ = 0.5f * projection.step_h;
    half_px_v_rad_ = 0.5f * projection.step_v;
}

namespace {

// The pixels within (ah, av) radians (yaw, pitch) of (yaw, pitch); false when none is in the
// image.
bool PixelRect(const ImageProjection& projection, float yaw, float pitch, float ah, float av,
               int* x0, int* y0, int* x1, int* y1) {
    const float fx0 = projection.PixelX(yaw - ah), fx1 = projection.PixelX(yaw + ah);
    const float fy0 = projection.PixelY(pitch - av), fy1 = projection.PixelY(pitch + av);
    if (fx1 < 0 || fx0 > projection.width - 1 || fy1 < 0 || fy0 > projection.height - 1) {
        return false;
    }
    // floor(v) for v >= 0 and ceil(v) for v >= 0 by truncation (values are clamped to >= 0).
    const auto floor0 = [](float v) { return v > 0.0f ? static_cast<int>(v) : 0; };
    const auto ceil0 = [](float v) {
        const int i = static_cast<int>(v);
        return static_cast<float>(i) < v ? i + 1 : i;
    };
    *x0 = floor0(fx0);
    *x1 = std::min(projection.width - 1, ceil0(fx1));
    *y0 = floor0(fy0);
    *y1 = std::min(projection.height - 1, ceil0(fy1));
    return true;
}

}  // namespace

BallClass BlockClassifier::Classify(const Eigen::Vector3f& c, float radius, Region parent) const {
    BallClass out;
    const float dc = c.norm();
    if (dc - radius > range_far_m_) return out;
    int x0 = 0, x1 = scan_.width - 1, y0 = 0, y1 = scan_.height - 1;
    const bool whole_image = dc <= 1.05f * radius;  // the sonar is inside or next to the ball
    float yaw = 0.0f, pitch = 0.0f, alpha = 0.0f, alpha_h = 0.0f;
    if (!whole_image) {
        // alpha = asin(rho / |c|) <= tan(alpha), and 1 / cos(t) <= 1 / (1 - t^2 / 2): cheap
        // upper bounds, so the window can only grow.
        const float sin_alpha = radius / dc;
        alpha = sin_alpha / std::sqrt(1.0f - sin_alpha * sin_alpha);
        yaw = projection_.Yaw(c), pitch = projection_.Pitch(c);
        // Across yaw the ball subtends alpha / cos(pitch) (meridians converge off the equator).
        const float t = std::min(std::abs(pitch) + alpha, 1.4f);
        alpha_h = alpha / (1.0f - 0.5f * t * t);
        if (!PixelRect(projection_, yaw, pitch, alpha_h + cone_h_rad_, alpha + cone_v_rad_, &x0,
                       &y0, &x1, &y1)) {
            return out;
        }
    }
    // The pixels the ball's voxels can take as nearest: its angular extent plus half a pixel.
    // None in the image, or none hears silence: every voxel's update behind all echoes is empty.
    const auto heard = [&] {
        int nx0 = x0, nx1 = x1, ny0 = y0, ny1 = y1;
        const bool in_image =
            whole_image || PixelRect(projection_, yaw, pitch, alpha_h + half_px_h_rad_,
                                     alpha + half_px_v_rad_, &nx0, &ny0, &nx1, &ny1);
        return in_image && scan_.HearSilence(nx0, ny0, nx1, ny1) > 0;
    };
    if (parent == Region::kBehind) {  // behind every echo and ghost, out of every TSDF band
        const PreparedScan::Tile s = scan_.SummarizeCounts(x0, y0, x1, y1);
        if (s.no_returns == 0 || dc - radius > range_max_m_) return out;  // nobody speaks
        if (s.echoes == 0) {  // only silent pixels: the free case below
            out.free_dl = out.free_silent_dl = l_noret_;
            out.region = Region::kFree;
        } else if (heard()) {
            out.region = Region::kBehind;
        }
        return out;
    }
    const PreparedScan::Tile s = scan_.Summarize(x0, y0, x1, y1);
    const float dmin = dc - radius, dmax = dc + radius;
    out.tsdf_reach =
        dmax >= s.surface_min_m - truncation_m_ && dmin <= s.surface_max_m + truncation_m_;
    if (s.ghosts > 0 && dmax >= s.ghost_min_m - band_m_ && dmin <= s.ghost_max_m + band_m_) {
        out.region = Region::kMixed;  // counter-evidence at a rejected ghost (Eq. 2)
    } else {
        if (s.echoes == 0 && (s.no_returns == 0 || !carve_)) return out;
        const bool hidden_by_echoes = s.echoes == 0 || dmin > s.max_range_m + truncation_m_;
        const bool hidden_by_silence = !carve_ || s.no_returns == 0 || dmin > range_max_m_;
        if (hidden_by_echoes && hidden_by_silence) return out;
        if (!carve_) {
            if (dmax >= s.min_range_m - truncation_m_) out.region = Region::kMixed;
            return out;
        }
        // Eq. (2d): before every echo, and clear of the band of every fitted surface.
        const bool off_surfaces = !spare_surface_band_ || dmax < s.surface_min_m - band_m_ ||
                                  dmin > s.surface_max_m + band_m_;
        if (s.echoes == 0 || (dmax < s.min_range_m - band_m_ && off_surfaces)) {
            const float n = static_cast<float>(s.echoes + s.no_returns);
            out.free_dl = (s.echoes * l_miss_ + s.no_returns * l_noret_) / n;
            out.free_silent_dl = s.no_returns * l_noret_ / n;
            out.region = Region::kFree;
            return out;
        }
        const float far_entry = std::max(s.max_range_m, s.ghosts > 0 ? s.ghost_max_m : 0.0f);
        if (behind_balls_ && dmin > far_entry + band_m_ && dmin > s.surface_max_m + truncation_m_) {
            if (heard()) out.region = Region::kBehind;
            return out;
        }
        out.region = Region::kMixed;
    }
    const float near_entry =
        std::min(s.echoes > 0 ? s.min_range_m : 1e30f, s.ghosts > 0 ? s.ghost_min_m : 1e30f);
    out.free_below_m =
        carve_ ? std::min(near_entry - band_m_, s.surface_min_m - truncation_m_) : 0.0f;
    return out;
}

}  // namespace sonarmap::volume
