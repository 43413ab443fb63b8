// Internal to volume/: sonar-frame points to fractional pixels, fast enough for every voxel.
//
// The Sonar 3D-15 image is equiangular (core/sensor_model.hpp): a point p_sonar at yaw
// atan2(y, x) and pitch atan2(-z, sqrt(x^2 + y^2)) falls on the fractional pixel
//   fx = (yaw + fov_h / 2) / step_h,   fy = (pitch + fov_v / 2) / step_v
// with step = fov / (pixels - 1). The nearest pixel is (floor(fx + 1/2), floor(fy + 1/2)).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/sensor_model.hpp"

namespace sonarmap::volume {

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

// FastAtan2 with selects instead of branches (the same arithmetic, the same results), for loops
// over voxels that the compiler vectorises.
inline float FastAtan2Select(float y, float x) {
    const float ax = std::abs(x), ay = std::abs(y);
    const float mx = std::max(ax, ay), mn = std::min(ax, ay);
    const float a = mn / std::max(mx, 1.17549435e-38f);  // 0 at the origin, as FastAtan2
    const float s = a * a;
    float r =
        a * (0.99997726f +
             s * (-0.33262347f +
                  s * (0.19354346f + s * (-0.11643287f + s * (0.05265332f - s * 0.01172120f)))));
    r = ay > ax ? 1.57079637f - r : r;
    r = x < 0.0f ? 3.14159274f - r : r;
    return y < 0.0f ? -r : r;
}

struct ImageProjection {
    explicit ImageProjection(const SensorModel& sensor) {
        constexpr double kDegToRad = M_PI / 180.0;
        width = sensor.width;
        height = sensor.height;
        step_h = static_cast<float>(sensor.fov_horizontal_deg * kDegToRad / (sensor.width - 1));
        step_v = static_cast<float>(sensor.fov_vertical_deg * kDegToRad / (sensor.height - 1));
        inv_step_h = 1.0f / step_h;
        inv_step_v = 1.0f / step_v;
        half_fov_h = static_cast<float>(0.5 * sensor.fov_horizontal_deg * kDegToRad);
        half_fov_v = static_cast<float>(0.5 * sensor.fov_vertical_deg * kDegToRad);
    }

    float Yaw(const Eigen::Vector3f& p) const { return FastAtan2(p.y(), p.x()); }
    float Pitch(const Eigen::Vector3f& p) const {
        return FastAtan2(-p.z(), std::sqrt(p.x() * p.x() + p.y() * p.y()));
    }
    float PixelX(float yaw_rad) const { return (yaw_rad + half_fov_h) * inv_step_h; }
    float PixelY(float pitch_rad) const { return (pitch_rad + half_fov_v) * inv_step_v; }

    int width = 0, height = 0;
    float step_h = 0.0f, step_v = 0.0f, inv_step_h = 0.0f, inv_step_v = 0.0f;
    float half_fov_h = 0.0f, half_fov_v = 0.0f;
};

}  // namespace sonarmap::volume
