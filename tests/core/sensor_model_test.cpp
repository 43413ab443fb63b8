#include "core/sensor_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/scan.hpp"

namespace sonarmap {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(SensorModelTest, DefaultIsTheNavigationMode) {
    const SensorModel model = SensorModel::Sonar3D15Navigation();
    EXPECT_EQ(model.width, 256);
    EXPECT_EQ(model.height, 64);
    EXPECT_DOUBLE_EQ(model.fov_horizontal_deg, 90.0);
    EXPECT_DOUBLE_EQ(model.fov_vertical_deg, 40.0);
    EXPECT_DOUBLE_EQ(model.beam_width_horizontal_deg, 0.6);
    EXPECT_DOUBLE_EQ(model.beam_width_vertical_deg, 2.4);
    EXPECT_DOUBLE_EQ(model.range_max_m, 15.0);
    EXPECT_DOUBLE_EQ(model.range_scale_m, 50.0 / 65536.0);
    EXPECT_DOUBLE_EQ(model.rate_hz, 5.0);
    std::string why;
    EXPECT_TRUE(model.IsValid(&why)) << why;

    const SensorModel fast = SensorModel::Sonar3D15HighFrequency();
    EXPECT_DOUBLE_EQ(fast.fov_horizontal_deg, 40.0);
    EXPECT_DOUBLE_EQ(fast.fov_vertical_deg, 40.0);
    EXPECT_DOUBLE_EQ(fast.rate_hz, 20.0);
    EXPECT_TRUE(fast.IsValid(&why)) << why;
}

// The manufacturer's formula, written out independently of the implementation.
TEST(SensorModelTest, PixelDirectionMatchesTheDocumentedFormula) {
    const SensorModel model;
    for (int py = 0; py < model.height; py += 7) {
        for (int px = 0; px < model.width; px += 13) {
            const double yaw = (px / 255.0 * 90.0 - 45.0) * kDeg;
            const double pitch = (py / 63.0 * 40.0 - 20.0) * kDeg;
            const double r = 7.25;
            const Eigen::Vector3d expected(r * std::cos(pitch) * std::cos(yaw),
                                           r * std::cos(pitch) * std::sin(yaw),
                                           -r * std::sin(pitch));
            const Eigen::Vector3d p = model.PixelToPoint(px, py, r);
            EXPECT_NEAR((p - expected).norm(), 0.0, 1e-12) << px << "," << py;
        }
    }
}

TEST(SensorModelTest, CornersLookWhereTheFieldOfViewSays) {
    const SensorModel model;
    // Column 0 looks 45 deg left (-y), the last column 45 deg right (+y).
    EXPECT_NEAR(model.YawRad(0), -45.0 * kDeg, 1e-12);
    EXPECT_NEAR(model.YawRad(255), 45.0 * kDeg, 1e-12);
    // Row 0 has pitch -20 deg, and z = -r sin(pitch) > 0: it looks down (z is down).
    EXPECT_NEAR(model.PitchRad(0), -20.0 * kDeg, 1e-12);
    EXPECT_GT(model.Direction(128, 0).z(), 0.3);
    EXPECT_LT(model.Direction(128, 63).z(), -0.3);
    EXPECT_LT(model.Direction(0, 32).y(), -0.7);
}

TEST(SensorModelTest, PointToPixelInvertsPixelToPoint) {
    const SensorModel model;
    for (double py : {0.0, 10.5, 31.0, 63.0}) {
        for (double px : {0.0, 17.25, 128.0, 255.0}) {
            double x = -1, y = -1;
            ASSERT_TRUE(model.PointToPixel(model.PixelToPoint(px, py, 3.0), &x, &y));
            EXPECT_NEAR(x, px, 1e-9);
            EXPECT_NEAR(y, py, 1e-9);
        }
    }
    double x, y;
    EXPECT_FALSE(model.PointToPixel({-1.0, 0.0, 0.0}, &x, &y));  // behind
    EXPECT_FALSE(model.PointToPixel({1.0, 2.0, 0.0}, &x, &y));   // 63 deg right
    EXPECT_FALSE(model.PointToPixel({1.0, 0.0, -0.5}, &x, &y));  // 27 deg up
    EXPECT_FALSE(model.PointToPixel({0.0, 0.0, 0.0}, &x, &y));
}

TEST(SensorModelTest, InvalidModelsSayWhy) {
    SensorModel model;
    model.width = 1;
    std::string why;
    EXPECT_FALSE(model.IsValid(&why));
    EXPECT_NE(why.find("image size"), std::string::npos);
    model = SensorModel{};
    model.fov_vertical_deg = std::nan("");
    EXPECT_FALSE(model.IsValid(&why));
    EXPECT_NE(why.find("fov_vertical_deg"), std::string::npos);
    model = SensorModel{};
    model.range_max_m = 0.1;
    EXPECT_FALSE(model.IsValid(&why));
    EXPECT_NE(why.find("range limits"), std::string::npos);
}

TEST(SensorModelTest, RangeImageToPointsDropsNoReturns) {
    const SensorModel model;
    RangeImage image(model.width, model.height);
    image.at(0, 0) = 2.0f;
    image.at(128, 32) = 10.0f;
    image.at(255, 63) = 0.0f;
    std::vector<int> pixels;
    const auto points = RangeImageToPoints(image, model, &pixels);
    ASSERT_EQ(points.size(), 2u);
    ASSERT_EQ(pixels.size(), 2u);
    EXPECT_EQ(pixels[0], 0);
    EXPECT_EQ(pixels[1], 32 * 256 + 128);
    EXPECT_NEAR((points[1].cast<double>() - model.PixelToPoint(128, 32, 10.0)).norm(), 0.0, 1e-5);
    EXPECT_NEAR(points[0].norm(), 2.0, 1e-6);
    EXPECT_EQ(image.ValidCount(), 2);
}

}  // namespace
}  // namespace sonarmap
