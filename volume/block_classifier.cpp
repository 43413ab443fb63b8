#include "volume/block_classifier.hpp"

#include <algorithm>
#include <cmath>

namespace sonarmap::volume {

BlockClassifier::BlockClassifier(const PreparedScan& scan, const SensorModel& sensor,
                                 const VolumeConfig& config, const BeamCone& cone,
                                 const ImageProjection& projection, float range_far_m)
    : scan_(scan),
      projection_(projection),
      range_far_m_(range_far_m),
      range_max_m_(static_cast<float>(sensor.range_max_m)),
      band_m_(static_cast<float>(config.noise_band_m)),
      truncation_m_(static_cast<float>(config.TruncationM())),
      l_miss_(static_cast<float>(config.log_odds_miss)),
      l_noret_(static_cast<float>(config.log_odds_no_return)),
      carve_(config.carve != CarveMode::kNone) {
    cone_h_rad_ = (static_cast<float>(cone.WindowX()) + 0.5f) * projection.step_h;
    cone_v_rad_ = (static_cast<float>(cone.WindowY()) + 0.5f) * projection.step_v;
}

Region BlockClassifier::Classify(const Eigen::Vector3f& c, float radius, float* dl) const {
    const float dc = c.norm();
    if (dc - radius > range_far_m_) return Region::kSkip;
    int x0 = 0, x1 = scan_.width - 1, y0 = 0, y1 = scan_.height - 1;
    if (dc > 1.05f * radius) {
        // alpha = asin(rho / |c|) <= tan(alpha), and 1 / cos(t) <= 1 / (1 - t^2 / 2): cheap
        // upper bounds, so the window can only grow.
        const float sin_alpha = radius / dc;
        const float alpha = sin_alpha / std::sqrt(1.0f - sin_alpha * sin_alpha);
        const float yaw = projection_.Yaw(c), pitch = projection_.Pitch(c);
        // Across yaw the ball subtends alpha / cos(pitch) (meridians converge off the equator).
        const float t = std::min(std::abs(pitch) + alpha, 1.4f);
        const float ah = alpha / (1.0f - 0.5f * t * t) + cone_h_rad_;
        const float av = alpha + cone_v_rad_;
        const float fx0 = projection_.PixelX(yaw - ah), fx1 = projection_.PixelX(yaw + ah);
        const float fy0 = projection_.PixelY(pitch - av), fy1 = projection_.PixelY(pitch + av);
        if (fx1 < 0 || fx0 > scan_.width - 1 || fy1 < 0 || fy0 > scan_.height - 1) {
            return Region::kSkip;
        }
        x0 = std::max(0, static_cast<int>(std::floor(fx0)));
        x1 = std::min(scan_.width - 1, static_cast<int>(std::ceil(fx1)));
        y0 = std::max(0, static_cast<int>(std::floor(fy0)));
        y1 = std::min(scan_.height - 1, static_cast<int>(std::ceil(fy1)));
    }
    const PreparedScan::Tile s = scan_.Summarize(x0, y0, x1, y1);
    const float dmin = dc - radius, dmax = dc + radius;
    if (s.ghosts > 0 && dmax >= s.ghost_min_m - band_m_ && dmin <= s.ghost_max_m + band_m_) {
        return Region::kMixed;  // counter-evidence at a rejected ghost (Eq. 2)
    }
    if (s.echoes == 0 && (s.no_returns == 0 || !carve_)) return Region::kSkip;
    const bool hidden_by_echoes = s.echoes == 0 || dmin > s.max_range_m + truncation_m_;
    const bool hidden_by_silence = !carve_ || s.no_returns == 0 || dmin > range_max_m_;
    if (hidden_by_echoes && hidden_by_silence) return Region::kSkip;
    if (!carve_) return dmax < s.min_range_m - truncation_m_ ? Region::kSkip : Region::kMixed;
    if (s.echoes > 0 && dmax >= s.min_range_m - band_m_) return Region::kMixed;
    const float n = static_cast<float>(s.echoes + s.no_returns);
    *dl = (s.echoes * l_miss_ + s.no_returns * l_noret_) / n;
    return Region::kFree;
}

}  // namespace sonarmap::volume
