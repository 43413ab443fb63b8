// OBJ and STL writers: the files read back to the same geometry; bad meshes are refused.
#include "io/mesh_writers.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <sstream>

#include "test_util.hpp"

namespace sonarmap::io {
namespace {

using testing::HasText;
using testing::ReadBytes;
using testing::TempDir;

TriangleMesh Tetrahedron() {
    TriangleMesh m;
    m.vertices = {{0, 0, 0}, {1.5f, 0, 0}, {0, 2.25f, 0}, {0, 0, 0.1f}};
    m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    return m;
}

TEST(MeshWriters, ObjReadsBackVerticesAndFaces) {
    TempDir dir;
    const TriangleMesh mesh = Tetrahedron();
    ASSERT_TRUE(WriteObjMesh(dir.File("m.obj"), mesh).ok());
    std::istringstream in(ReadBytes(dir.File("m.obj")));
    std::string line;
    std::vector<Eigen::Vector3f> v;
    std::vector<Eigen::Vector3i> f;
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string tag;
        ls >> tag;
        if (tag == "v") {
            Eigen::Vector3f p;
            ls >> p.x() >> p.y() >> p.z();
            v.push_back(p);
        } else if (tag == "f") {
            Eigen::Vector3i t;
            ls >> t.x() >> t.y() >> t.z();
            f.push_back(t - Eigen::Vector3i::Ones());
        }
    }
    ASSERT_EQ(v.size(), mesh.vertices.size());
    ASSERT_EQ(f.size(), mesh.triangles.size());
    for (size_t i = 0; i < v.size(); ++i) EXPECT_EQ(v[i], mesh.vertices[i]);  // exact
    for (size_t i = 0; i < f.size(); ++i) EXPECT_EQ(f[i], mesh.triangles[i]);
}

TEST(MeshWriters, BinaryStlHasCountNormalsAndVertices) {
    TempDir dir;
    const TriangleMesh mesh = Tetrahedron();
    ASSERT_TRUE(WriteStlMesh(dir.File("m.stl"), mesh).ok());
    const std::string bytes = ReadBytes(dir.File("m.stl"));
    ASSERT_EQ(bytes.size(), 84u + 50u * mesh.triangles.size());
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    EXPECT_EQ(count, mesh.triangles.size());
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
        float f[12];
        std::memcpy(f, bytes.data() + 84 + 50 * i, sizeof(f));
        const Eigen::Vector3f n(f[0], f[1], f[2]);
        EXPECT_NEAR((n - mesh.TriangleNormal(i)).norm(), 0.0f, 1e-6f);
        for (int c = 0; c < 3; ++c) {
            const Eigen::Vector3f p(f[3 + 3 * c], f[4 + 3 * c], f[5 + 3 * c]);
            EXPECT_EQ(p, mesh.vertices[static_cast<size_t>(mesh.triangles[i][c])]);
        }
    }
}

TEST(MeshWriters, InvalidMeshIsRefusedAndNothingIsWritten) {
    TempDir dir;
    TriangleMesh bad = Tetrahedron();
    bad.triangles.push_back({0, 1, 9});
    const Status obj = WriteObjMesh(dir.File("bad.obj"), bad);
    const Status stl = WriteStlMesh(dir.File("bad.stl"), bad);
    ASSERT_FALSE(obj.ok());
    ASSERT_FALSE(stl.ok());
    EXPECT_TRUE(HasText(obj.message(), "bad.obj"));
    EXPECT_TRUE(ReadBytes(dir.File("bad.obj")).empty());
    EXPECT_TRUE(ReadBytes(dir.File("bad.stl")).empty());
}

TEST(MeshWriters, UnwritableFolderIsAnError) {
    EXPECT_FALSE(WriteObjMesh("/nonexistent-dir/m.obj", Tetrahedron()).ok());
    EXPECT_FALSE(WriteStlMesh("/nonexistent-dir/m.stl", Tetrahedron()).ok());
}

}  // namespace
}  // namespace sonarmap::io
