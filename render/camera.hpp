// Cameras of the renderer: pinhole (perspective) or orthographic, and the views of a dive.
//
// Camera frame: x right, y down, z forward (the viewing direction), as in OpenCV;
// T_world_camera maps camera-frame points to the world (z up). Pixel coordinates (u, v): u to
// the right, v down; the centre of pixel (i, j) is (i + 0.5, j + 0.5). A point p_camera =
// (x, y, z) projects to
//   perspective:   u = cx + f x / z,   v = cy + f y / z,   depth z (> 0 in front)        (1)
//   orthographic:  u = cx + x / s,     v = cy + y / s,     depth z (s = metres a pixel)  (2)
// and a pixel's ray is the inverse: from the centre of projection through (u, v) for (1), from
// (s (u - cx), s (v - cy), 0) along +z for (2).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "core/raycaster.hpp"

namespace sonarmap::render {

struct Camera {
    enum class Projection { kPerspective, kOrthographic };

    Projection projection = Projection::kPerspective;
    int width = 1024;   // pixels
    int height = 768;   // pixels
    double cx = 512.0;  // principal point, pixels
    double cy = 384.0;
    double focal_px = 800.0;         // perspective: focal length f, pixels
    double metres_per_pixel = 0.01;  // orthographic: s
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();

    // Positive sizes, finite parameters, a proper rotation; otherwise `why` says what is wrong.
    [[nodiscard]] bool IsValid(std::string* why) const;

    // The ray of pixel coordinates (u, v) in the world frame, Eq. (1) / (2) inverted.
    Ray PixelRay(double u, double v) const;
    // (u, v, depth) of a world point, Eq. (1) / (2); empty behind a perspective camera (depth
    // below 1 mm). Points outside the image are returned too.
    std::optional<Eigen::Vector3d> Project(const Eigen::Vector3d& p_world) const;
    // The same camera with every pixel quantity multiplied by `factor` (supersampling).
    Camera Scaled(double factor) const;
};

// Pixels kept free at each side of the image when a camera frames a set of points.
struct FrameMargins {
    int left = 40;
    int top = 40;
    int right = 40;
    int bottom = 40;
};

// Looking straight down (world -z), world +x to the right and +y up in the image, with the
// horizontal extent of `points_world` filling the image inside `margins`. The camera sits 1 m
// above the highest point. At least one point is needed (an assert).
Camera TopViewCamera(const std::vector<Eigen::Vector3d>& points_world, int width, int height,
                     const FrameMargins& margins);

// Perspective view from azimuth `azimuth_deg` (0 = from the south looking north, 90 = from the
// west) and `elevation_deg` above the horizon, vertical field of view `vertical_fov_deg`;
// placed and zoomed so that every point projects inside the image within `margins`. At least
// one point is needed (an assert).
Camera OrbitCamera(const std::vector<Eigen::Vector3d>& points_world, double azimuth_deg,
                   double elevation_deg, double vertical_fov_deg, int width, int height,
                   const FrameMargins& margins);

}  // namespace sonarmap::render
