// The sonar's imaging geometry: pixel grid, field of view, beam widths, range limits.
//
// Pixel (px, py) of a W x H range image looks along (Water Linked's documented formula)
//   yaw   = px / (W - 1) * fovH - fovH / 2        (positive to the right, +y)
//   pitch = py / (H - 1) * fovV - fovV / 2        (positive upwards, -z)
// and a range r along it is the point, in the sonar frame (x forward, y right, z down),
//   x = r cos(pitch) cos(yaw),  y = r cos(pitch) sin(yaw),  z = -r sin(pitch).
// So column 0 looks 45 deg left, row 0 looks 20 deg down (z > 0) and the last row 20 deg up.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace sonarmap {

struct SensorModel {
    int width = 256;                         // pixels per row (yaw direction)
    int height = 64;                         // rows (pitch direction)
    double fov_horizontal_deg = 90.0;        // full horizontal field of view
    double fov_vertical_deg = 40.0;          // full vertical field of view
    double beam_width_horizontal_deg = 0.6;  // -3 dB two-way beam width across yaw
    double beam_width_vertical_deg = 2.4;    // -3 dB two-way beam width across pitch
    double range_min_m = 0.3;                // echoes closer than this are not reported
    double range_max_m = 15.0;               // echoes farther than this are not reported
    double range_scale_m = 50.0 / 65536.0;   // metres per raw range unit (recordings, PNGs)
    double rate_hz = 5.0;                    // scans per second
    double frequency_hz = 1.2e6;             // carrier frequency

    // 256 x 64 pixels, 90 x 40 deg, 1.2 MHz, 5 Hz: the mode the field work used.
    static SensorModel Sonar3D15Navigation();
    // 40 x 40 deg at 2.4 MHz, 20 Hz. The grid is kept at 256 x 64 and the beam widths halved
    // (beam width scales with wavelength for a fixed aperture): both are assumptions until
    // checked against a recording; readers take the geometry from each message instead.
    static SensorModel Sonar3D15HighFrequency();

    [[nodiscard]] bool IsValid(std::string* why) const;

    int PixelCount() const { return width * height; }

    // Direction angles of a (possibly fractional) pixel, in radians (formula above).
    double YawRad(double px) const;
    double PitchRad(double py) const;
    // Inverse of YawRad / PitchRad: fractional pixel coordinates of a direction.
    double PixelX(double yaw_rad) const;
    double PixelY(double pitch_rad) const;

    // Unit direction of a pixel in the sonar frame.
    Eigen::Vector3d Direction(double px, double py) const;
    // Unit direction from yaw and pitch angles (radians) in the sonar frame.
    static Eigen::Vector3d DirectionFromAngles(double yaw_rad, double pitch_rad);
    // Yaw and pitch (radians) of a direction in the sonar frame; the inverse of the above.
    static Eigen::Vector2d AnglesFromDirection(const Eigen::Vector3d& d_sonar);

    // Point at range_m along pixel (px, py), in the sonar frame.
    Eigen::Vector3d PixelToPoint(double px, double py, double range_m) const;
    // Fractional pixel of a point in the sonar frame; false when it is outside the field of
    // view (or at the origin).
    bool PointToPixel(const Eigen::Vector3d& p_sonar, double* px, double* py) const;

    // Whether a measured range is one the sensor would report.
    bool IsValidRange(double range_m) const {
        return range_m >= range_min_m && range_m <= range_max_m;
    }
};

}  // namespace sonarmap
