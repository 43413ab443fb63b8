#include "volume/beam_cone.hpp"

#include <cmath>

namespace sonarmap::volume {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// One axis of Eq. (1), tabulated over |d| in [0, half] pixels.
std::vector<float> Table(double half_px, double step_rad, double beam_rad, int steps_per_px,
                         bool cones) {
    const int n = static_cast<int>(std::ceil(half_px * steps_per_px)) + 2;
    std::vector<float> table(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
        const double a = static_cast<double>(i) / steps_per_px * step_rad / beam_rad;
        table[static_cast<size_t>(i)] =
            cones ? static_cast<float>(std::exp(-4.0 * std::log(2.0) * a * a)) : 1.0f;
    }
    return table;
}

}  // namespace

BeamCone::BeamCone(const SensorModel& sensor, bool use_cones, double span) : cones_(use_cones) {
    const double step_h = sensor.fov_horizontal_deg * kDegToRad / (sensor.width - 1);
    const double step_v = sensor.fov_vertical_deg * kDegToRad / (sensor.height - 1);
    const double bw_h = sensor.beam_width_horizontal_deg * kDegToRad;
    const double bw_v = sensor.beam_width_vertical_deg * kDegToRad;
    half_angle_h_rad_ = span * bw_h;
    half_angle_v_rad_ = span * bw_v;
    half_px_x_ = use_cones ? half_angle_h_rad_ / step_h : 0.5;
    half_px_y_ = use_cones ? half_angle_v_rad_ / step_v : 0.5;
    if (!use_cones) half_angle_h_rad_ = 0.5 * step_h, half_angle_v_rad_ = 0.5 * step_v;
    table_x_ = Table(half_px_x_, step_h, bw_h, kStepsPerPixel, use_cones);
    table_y_ = Table(half_px_y_, step_v, bw_v, kStepsPerPixel, use_cones);
    window_x_ = static_cast<int>(std::floor(half_px_x_));
    window_y_ = static_cast<int>(std::floor(half_px_y_));
    for (int dy = -window_y_; dy <= window_y_; ++dy) {
        for (int dx = -window_x_; dx <= window_x_; ++dx) {
            window_g_.push_back(Weight(static_cast<float>(dx), static_cast<float>(dy)));
        }
    }
}

Eigen::Vector2d BeamCone::FootprintHalfExtentsM(double range_m) const {
    return {range_m * std::tan(half_angle_h_rad_), range_m * std::tan(half_angle_v_rad_)};
}

}  // namespace sonarmap::volume
