// The ray-cast mesh renderer: foreground where the mesh is, background elsewhere, the depth
// buffer, back-face culling (the cut-away), Eq. (3) shading and the colour maps.
#include "render/mesh_renderer.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/render/test_meshes.hpp"

namespace sonarmap::render {
namespace {

using testing::Box;
using testing::Rectangle;

// 160 x 80 pixels over [0, 8] x [0, 4] m, 5 cm a pixel, 1 m above z = 1: a box corner point
// sets the height.
Camera TopCamera() {
    return TopViewCamera({{0, 0, 0}, {8, 4, 1}}, 160, 80, FrameMargins{0, 0, 0, 0});
}

int Near(std::uint8_t a, std::uint8_t b) { return std::abs(int(a) - int(b)); }

TEST(MeshRenderer, BoxFromAboveIsForegroundOnItsFootprintOnly) {
    // Footprint [2, 6] x [1, 3] m: pixels u in [40, 120), v in [20, 60).
    Result<MeshRenderer> renderer = MeshRenderer::Create(Box({2, 1, 0}, {6, 3, 1}, false));
    ASSERT_TRUE(renderer.ok()) << renderer.status().ToString();
    ShadeOptions options;
    const Result<MeshRender> out = renderer->Render(TopCamera(), options);
    ASSERT_TRUE(out.ok()) << out.status().ToString();
    ASSERT_EQ(out->image.width(), 160);
    ASSERT_EQ(out->image.height(), 80);
    for (int v = 0; v < 80; ++v) {
        for (int u = 0; u < 160; ++u) {
            const float depth = out->depth_m[v * 160 + u];
            const bool inside = u >= 41 && u < 119 && v >= 21 && v < 59;
            const bool outside = u < 39 || u >= 121 || v < 19 || v >= 61;
            if (inside) {
                ASSERT_NEAR(depth, 1.0f, 1e-4f) << u << "," << v;  // the top face, 1 m down
                ASSERT_NE(out->image.At(u, v), options.background) << u << "," << v;
            } else if (outside) {
                ASSERT_TRUE(std::isinf(depth)) << u << "," << v;
                ASSERT_EQ(out->image.At(u, v), options.background) << u << "," << v;
            }
        }
    }
    EXPECT_NEAR(static_cast<double>(out->hit_pixels), 80.0 * 40.0, 2.0 * (80 + 40) + 4);
}

TEST(MeshRenderer, CullingCutsAwayTheCeilingOfACave) {
    // A closed room whose faces point inwards (as the volume's meshes do): from above, the
    // ceiling is a back face; the cut-away shows the floor.
    Result<MeshRenderer> renderer = MeshRenderer::Create(Box({2, 1, 0}, {6, 3, 1}, true));
    ASSERT_TRUE(renderer.ok());
    ShadeOptions options;
    const Result<MeshRender> cut = renderer->Render(TopCamera(), options);
    options.cull_back_faces = false;
    const Result<MeshRender> solid = renderer->Render(TopCamera(), options);
    ASSERT_TRUE(cut.ok() && solid.ok());
    const int centre = 40 * 160 + 80;
    EXPECT_NEAR(cut->depth_m[centre], 2.0f, 1e-4f);    // the floor at z = 0
    EXPECT_NEAR(solid->depth_m[centre], 1.0f, 1e-4f);  // the ceiling at z = 1
}

TEST(MeshRenderer, ShadingFollowsLambert) {
    // Eq. (3) with no ambient and no headlight: shade = max(0, n.l).
    Result<MeshRenderer> renderer = MeshRenderer::Create(Rectangle(0, 8, 0, 4, 0));
    ASSERT_TRUE(renderer.ok());
    ShadeOptions options;
    options.ambient = 0.0;
    options.light_weight = 1.0;
    options.value_min = -1.0;
    options.value_max = 1.0;
    const Rgb full = ColorMap(ColorBy::kHeight, 0.5);
    for (const auto& [light, expected] : std::vector<std::pair<Eigen::Vector3d, double>>{
             {{0, 0, 1}, 1.0}, {{1, 0, 1}, std::sqrt(0.5)}, {{0, 0, -1}, 0.0}}) {
        options.light_direction_world = light;
        const Result<MeshRender> out = renderer->Render(TopCamera(), options);
        ASSERT_TRUE(out.ok());
        const Rgb c = out->image.At(80, 40);
        EXPECT_LE(Near(c.r, static_cast<std::uint8_t>(std::lround(full.r * expected))), 1);
        EXPECT_LE(Near(c.g, static_cast<std::uint8_t>(std::lround(full.g * expected))), 1);
        EXPECT_LE(Near(c.b, static_cast<std::uint8_t>(std::lround(full.b * expected))), 1);
    }
}

TEST(MeshRenderer, ColoursByHeightAndByConfidence) {
    TriangleMesh mesh = Rectangle(0, 4, 0, 4, 0.0f);
    mesh.Append(Rectangle(4, 8, 0, 4, 0.5f));
    // Confidence 0 on the west edge of each rectangle, 1 on the east edge.
    mesh.vertex_attributes["confidence"] = {0, 1, 1, 0, 0, 1, 1, 0};
    Result<MeshRenderer> renderer = MeshRenderer::Create(mesh);
    ASSERT_TRUE(renderer.ok());
    ShadeOptions options;
    options.ambient = 1.0;  // shade 1: the colour map itself
    options.value_min = 0.0;
    options.value_max = 1.0;
    Result<MeshRender> out = renderer->Render(TopCamera(), options);
    ASSERT_TRUE(out.ok());
    EXPECT_EQ(out->image.At(40, 40), ColorMap(ColorBy::kHeight, 0.0));
    EXPECT_EQ(out->image.At(120, 40), ColorMap(ColorBy::kHeight, 0.5));

    options.color_by = ColorBy::kConfidence;
    out = renderer->Render(TopCamera(), options);
    ASSERT_TRUE(out.ok());
    // Pixel 20's centre is at x = 1.025 m: confidence 0.256 by the barycentric interpolation.
    const Rgb expected = ColorMap(ColorBy::kConfidence, 1.025 / 4.0);
    const Rgb got = out->image.At(20, 40);
    EXPECT_LE(Near(got.r, expected.r) + Near(got.g, expected.g) + Near(got.b, expected.b), 3);
    EXPECT_NE(out->image.At(20, 40), out->image.At(75, 40));
    // Automatic confidence scale is [0, 1].
    options.value_min = options.value_max = std::nan("");
    out = renderer->Render(TopCamera(), options);
    ASSERT_TRUE(out.ok());
    EXPECT_EQ(out->value_min, 0.0);
    EXPECT_EQ(out->value_max, 1.0);
}

TEST(MeshRenderer, ColourMapsRunFromLowToHigh) {
    // Confidence: red for 0, green for 1; out-of-range and NaN values are clamped.
    EXPECT_GT(ColorMap(ColorBy::kConfidence, 0.0).r, ColorMap(ColorBy::kConfidence, 0.0).g);
    EXPECT_GT(ColorMap(ColorBy::kConfidence, 1.0).g, ColorMap(ColorBy::kConfidence, 1.0).r);
    EXPECT_EQ(ColorMap(ColorBy::kConfidence, -3.0), ColorMap(ColorBy::kConfidence, 0.0));
    EXPECT_EQ(ColorMap(ColorBy::kHeight, 7.0), ColorMap(ColorBy::kHeight, 1.0));
    EXPECT_EQ(ColorMap(ColorBy::kHeight, std::nan("")), ColorMap(ColorBy::kHeight, 0.0));
    // Height: turbo, blue at the bottom, red at the top.
    EXPECT_GT(ColorMap(ColorBy::kHeight, 0.0).b, ColorMap(ColorBy::kHeight, 0.0).r);
    EXPECT_GT(ColorMap(ColorBy::kHeight, 1.0).r, ColorMap(ColorBy::kHeight, 1.0).b);
}

TEST(MeshRenderer, RejectsBadMeshesCamerasAndOptions) {
    TriangleMesh nan_mesh = Rectangle(0, 1, 0, 1, 0);
    nan_mesh.vertices[2].x() = std::nanf("");
    Result<MeshRenderer> bad = MeshRenderer::Create(nan_mesh);
    EXPECT_EQ(bad.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(bad.status().message().find("finite"), std::string::npos) << bad.status().message();
    EXPECT_FALSE(MeshRenderer::Create(TriangleMesh()).ok());
    TriangleMesh bad_index = Rectangle(0, 1, 0, 1, 0);
    bad_index.triangles[1][2] = 9;
    EXPECT_FALSE(MeshRenderer::Create(bad_index).ok());

    Result<MeshRenderer> renderer = MeshRenderer::Create(Rectangle(0, 8, 0, 4, 0));
    ASSERT_TRUE(renderer.ok());
    ShadeOptions options;
    options.color_by = ColorBy::kConfidence;
    const Result<MeshRender> no_attribute = renderer->Render(TopCamera(), options);
    EXPECT_FALSE(no_attribute.ok());
    EXPECT_NE(no_attribute.status().message().find("'confidence'"), std::string::npos);

    options = ShadeOptions();
    options.value_min = 2.0;
    options.value_max = 1.0;
    EXPECT_FALSE(renderer->Render(TopCamera(), options).ok());
    Camera camera = TopCamera();
    camera.metres_per_pixel = 0.0;
    EXPECT_FALSE(renderer->Render(camera, ShadeOptions()).ok());
}

}  // namespace
}  // namespace sonarmap::render
