#include "io/mesh_writers.hpp"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <sstream>

#include "io/atomic_file.hpp"
#include "io/ply.hpp"

namespace sonarmap::io {
namespace {

Status CheckMesh(const std::string& path, const TriangleMesh& mesh) {
    std::string why;
    if (!mesh.IsValid(&why)) return InvalidArgument(path + ": invalid mesh: " + why);
    return Status::Ok();
}

void PutFloat(std::ostream& out, float v) {
    char bytes[4];
    std::memcpy(bytes, &v, 4);  // x86-64 and aarch64 are little-endian, as STL wants
    out.write(bytes, 4);
}

}  // namespace

Status WriteObjMesh(const std::string& path, const TriangleMesh& mesh) {
    SONARMAP_RETURN_IF_ERROR(CheckMesh(path, mesh));
    const bool normals = !mesh.vertex_normals.empty();
    return WriteFileAtomically(path, [&](std::ostream& out) {
        out.precision(9);  // enough digits for every float to read back exactly
        out << "# sonarmap mesh: " << mesh.vertices.size() << " vertices, " << mesh.triangles.size()
            << " triangles\n";
        for (const Eigen::Vector3f& v : mesh.vertices) {
            out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
        }
        for (const Eigen::Vector3f& n : mesh.vertex_normals) {
            out << "vn " << n.x() << ' ' << n.y() << ' ' << n.z() << '\n';
        }
        for (const Eigen::Vector3i& t : mesh.triangles) {
            out << 'f';
            for (int k = 0; k < 3; ++k) {
                out << ' ' << t[k] + 1;
                if (normals) out << "//" << t[k] + 1;
            }
            out << '\n';
        }
        return static_cast<bool>(out);
    });
}

Status WriteStlMesh(const std::string& path, const TriangleMesh& mesh) {
    SONARMAP_RETURN_IF_ERROR(CheckMesh(path, mesh));
    if (mesh.triangles.size() > UINT32_MAX) {
        return InvalidArgument(path + ": too many triangles for STL");
    }
    return WriteFileAtomically(path, [&](std::ostream& out) {
        char header[80] = {};
        std::strncpy(header, "sonarmap binary STL", sizeof(header) - 1);
        out.write(header, sizeof(header));
        const std::uint32_t count = static_cast<std::uint32_t>(mesh.triangles.size());
        char count_bytes[4];
        std::memcpy(count_bytes, &count, 4);
        out.write(count_bytes, 4);
        for (size_t i = 0; i < mesh.triangles.size(); ++i) {
            const Eigen::Vector3f n = mesh.TriangleNormal(i);
            for (int k = 0; k < 3; ++k) PutFloat(out, n[k]);
            for (int c = 0; c < 3; ++c) {
                const Eigen::Vector3f& v = mesh.vertices[static_cast<size_t>(mesh.triangles[i][c])];
                for (int k = 0; k < 3; ++k) PutFloat(out, v[k]);
            }
            out.write("\0\0", 2);
        }
        return static_cast<bool>(out);
    });
}

std::string MeshFormatProblem(const std::string& path) {
    const std::string extension = std::filesystem::path(path).extension().string();
    if (extension == ".ply" || extension == ".obj" || extension == ".stl") return "";
    return path + ": unknown mesh format (use .ply, .obj or .stl)";
}

Status WriteMesh(const std::string& path, const TriangleMesh& mesh) {
    const std::string problem = MeshFormatProblem(path);
    if (!problem.empty()) return InvalidArgument(problem);
    const std::string extension = std::filesystem::path(path).extension().string();
    if (extension == ".ply") return WritePlyMesh(path, mesh);
    if (extension == ".obj") return WriteObjMesh(path, mesh);
    return WriteStlMesh(path, mesh);
}

}  // namespace sonarmap::io
