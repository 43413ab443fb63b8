#include "core/sensor_model.hpp"

#include <cmath>
#include <sstream>

namespace sonarmap {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

}  // namespace

SensorModel SensorModel::Sonar3D15Navigation() { return SensorModel{}; }

SensorModel SensorModel::Sonar3D15HighFrequency() {
    SensorModel model;
    model.fov_horizontal_deg = 40.0;
    model.fov_vertical_deg = 40.0;
    model.beam_width_horizontal_deg = 0.3;
    model.beam_width_vertical_deg = 1.2;
    model.rate_hz = 20.0;
    model.frequency_hz = 2.4e6;
    return model;
}

bool SensorModel::IsValid(std::string* why) const {
    std::ostringstream problem;
    if (width < 2 || height < 2) {
        problem << "image size " << width << " x " << height << " must be at least 2 x 2";
    } else if (!(fov_horizontal_deg > 0.0 && fov_horizontal_deg < 180.0)) {
        problem << "fov_horizontal_deg " << fov_horizontal_deg << " must be in (0, 180)";
    } else if (!(fov_vertical_deg > 0.0 && fov_vertical_deg < 180.0)) {
        problem << "fov_vertical_deg " << fov_vertical_deg << " must be in (0, 180)";
    } else if (!(beam_width_horizontal_deg > 0.0 && beam_width_horizontal_deg < 90.0)) {
        problem << "beam_width_horizontal_deg " << beam_width_horizontal_deg
                << " must be in (0, 90)";
    } else if (!(beam_width_vertical_deg > 0.0 && beam_width_vertical_deg < 90.0)) {
        problem << "beam_width_vertical_deg " << beam_width_vertical_deg << " must be in (0, 90)";
    } else if (!(range_min_m >= 0.0 && range_max_m > range_min_m && std::isfinite(range_max_m))) {
        problem << "range limits [" << range_min_m << ", " << range_max_m
                << "] m must satisfy 0 <= min < max < inf";
    } else if (!(range_scale_m > 0.0 && std::isfinite(range_scale_m))) {
        problem << "range_scale_m " << range_scale_m << " must be positive";
    } else if (!(rate_hz > 0.0 && std::isfinite(rate_hz))) {
        problem << "rate_hz " << rate_hz << " must be positive";
    }
    const std::string text = problem.str();
    if (why != nullptr) *why = text;
    return text.empty();
}

double SensorModel::YawRad(double px) const {
    const double fov = fov_horizontal_deg * kDegToRad;
    return px / (width - 1) * fov - fov / 2.0;
}

double SensorModel::PitchRad(double py) const {
    const double fov = fov_vertical_deg * kDegToRad;
    return py / (height - 1) * fov - fov / 2.0;
}

double SensorModel::PixelX(double yaw_rad) const {
    const double fov = fov_horizontal_deg * kDegToRad;
    return (yaw_rad + fov / 2.0) / fov * (width - 1);
}

double SensorModel::PixelY(double pitch_rad) const {
    const double fov = fov_vertical_deg * kDegToRad;
    return (pitch_rad + fov / 2.0) / fov * (height - 1);
}

Eigen::Vector3d SensorModel::DirectionFromAngles(double yaw_rad, double pitch_rad) {
    const double cp = std::cos(pitch_rad);
    return {cp * std::cos(yaw_rad), cp * std::sin(yaw_rad), -std::sin(pitch_rad)};
}

Eigen::Vector2d SensorModel::AnglesFromDirection(const Eigen::Vector3d& d_sonar) {
    const double horizontal = std::hypot(d_sonar.x(), d_sonar.y());
    return {std::atan2(d_sonar.y(), d_sonar.x()), std::atan2(-d_sonar.z(), horizontal)};
}

Eigen::Vector3d SensorModel::Direction(double px, double py) const {
    return DirectionFromAngles(YawRad(px), PitchRad(py));
}

Eigen::Vector3d SensorModel::PixelToPoint(double px, double py, double range_m) const {
    return range_m * Direction(px, py);
}

bool SensorModel::PointToPixel(const Eigen::Vector3d& p_sonar, double* px, double* py) const {
    if (p_sonar.norm() <= 0.0 || p_sonar.x() <= 0.0) return false;
    const Eigen::Vector2d angles = AnglesFromDirection(p_sonar);
    const double x = PixelX(angles.x());
    const double y = PixelY(angles.y());
    if (x < -0.5 || x > width - 0.5 || y < -0.5 || y > height - 0.5) return false;
    *px = x;
    *py = y;
    return true;
}

}  // namespace sonarmap
