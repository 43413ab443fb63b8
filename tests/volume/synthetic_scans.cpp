#include "synthetic_scans.hpp"

#include <cmath>
#include <random>
#include <vector>

namespace sonarmap::volume::testing {

TriangleMesh WallMesh(double x_m, double half_m) {
    TriangleMesh m;
    const float x = static_cast<float>(x_m), h = static_cast<float>(half_m);
    m.vertices = {{x, -h, -h}, {x, h, -h}, {x, h, h}, {x, -h, h}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    return m;
}

TriangleMesh SphereMesh(const Eigen::Vector3d& centre, double radius_m, int rings) {
    TriangleMesh m;
    const int segments = 2 * rings;
    for (int i = 0; i <= rings; ++i) {
        const double theta = M_PI * i / rings;
        for (int j = 0; j < segments; ++j) {
            const double phi = 2.0 * M_PI * j / segments;
            const Eigen::Vector3d p =
                centre + radius_m * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                                    std::sin(theta) * std::sin(phi),
                                                    std::cos(theta));
            m.vertices.push_back(p.cast<float>());
        }
    }
    for (int i = 0; i < rings; ++i) {
        for (int j = 0; j < segments; ++j) {
            const int a = i * segments + j, b = i * segments + (j + 1) % segments;
            const int c = a + segments, d = b + segments;
            m.triangles.emplace_back(a, c, b);
            m.triangles.emplace_back(b, c, d);
        }
    }
    return m;
}

Raycaster MakeRaycaster(const TriangleMesh& mesh) {
    Raycaster r;
    (void)r.AddMesh(mesh);
    (void)r.Commit();
    return r;
}

Scan RenderScan(const Raycaster& raycaster, const SensorModel& sensor,
                const Eigen::Isometry3d& T_world_sonar, int index) {
    Scan scan;
    scan.index = index;
    scan.stamp_s = index / sensor.rate_hz;
    scan.range = RangeImage(sensor.width, sensor.height);
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            Ray ray;
            ray.origin = T_world_sonar.translation().cast<float>();
            ray.direction = (T_world_sonar.linear() * sensor.Direction(px, py)).cast<float>();
            const RayHit hit = raycaster.Cast(ray);
            if (hit.hit() && sensor.IsValidRange(hit.range_m)) scan.range.at(px, py) = hit.range_m;
        }
    }
    return scan;
}

Scan RenderFootprintScan(const Raycaster& raycaster, const SensorModel& sensor,
                         const Eigen::Isometry3d& T_world_sonar, int index) {
    constexpr double kSpan = 0.75;
    const double step_h = sensor.fov_horizontal_deg / (sensor.width - 1);
    const double step_v = sensor.fov_vertical_deg / (sensor.height - 1);
    std::mt19937 rng(static_cast<unsigned>(1000 + index));
    std::exponential_distribution<double> fading(1.0);
    Scan scan;
    scan.index = index;
    scan.stamp_s = index / sensor.rate_hz;
    scan.range = RangeImage(sensor.width, sensor.height);
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            double best = 0.0;
            for (int ih = -1; ih <= 1; ++ih) {
                for (int iv = -2; iv <= 2; ++iv) {
                    const double uh = ih * kSpan, uv = 0.5 * iv * kSpan;  // in beam widths
                    Ray ray;
                    ray.origin = T_world_sonar.translation().cast<float>();
                    ray.direction =
                        (T_world_sonar.linear() *
                         sensor.Direction(px + uh * sensor.beam_width_horizontal_deg / step_h,
                                          py + uv * sensor.beam_width_vertical_deg / step_v))
                            .cast<float>();
                    const RayHit hit = raycaster.Cast(ray);
                    const double power =
                        std::exp(-4.0 * std::log(2.0) * (uh * uh + uv * uv)) * fading(rng);
                    if (hit.hit() && sensor.IsValidRange(hit.range_m) && power > best) {
                        best = power;
                        scan.range.at(px, py) = hit.range_m;
                    }
                }
            }
        }
    }
    return scan;
}

TriangleMesh PlaneMesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                       double half_m) {
    const Eigen::Vector3d n = normal.normalized();
    const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
    TriangleMesh m;
    for (const auto& [s, t] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
        m.vertices.push_back((centre + half_m * (s * a + t * b)).cast<float>());
    }
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    return m;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
    const Eigen::Vector3d x = (target - position).normalized();
    Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(x);  // right of forward, z up -> -y left
    if (y.norm() < 1e-6) y = Eigen::Vector3d::UnitY();
    y = -y.normalized();                   // sonar y is to the right
    const Eigen::Vector3d z = x.cross(y);  // down
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() << x, y, z;
    T.translation() = position;
    return T;
}

}  // namespace sonarmap::volume::testing
