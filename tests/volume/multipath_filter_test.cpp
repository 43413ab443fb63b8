// Raycast validation: an echo behind a known wall is rejected only when the wall blocks its
// whole beam footprint; an echo whose footprint reaches past the wall's edge is a true echo.
#include "volume/multipath_filter.hpp"

#include <gtest/gtest.h>

#include "synthetic_scans.hpp"

namespace sonarmap::volume {
namespace {

// A known wall x = 4 m covering y <= edge_y; the sonar at the origin looking along +x.
struct Fixture {
    SensorModel sensor = SensorModel::Sonar3D15Navigation();
    RaycastValidator validator;
    explicit Fixture(double edge_y) {
        TriangleMesh wall;
        const float e = static_cast<float>(edge_y);
        wall.vertices = {
            {4.0f, -8.0f, -8.0f}, {4.0f, e, -8.0f}, {4.0f, e, 8.0f}, {4.0f, -8.0f, 8.0f}};
        wall.triangles = {{0, 1, 2}, {0, 2, 3}};
        validator.SetMap(wall);
    }
    // Validates one echo at `range_m` on pixel (px, 32) with cones or thin rays; true = kept.
    bool Kept(int px, float range_m, bool cones) const {
        std::vector<float> range(static_cast<size_t>(sensor.PixelCount()), 0.0f);
        range[static_cast<size_t>(32 * sensor.width + px)] = range_m;
        const BeamCone cone(sensor, cones, 0.75);
        validator.Validate(sensor, cone, Eigen::Isometry3d::Identity(), 0.10, &range);
        return range[static_cast<size_t>(32 * sensor.width + px)] > 0.0f;
    }
};

TEST(RaycastValidator, EchoBehindTheMiddleOfAKnownWallIsRejected) {
    const Fixture f(8.0);
    EXPECT_FALSE(f.Kept(128, 6.0f, true));
    EXPECT_FALSE(f.Kept(128, 6.0f, false));
    EXPECT_TRUE(f.Kept(128, 4.05f, true)) << "an echo within the noise band of the wall is kept";
}

TEST(RaycastValidator, EchoWhoseFootprintReachesPastTheWallsEdgeIsKept) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    // The wall's edge just right of pixel 140's axis: the axis hits the wall, the right half of
    // the footprint (+0.45 deg) passes it.
    const double yaw = sensor.YawRad(140.0);
    const Fixture f(4.0 * std::tan(yaw + 0.2 * M_PI / 180.0));
    EXPECT_TRUE(f.Kept(140, 6.0f, true)) << "cones: the footprint sees past the edge";
    EXPECT_FALSE(f.Kept(140, 6.0f, false)) << "thin rays: the axis is blocked";
    // Farther from the edge the whole footprint is behind the wall again.
    EXPECT_FALSE(f.Kept(132, 6.0f, true));
}

}  // namespace
}  // namespace sonarmap::volume
