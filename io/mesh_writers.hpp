// OBJ and STL mesh exports (survey tools, CAD), and the choice of a format by the file name.
// All atomic (io/atomic_file.hpp).
//   OBJ: ascii "v x y z" lines (shortest exact float form), then "f a b c" (1-based indices);
//        vertex normals as "vn" and "f a//a b//b c//c" when the mesh has them. Attributes
//        (confidence) have no place in OBJ and are dropped: use PLY to keep them.
//   STL: binary: 80-byte header, uint32 triangle count, then per triangle the unit facet normal
//        and three vertices (12 little-endian floats) and a zero uint16 attribute count.
#pragma once

#include <string>

#include "core/status.hpp"
#include "core/triangle_mesh.hpp"

namespace sonarmap::io {

// Fails on an invalid mesh (TriangleMesh::IsValid) or a failed write, naming `path`.
[[nodiscard]] Status WriteObjMesh(const std::string& path, const TriangleMesh& mesh);
[[nodiscard]] Status WriteStlMesh(const std::string& path, const TriangleMesh& mesh);

// The writer `path`'s extension names: .ply (io/ply.hpp, binary, with the vertex attributes),
// .obj or .stl (lower case). MeshFormatProblem gives the reason another name is refused, or ""
// (so a command can refuse the name before its work); WriteMesh fails with that reason too.
std::string MeshFormatProblem(const std::string& path);
[[nodiscard]] Status WriteMesh(const std::string& path, const TriangleMesh& mesh);

}  // namespace sonarmap::io
