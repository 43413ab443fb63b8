#include "frontend/adaptive_threshold.hpp"

#include <algorithm>
#include <cmath>

namespace sonarmap::frontend {

void AdaptiveThreshold::UpdateModelDeviation(const Eigen::Isometry3d& model_deviation) {
    const double theta = Eigen::AngleAxisd(model_deviation.rotation()).angle();
    const double delta_rot = 2.0 * max_range_m_ * std::sin(0.5 * theta);  // Eq. (5)
    const double delta_trans = model_deviation.translation().norm();
    const double e = delta_rot + delta_trans;  // Eq. (6)
    if (!std::isfinite(e) || e <= config_.min_motion_m) return;
    sse2_ += e * e;
    ++samples_;
}

double AdaptiveThreshold::ThresholdM() const {
    if (samples_ < 1) return config_.initial_threshold_m;
    return std::max(config_.min_threshold_m, std::sqrt(sse2_ / samples_));  // Eq. (7)
}

}  // namespace sonarmap::frontend
