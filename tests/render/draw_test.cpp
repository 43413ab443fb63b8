// Overlays and plots: paths land on the pixels their points project to, hidden parts are
// drawn differently, plots refuse bad series.
#include "render/draw.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "render/plot.hpp"

namespace sonarmap::render {
namespace {

const Rgb kWhite{255, 255, 255};
const Rgb kRed{255, 0, 0};

// 200 x 100 pixels over [0, 10] x [0, 5] m: 5 cm a pixel.
Camera TopCamera() {
    return TopViewCamera({{0, 0, 0}, {10, 5, 0}}, 200, 100, FrameMargins{0, 0, 0, 0});
}

TEST(DrawPath, ATrajectoryProjectsToTheRightPixels) {
    Image image(200, 100, kWhite);
    // East along y = 2.475 m (the centres of image row 50), then north along x = 9.025 m
    // (column 180).
    const std::vector<Eigen::Vector3d> path = {{1, 2.475, 0}, {9.025, 2.475, 0}, {9.025, 4.5, 0}};
    const size_t inside =
        DrawPath(path, TopCamera(), nullptr, PathStyle{kRed, 1.0, true}, 1.0, &image);
    EXPECT_EQ(inside, 3u);
    // Mostly red on the path (anti-aliased, 1 px wide), untouched 3 px beside it.
    for (int u : {30, 100, 170}) {
        EXPECT_EQ(image.At(u, 50).r, 255) << u;
        EXPECT_LT(image.At(u, 50).g, 60) << u;
        EXPECT_EQ(image.At(u, 47), kWhite) << u;
        EXPECT_EQ(image.At(u, 53), kWhite) << u;
    }
    for (int v : {20, 30, 40}) {
        EXPECT_LT(image.At(180, v).g, 60) << v;
        EXPECT_EQ(image.At(177, v), kWhite) << v;
        EXPECT_EQ(image.At(183, v), kWhite) << v;
    }
    // Away from the path nothing is drawn.
    for (int u : {10, 100, 195}) EXPECT_EQ(image.At(u, 60), kWhite) << u;
    EXPECT_EQ(image.At(100, 20), kWhite);
    EXPECT_EQ(image.At(190, 20), kWhite);
}

TEST(DrawPath, PartsBehindTheSurfaceAreDrawnLighterOrNotAtAll) {
    const std::vector<Eigen::Vector3d> path = {{1, 2.475, 0}, {9, 2.475, 0}};
    // The camera is 1 m above z = 0: a surface 0.5 m down hides the path; one 3 m down not.
    std::vector<float> near(200 * 100, 0.5f), far(200 * 100, 3.0f);
    Image hidden(200, 100, kWhite), visible(200, 100, kWhite), none(200, 100, kWhite);
    DrawPath(path, TopCamera(), &near, PathStyle{kRed, 2.0, true}, 1.0, &hidden);
    DrawPath(path, TopCamera(), &far, PathStyle{kRed, 2.0, true}, 1.0, &visible);
    DrawPath(path, TopCamera(), &near, PathStyle{kRed, 2.0, false}, 1.0, &none);
    EXPECT_EQ(visible.At(100, 50), kRed);
    EXPECT_GT(hidden.At(100, 50).g, 100);  // lighter red
    EXPECT_LT(hidden.At(100, 50).g, 255);
    EXPECT_EQ(none.At(100, 50), kWhite);
}

TEST(DrawPath, PointsOutsideOrBehindAreSafe) {
    Image image(200, 100, kWhite);
    const double inf = std::numeric_limits<double>::infinity();
    const std::vector<Eigen::Vector3d> path = {{-1e9, 2.475, 0}, {1e9, 2.475, 0}, {inf, 0, 0}};
    EXPECT_EQ(DrawPath(path, TopCamera(), nullptr, PathStyle{kRed}, 1.0, &image), 0u);
    EXPECT_EQ(image.At(100, 50), kRed);  // the long segment crosses the image
    const Camera perspective = OrbitCamera({{0, 0, 0}, {10, 5, 0}}, 0, 30, 40, 200, 100, {});
    const Eigen::Vector3d behind = perspective.T_world_camera * Eigen::Vector3d(0, 0, -5);
    EXPECT_FALSE(DrawMarker(behind, perspective, Marker::kCircle, kRed, 10, 1.0, &image));
    EXPECT_TRUE(DrawMarker({5, 2.5, 0}, TopCamera(), Marker::kSquare, kRed, 10, 1.0, &image));
    EXPECT_EQ(image.At(100, 50), kRed);
}

TEST(NiceStep, PicksOneTwoOrFive) {
    EXPECT_DOUBLE_EQ(NiceStep(0.9), 1.0);
    EXPECT_DOUBLE_EQ(NiceStep(23.0), 20.0);
    EXPECT_DOUBLE_EQ(NiceStep(4.0), 5.0);
    EXPECT_DOUBLE_EQ(NiceStep(0.031), 0.02);
    EXPECT_DOUBLE_EQ(NiceStep(std::nan("")), 1.0);
}

TEST(PlotLines, DrawsTheSeriesAtTheRequestedSize) {
    PlotOptions options;
    options.size = {320, 200};
    const Result<Image> plot = PlotLines({{"error", {0, 10, 20}, {0, 1, 0.5}, kRed}},
                                         {{"loop", {10}, {0, 0, 255}}}, options);
    ASSERT_TRUE(plot.ok()) << plot.status().ToString();
    EXPECT_EQ(plot->width(), 320);
    EXPECT_EQ(plot->height(), 200);
    size_t red = 0;
    for (int v = 0; v < 200; ++v) {
        for (int u = 0; u < 320; ++u) red += plot->At(u, v) == kRed ? 1 : 0;
    }
    EXPECT_GT(red, 100u);
}

TEST(PlotLines, RejectsBadSeries) {
    PlotOptions options;
    options.size = {320, 200};
    EXPECT_FALSE(PlotLines({}, {}, options).ok());
    EXPECT_FALSE(PlotLines({{"a", {0, 1}, {0}, kRed}}, {}, options).ok());
    EXPECT_FALSE(PlotLines({{"a", {0}, {0}, kRed}}, {}, options).ok());
    const Result<Image> nan = PlotLines({{"a", {0, 1}, {0, std::nan("")}, kRed}}, {}, options);
    EXPECT_FALSE(nan.ok());
    EXPECT_NE(nan.status().message().find("not finite"), std::string::npos);
    options.size = {10, 10};
    EXPECT_FALSE(PlotLines({{"a", {0, 1}, {0, 1}, kRed}}, {}, options).ok());
}

}  // namespace
}  // namespace sonarmap::render
