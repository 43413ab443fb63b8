#include "render/camera.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "core/trajectory.hpp"

namespace sonarmap::render {
namespace {

constexpr double kMinDepthM = 1e-3;
constexpr double kPi = 3.14159265358979323846;

// Rotation whose columns are the camera axes x (right), y (down), z (forward) in the world.
Eigen::Matrix3d LookRotation(const Eigen::Vector3d& forward) {
    const Eigen::Vector3d z = forward.normalized();
    Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
    if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();  // straight down or up
    x.normalize();
    const Eigen::Vector3d y = z.cross(x);
    Eigen::Matrix3d R;
    R << x, y, z;
    return R;
}

}  // namespace

bool Camera::IsValid(std::string* why) const {
    auto fail = [why](const std::string& message) {
        if (why != nullptr) *why = message;
        return false;
    };
    if (width <= 0 || height <= 0) return fail("camera image size must be positive");
    if (!std::isfinite(cx) || !std::isfinite(cy)) return fail("camera principal point not finite");
    if (projection == Projection::kPerspective && !(focal_px > 0.0 && std::isfinite(focal_px))) {
        return fail("perspective camera needs a positive finite focal length");
    }
    if (projection == Projection::kOrthographic &&
        !(metres_per_pixel > 0.0 && std::isfinite(metres_per_pixel))) {
        return fail("orthographic camera needs a positive finite pixel size");
    }
    if (!IsValidPose(T_world_camera))
        return fail("camera pose is not a finite proper rigid motion");
    return true;
}

Ray Camera::PixelRay(double u, double v) const {
    Ray ray;
    const Eigen::Matrix3d& R = T_world_camera.linear();
    if (projection == Projection::kPerspective) {
        const Eigen::Vector3d d_camera((u - cx) / focal_px, (v - cy) / focal_px, 1.0);
        ray.origin = T_world_camera.translation().cast<float>();
        ray.direction = (R * d_camera.normalized()).cast<float>();
    } else {
        const Eigen::Vector3d o_camera(metres_per_pixel * (u - cx), metres_per_pixel * (v - cy),
                                       0.0);
        ray.origin = (T_world_camera * o_camera).cast<float>();
        ray.direction = R.col(2).cast<float>();
    }
    return ray;
}

std::optional<Eigen::Vector3d> Camera::Project(const Eigen::Vector3d& p_world) const {
    const Eigen::Vector3d q = T_world_camera.inverse() * p_world;
    if (!q.allFinite()) return std::nullopt;
    if (projection == Projection::kPerspective) {
        if (q.z() < kMinDepthM) return std::nullopt;
        return Eigen::Vector3d(cx + focal_px * q.x() / q.z(), cy + focal_px * q.y() / q.z(), q.z());
    }
    return Eigen::Vector3d(cx + q.x() / metres_per_pixel, cy + q.y() / metres_per_pixel, q.z());
}

Camera Camera::Scaled(double factor) const {
    Camera c = *this;
    c.width = static_cast<int>(std::lround(width * factor));
    c.height = static_cast<int>(std::lround(height * factor));
    c.cx = cx * factor;
    c.cy = cy * factor;
    c.focal_px = focal_px * factor;
    c.metres_per_pixel = metres_per_pixel / factor;
    return c;
}

Camera TopViewCamera(const std::vector<Eigen::Vector3d>& points_world, int width, int height,
                     const FrameMargins& margins) {
    assert(!points_world.empty());
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : points_world) box.extend(p);
    Camera camera;
    camera.projection = Camera::Projection::kOrthographic;
    camera.width = width;
    camera.height = height;
    const double usable_w = std::max(1, width - margins.left - margins.right);
    const double usable_h = std::max(1, height - margins.top - margins.bottom);
    camera.cx = margins.left + 0.5 * usable_w;
    camera.cy = margins.top + 0.5 * usable_h;
    const Eigen::Vector3d extent = box.sizes();
    camera.metres_per_pixel = std::max({extent.x() / usable_w, extent.y() / usable_h, 1e-4});
    Eigen::Matrix3d R;
    R << 1, 0, 0,  //
        0, -1, 0,  //
        0, 0, -1;  // columns: x right = east, y down = south, z forward = down
    camera.T_world_camera.linear() = R;
    const Eigen::Vector3d centre = box.center();
    camera.T_world_camera.translation() =
        Eigen::Vector3d(centre.x(), centre.y(), box.max().z() + 1.0);
    return camera;
}

Camera OrbitCamera(const std::vector<Eigen::Vector3d>& points_world, double azimuth_deg,
                   double elevation_deg, double vertical_fov_deg, int width, int height,
                   const FrameMargins& margins) {
    assert(!points_world.empty());
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : points_world) box.extend(p);
    const double az = azimuth_deg * kPi / 180.0;
    const double el = std::clamp(elevation_deg, -89.0, 89.0) * kPi / 180.0;
    const Eigen::Vector3d forward(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el),
                                  -std::sin(el));
    const Eigen::Matrix3d R = LookRotation(forward);
    const Eigen::Vector3d target = box.center();

    // Distance d along -forward from the target so that every point is in front and inside
    // the field of view: with a = R^T (p - target), the camera-frame point is a + d e_z.
    const double tan_v = std::tan(0.5 * std::clamp(vertical_fov_deg, 5.0, 150.0) * kPi / 180.0);
    const double tan_h = tan_v * width / height;
    const double near_m = std::max(0.05 * box.sizes().norm(), 0.1);
    double d = 0.0;
    for (const Eigen::Vector3d& p : points_world) {
        const Eigen::Vector3d a = R.transpose() * (p - target);
        d = std::max(
            {d, std::abs(a.x()) / tan_h - a.z(), std::abs(a.y()) / tan_v - a.z(), near_m - a.z()});
    }
    Camera camera;
    camera.projection = Camera::Projection::kPerspective;
    camera.width = width;
    camera.height = height;
    camera.T_world_camera.linear() = R;
    camera.T_world_camera.translation() = target - d * forward;

    // Zoom and shift (focal length, principal point) so that the projected points fill the
    // image minus the margin.
    double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
    double y_min = x_min, y_max = -x_min;
    for (const Eigen::Vector3d& p : points_world) {
        const Eigen::Vector3d q = camera.T_world_camera.inverse() * p;
        x_min = std::min(x_min, q.x() / q.z());
        x_max = std::max(x_max, q.x() / q.z());
        y_min = std::min(y_min, q.y() / q.z());
        y_max = std::max(y_max, q.y() / q.z());
    }
    const double usable_w = std::max(1, width - margins.left - margins.right);
    const double usable_h = std::max(1, height - margins.top - margins.bottom);
    camera.focal_px = std::min(usable_w / std::max(x_max - x_min, 1e-6),
                               usable_h / std::max(y_max - y_min, 1e-6));
    camera.focal_px = std::min(camera.focal_px, 100.0 * std::max(width, height));
    camera.cx = margins.left + 0.5 * usable_w - camera.focal_px * 0.5 * (x_min + x_max);
    camera.cy = margins.top + 0.5 * usable_h - camera.focal_px * 0.5 * (y_min + y_max);
    return camera;
}

}  // namespace sonarmap::render
