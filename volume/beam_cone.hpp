// The beam cone of one Sonar 3D-15 pixel: which pixels see a direction, and how strongly.
//
// Pixel (px, py) looks along (yaw_px, pitch_py) (core/sensor_model.hpp). Its two-way beam
// pattern is modelled as a separable Gaussian whose full width at half maximum is the beam
// width (0.6 deg across yaw, 2.4 deg across pitch):
//   g(dyaw, dpitch) = exp(-4 ln2 [(dyaw / bw_h)^2 + (dpitch / bw_v)^2])            (Eq. 1)
// A direction at angular offset (dyaw, dpitch) from the axis is inside the cone when
// |dyaw| <= span * bw_h and |dpitch| <= span * bw_v. Expressed in pixels (dx = dyaw / step_h),
// the cone of a direction at fractional pixel (fx, fy) covers the pixels with
// |px - fx| <= HalfWindowPxX(), |py - fy| <= HalfWindowPxY(): about 3 x 5 pixels at the default
// span. The footprint at range r is r * tan(span * bw) either side of the axis, so it widens
// linearly with range (0.16 m x 0.63 m between the -3 dB points at 15 m).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/sensor_model.hpp"

namespace sonarmap::volume {

class BeamCone {
  public:
    // `use_cones` false gives thin rays: only the nearest pixel, weight 1.
    BeamCone(const SensorModel& sensor, bool use_cones, double span);

    bool cones() const { return cones_; }
    // Half window in fractional pixels (0.5 for thin rays).
    double HalfWindowPxX() const { return half_px_x_; }
    double HalfWindowPxY() const { return half_px_y_; }
    // Eq. (1) for a pixel offset (in pixels) from the direction's fractional pixel; 0 outside
    // the cone. Thin rays: 1 for the nearest pixel.
    float Weight(float dx_px, float dy_px) const { return WeightX(dx_px) * WeightY(dy_px); }
    float WeightX(float dx_px) const { return Lookup(table_x_, half_px_x_, dx_px); }
    float WeightY(float dy_px) const { return Lookup(table_y_, half_px_y_, dy_px); }
    // The whole-pixel window of a voxel's nearest pixel (volume/cone_window.hpp): the pixels
    // p + (dx, dy), |dx| <= WindowX(), |dy| <= WindowY() (the half window rounded down; 0 for
    // thin rays), with Eq. (1) at those offsets tabulated.
    int WindowX() const { return window_x_; }
    int WindowY() const { return window_y_; }
    float WindowWeight(int dx, int dy) const {
        return window_g_[static_cast<size_t>((dy + window_y_) * (2 * window_x_ + 1) + dx +
                                             window_x_)];
    }
    // Half extents (horizontal, vertical) of the footprint at `range_m`, metres.
    Eigen::Vector2d FootprintHalfExtentsM(double range_m) const;

  private:
    static constexpr int kStepsPerPixel = 64;
    float Lookup(const std::vector<float>& table, double half, float d) const {
        const float a = d < 0.0f ? -d : d;
        if (a > half) return 0.0f;
        return table[static_cast<size_t>(a * kStepsPerPixel + 0.5f)];
    }

    bool cones_;
    double half_px_x_, half_px_y_;
    double half_angle_h_rad_, half_angle_v_rad_;
    std::vector<float> table_x_, table_y_;  // g along one axis at |d| = i / kStepsPerPixel
    int window_x_ = 0, window_y_ = 0;
    std::vector<float> window_g_;  // (2 WindowY + 1) rows of (2 WindowX + 1)
};

}  // namespace sonarmap::volume
