#include "synthetic_scans.hpp"

#include <cmath>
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
