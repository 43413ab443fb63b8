#include "core/triangle_mesh.hpp"

#include <gtest/gtest.h>

namespace sonarmap {
namespace {

TriangleMesh UnitSquare() {
    TriangleMesh mesh;
    mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    return mesh;
}

TEST(TriangleMeshTest, AreaAndNormals) {
    const TriangleMesh mesh = UnitSquare();
    EXPECT_NEAR(mesh.SurfaceAreaM2(), 1.0, 1e-12);
    EXPECT_NEAR((mesh.TriangleNormal(0) - Eigen::Vector3f::UnitZ()).norm(), 0.0, 1e-6);
}

TEST(TriangleMeshTest, AppendOffsetsIndicesAndKeepsLabels) {
    TriangleMesh mesh;
    mesh.Append(UnitSquare(), 3);
    mesh.Append(UnitSquare(), 5);
    ASSERT_EQ(mesh.vertices.size(), 8u);
    ASSERT_EQ(mesh.triangles.size(), 4u);
    EXPECT_EQ(mesh.triangles[2], Eigen::Vector3i(4, 5, 6));
    ASSERT_EQ(mesh.triangle_labels.size(), 4u);
    EXPECT_EQ(mesh.triangle_labels[0], 3);
    EXPECT_EQ(mesh.triangle_labels[3], 5);
    std::string why;
    EXPECT_TRUE(mesh.IsValid(&why)) << why;
}

TEST(TriangleMeshTest, IsValidNamesTheProblem) {
    TriangleMesh mesh = UnitSquare();
    mesh.triangles.push_back({0, 1, 9});
    std::string why;
    EXPECT_FALSE(mesh.IsValid(&why));
    EXPECT_NE(why.find("triangle 2"), std::string::npos);
    mesh = UnitSquare();
    mesh.vertex_attributes["confidence"] = {1.0f};
    EXPECT_FALSE(mesh.IsValid(&why));
    EXPECT_NE(why.find("confidence"), std::string::npos);
    mesh = UnitSquare();
    mesh.vertices[1].x() = std::nanf("");
    EXPECT_FALSE(mesh.IsValid(&why));
    EXPECT_NE(why.find("vertex 1"), std::string::npos);
}

}  // namespace
}  // namespace sonarmap
