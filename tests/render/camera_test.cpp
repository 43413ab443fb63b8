// Cameras: Eq. (1) / (2) and their inverse, and the framing of the dive views.
#include "render/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace sonarmap::render {
namespace {

TEST(Camera, TopViewPutsNorthUpAndFillsTheImage) {
    // A 10 m x 5 m rectangle in a 200 x 100 image without margins: 5 cm a pixel.
    const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {10, 0, 0}, {10, 5, -2}, {0, 5, 1}};
    const Camera camera = TopViewCamera(points, 200, 100, FrameMargins{0, 0, 0, 0});
    ASSERT_TRUE(camera.IsValid(nullptr));
    EXPECT_NEAR(camera.metres_per_pixel, 0.05, 1e-12);
    const auto sw = camera.Project({0, 0, 0});  // south-west: bottom-left corner
    const auto ne = camera.Project({10, 5, 0});
    ASSERT_TRUE(sw && ne);
    EXPECT_NEAR(sw->x(), 0.0, 1e-9);
    EXPECT_NEAR(sw->y(), 100.0, 1e-9);
    EXPECT_NEAR(ne->x(), 200.0, 1e-9);
    EXPECT_NEAR(ne->y(), 0.0, 1e-9);
    // Depth grows downwards, from 1 m above the highest point.
    EXPECT_NEAR(camera.Project({5, 2.5, 1})->z(), 1.0, 1e-9);
    EXPECT_NEAR(camera.Project({5, 2.5, -2})->z(), 4.0, 1e-9);
}

TEST(Camera, MarginsAreKeptFree) {
    const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {10, 10, 0}};
    const Camera camera = TopViewCamera(points, 300, 200, FrameMargins{10, 20, 90, 30});
    const auto lo = camera.Project({0, 0, 0}), hi = camera.Project({10, 10, 0});
    EXPECT_GE(lo->x(), 10.0 - 1e-9);
    EXPECT_LE(hi->x(), 210.0 + 1e-9);
    EXPECT_GE(hi->y(), 20.0 - 1e-9);
    EXPECT_LE(lo->y(), 170.0 + 1e-9);
}

TEST(Camera, PixelRayAndProjectAreInverse) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 640.0), v(0.0, 480.0), t(0.5, 30.0);
    const std::vector<Eigen::Vector3d> points = {{-5, -3, -1}, {20, 7, 4}, {3, 12, -6}};
    for (const Camera& camera :
         {TopViewCamera(points, 640, 480, {}), OrbitCamera(points, 30, 40, 50, 640, 480, {})}) {
        for (int k = 0; k < 100; ++k) {
            const double uu = u(rng), vv = v(rng);
            const Ray ray = camera.PixelRay(uu, vv);
            EXPECT_NEAR(ray.direction.norm(), 1.0f, 1e-5f);
            const Eigen::Vector3d p = (ray.origin + float(t(rng)) * ray.direction).cast<double>();
            const auto uvz = camera.Project(p);
            ASSERT_TRUE(uvz);
            EXPECT_NEAR(uvz->x(), uu, 1e-2);
            EXPECT_NEAR(uvz->y(), vv, 1e-2);
        }
    }
}

TEST(Camera, OrbitFramesEveryPointAndLooksTheRightWay) {
    std::vector<Eigen::Vector3d> points;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> x(-50, 80), y(-10, 30), z(-8, 2);
    for (int i = 0; i < 500; ++i) points.emplace_back(x(rng), y(rng), z(rng));
    for (double azimuth : {0.0, 90.0, 200.0, 333.0}) {
        const Camera camera = OrbitCamera(points, azimuth, 35, 40, 800, 600, FrameMargins{});
        ASSERT_TRUE(camera.IsValid(nullptr));
        for (const Eigen::Vector3d& p : points) {
            const auto uvz = camera.Project(p);
            ASSERT_TRUE(uvz);
            EXPECT_GE(uvz->x(), 40.0 - 1e-6);
            EXPECT_LE(uvz->x(), 760.0 + 1e-6);
            EXPECT_GE(uvz->y(), 40.0 - 1e-6);
            EXPECT_LE(uvz->y(), 560.0 + 1e-6);
        }
        // Forward: azimuth 0 looks north, 90 east; downwards at 35 degrees.
        const Eigen::Vector3d forward = camera.T_world_camera.linear().col(2);
        const double a = azimuth * M_PI / 180.0, e = 35.0 * M_PI / 180.0;
        EXPECT_NEAR(forward.x(), std::sin(a) * std::cos(e), 1e-9);
        EXPECT_NEAR(forward.y(), std::cos(a) * std::cos(e), 1e-9);
        EXPECT_NEAR(forward.z(), -std::sin(e), 1e-9);
        // Image up is world up: the camera's y axis (down in the image) points down.
        EXPECT_LT(camera.T_world_camera.linear().col(1).z(), 0.0);
    }
}

TEST(Camera, PointsBehindAPerspectiveCameraDoNotProject) {
    const Camera camera = OrbitCamera({{0, 0, 0}, {1, 1, 1}}, 0, 30, 40, 100, 100, {});
    const Eigen::Vector3d behind =
        camera.T_world_camera * Eigen::Vector3d(0, 0, -1.0);  // 1 m behind the centre
    EXPECT_FALSE(camera.Project(behind));
}

TEST(Camera, IsValidSaysWhatIsWrong) {
    std::string why;
    Camera camera;
    camera.focal_px = 0.0;
    EXPECT_FALSE(camera.IsValid(&why));
    EXPECT_NE(why.find("focal"), std::string::npos);
    camera = Camera();
    camera.width = 0;
    EXPECT_FALSE(camera.IsValid(&why));
    camera = Camera();
    camera.T_world_camera.translation().x() = std::nan("");
    EXPECT_FALSE(camera.IsValid(&why));
    EXPECT_NE(why.find("pose"), std::string::npos);
    camera = Camera();
    camera.projection = Camera::Projection::kOrthographic;
    camera.metres_per_pixel = -1.0;
    EXPECT_FALSE(camera.IsValid(&why));
}

}  // namespace
}  // namespace sonarmap::render
