#include "io/ply.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "tests/io/test_util.hpp"

namespace sonarmap::io {
namespace {

using testing::HasText;
using testing::ReadBytes;
using testing::TempDir;
using testing::WriteBytes;

TriangleMesh MakeMesh() {
    TriangleMesh mesh;
    for (int i = 0; i < 40; ++i) {
        mesh.vertices.emplace_back(0.1f * i, -1.25f * i + 0.3333333f, 1e-4f * i * i);
        mesh.vertex_normals.push_back(Eigen::Vector3f(1.0f, 0.01f * i, -0.5f).normalized());
        mesh.vertex_attributes["confidence"].push_back(0.025f * i);
        mesh.vertex_attributes["weight"].push_back(1.0f / (i + 1));
    }
    for (int i = 0; i + 2 < 40; ++i) {
        mesh.triangles.emplace_back(i, i + 1, i + 2);
        mesh.triangle_labels.push_back(i % 5 - 1);
    }
    return mesh;
}

void ExpectSameMesh(const TriangleMesh& a, const TriangleMesh& b) {
    EXPECT_EQ(a.vertices, b.vertices);
    EXPECT_EQ(a.vertex_normals, b.vertex_normals);
    EXPECT_EQ(a.triangles, b.triangles);
    EXPECT_EQ(a.triangle_labels, b.triangle_labels);
    EXPECT_EQ(a.vertex_attributes, b.vertex_attributes);
}

TEST(PlyTest, MeshRoundTripBinaryAndAscii) {
    TempDir dir;
    const TriangleMesh mesh = MakeMesh();
    for (PlyEncoding encoding : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
        const std::string path = dir.File("m.ply");
        ASSERT_TRUE(WritePlyMesh(path, mesh, encoding).ok());
        Result<TriangleMesh> read = ReadPlyMesh(path);
        ASSERT_TRUE(read.ok()) << read.status().ToString();
        ExpectSameMesh(*read, mesh);
    }
}

TEST(PlyTest, MeshWithoutNormalsOrLabels) {
    TempDir dir;
    TriangleMesh mesh = MakeMesh();
    mesh.vertex_normals.clear();
    mesh.triangle_labels.clear();
    mesh.vertex_attributes.clear();
    ASSERT_TRUE(WritePlyMesh(dir.File("m.ply"), mesh).ok());
    Result<TriangleMesh> read = ReadPlyMesh(dir.File("m.ply"));
    ASSERT_TRUE(read.ok());
    ExpectSameMesh(*read, mesh);
}

TEST(PlyTest, PointCloudRoundTripBinaryAndAscii) {
    TempDir dir;
    PointCloud cloud;
    for (int i = 0; i < 100; ++i) {
        cloud.points.emplace_back(i * 0.37f, -i * 1.1f, 3.0f);
        cloud.attributes["intensity"].push_back(i * 2.5f);
    }
    for (PlyEncoding encoding : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
        ASSERT_TRUE(WritePlyPoints(dir.File("p.ply"), cloud, encoding).ok());
        Result<PointCloud> read = ReadPlyPoints(dir.File("p.ply"));
        ASSERT_TRUE(read.ok()) << read.status().ToString();
        EXPECT_EQ(read->points, cloud.points);
        EXPECT_EQ(read->attributes, cloud.attributes);
    }
}

void AppendBigEndian(std::string* out, const void* value, size_t size) {
    const auto* bytes = static_cast<const char*>(value);
    for (size_t i = 0; i < size; ++i) out->push_back(bytes[size - 1 - i]);  // host is LE
}

TEST(PlyTest, ReadsBigEndianWithDoublesAndShortIndices) {
    TempDir dir;
    std::string bytes =
        "ply\nformat binary_big_endian 1.0\ncomment made by hand\n"
        "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
        "property ushort quality\n"
        "element face 1\nproperty list uchar short vertex_indices\nend_header\n";
    const double xyz[3][3] = {{1.5, 2.5, -3.5}, {0.0, 1e3, 7.0}, {-1.0, 0.25, 0.0}};
    for (int v = 0; v < 3; ++v) {
        for (double c : xyz[v]) AppendBigEndian(&bytes, &c, 8);
        const std::uint16_t quality = static_cast<std::uint16_t>(300 + v);
        AppendBigEndian(&bytes, &quality, 2);
    }
    bytes.push_back(3);
    for (std::int16_t index : {2, 0, 1}) AppendBigEndian(&bytes, &index, 2);
    WriteBytes(dir.File("be.ply"), bytes);
    Result<TriangleMesh> mesh = ReadPlyMesh(dir.File("be.ply"));
    ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
    ASSERT_EQ(mesh->vertices.size(), 3u);
    EXPECT_EQ(mesh->vertices[1], Eigen::Vector3f(0.0f, 1000.0f, 7.0f));
    EXPECT_EQ(mesh->vertices[0], Eigen::Vector3f(1.5f, 2.5f, -3.5f));
    ASSERT_EQ(mesh->triangles.size(), 1u);
    EXPECT_EQ(mesh->triangles[0], Eigen::Vector3i(2, 0, 1));
    ASSERT_EQ(mesh->vertex_attributes.count("quality"), 1u);
    EXPECT_EQ(mesh->vertex_attributes.at("quality"), (std::vector<float>{300, 301, 302}));
}

TEST(PlyTest, PolygonsAreFanTriangulatedAndOtherElementsSkipped) {
    TempDir dir;
    const std::string path = dir.File("quad.ply");
    WriteBytes(path,
               "ply\nformat ascii 1.0\n"
               "element material 2\nproperty uchar red\nproperty list uchar float params\n"
               "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
               "element face 2\nproperty list uchar int vertex_index\nproperty int label\n"
               "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
               "end_header\n"
               "255 2 0.5 0.25\n7 0\n"
               "0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 2\n"
               "4 0 1 2 3 9\n3 1 4 2 -2\n"
               "0 1\n");
    Result<TriangleMesh> mesh = ReadPlyMesh(path);
    ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
    EXPECT_EQ(mesh->vertices.size(), 5u);
    ASSERT_EQ(mesh->triangles.size(), 3u);
    EXPECT_EQ(mesh->triangles[0], Eigen::Vector3i(0, 1, 2));
    EXPECT_EQ(mesh->triangles[1], Eigen::Vector3i(0, 2, 3));
    EXPECT_EQ(mesh->triangles[2], Eigen::Vector3i(1, 4, 2));
    EXPECT_EQ(mesh->triangle_labels, (std::vector<int>{9, 9, -2}));
    EXPECT_NEAR(mesh->SurfaceAreaM2(), 1.0 + 0.5 * std::sqrt(5.0), 1e-5);
}

TEST(PlyTest, TruncatedBinaryIsAnErrorNamingTheFile) {
    TempDir dir;
    const std::string path = dir.File("m.ply");
    ASSERT_TRUE(WritePlyMesh(path, MakeMesh()).ok());
    const std::string bytes = ReadBytes(path);
    for (size_t cut : {size_t{1}, size_t{7}, bytes.size() / 3}) {
        WriteBytes(path, bytes.substr(0, bytes.size() - cut));
        Result<TriangleMesh> mesh = ReadPlyMesh(path);
        ASSERT_FALSE(mesh.ok()) << cut;
        EXPECT_TRUE(HasText(mesh.status().message(), path));
    }
    WriteBytes(path, bytes.substr(0, 30));  // inside the header
    EXPECT_TRUE(HasText(ReadPlyMesh(path).status().message(), path + ": truncated PLY header"));
}

TEST(PlyTest, HeaderThatLiesAboutItsCountFailsFast) {
    TempDir dir;
    const std::string path = dir.File("lie.ply");
    std::string bytes =
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
        "property float x\nproperty float y\nproperty float z\nend_header\n";
    bytes += std::string(1000, '\0');
    WriteBytes(path, bytes);
    const auto start = std::chrono::steady_clock::now();
    Result<TriangleMesh> mesh = ReadPlyMesh(path);
    Result<PointCloud> cloud = ReadPlyPoints(path);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_FALSE(mesh.ok());
    ASSERT_FALSE(cloud.ok());
    EXPECT_TRUE(HasText(mesh.status().message(), path));
    EXPECT_LT(seconds, 0.5);
    // An ascii file can lie too; so can a list length.
    WriteBytes(path,
               "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\n"
               "property float y\nproperty float z\nend_header\n0 0 0\n");
    EXPECT_FALSE(ReadPlyPoints(path).ok());
    WriteBytes(path,
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uint int vertex_indices\n"
               "end_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n");
    EXPECT_TRUE(HasText(ReadPlyMesh(path).status().message(), "list length"));
}

TEST(PlyTest, BadContentIsAnError) {
    TempDir dir;
    const std::string path = dir.File("bad.ply");
    const std::string header =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    WriteBytes(path, header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    EXPECT_TRUE(HasText(ReadPlyMesh(path).status().message(), "face 0 refers to vertex 7"));
    WriteBytes(path, header + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
    EXPECT_TRUE(HasText(ReadPlyMesh(path).status().message(), "vertex 1"));
    WriteBytes(path, header + "0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n");
    EXPECT_TRUE(HasText(ReadPlyMesh(path).status().message(), path + ":11:"));
    WriteBytes(path, header + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
    EXPECT_TRUE(HasText(ReadPlyMesh(path).status().message(), "expected 3 or more"));
    WriteBytes(path, "solid stl\n");
    EXPECT_TRUE(HasText(ReadPlyMesh(path).status().message(), path + ": is not a PLY file"));
    WriteBytes(path, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
    EXPECT_TRUE(HasText(ReadPlyPoints(path).status().message(), "no scalar property 'y'"));
    EXPECT_EQ(ReadPlyMesh(dir.File("none.ply")).status().code(), ErrorCode::kNotFound);
}

TEST(PlyTest, WriterRejectsInvalidMeshes) {
    TempDir dir;
    TriangleMesh mesh = MakeMesh();
    mesh.triangles[0][1] = 1000;
    EXPECT_EQ(WritePlyMesh(dir.File("m.ply"), mesh).code(), ErrorCode::kInvalidArgument);
    mesh = MakeMesh();
    mesh.vertex_attributes["bad name"] = mesh.vertex_attributes["confidence"];
    EXPECT_FALSE(WritePlyMesh(dir.File("m.ply"), mesh).ok());
}

}  // namespace
}  // namespace sonarmap::io
