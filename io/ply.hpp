// PLY meshes and point clouds (the dataset's scans/NNNNNN.ply and groundtruth_mesh.ply, mesh
// exports). Readers take ascii, binary_little_endian and binary_big_endian with any scalar
// property type; writers write float vertices, and every named attribute as a float property.
#pragma once

#include <string>

#include "core/status.hpp"
#include "core/triangle_mesh.hpp"

namespace sonarmap::io {

enum class PlyEncoding { kBinaryLittleEndian, kAscii };

// Writes element vertex (x y z float; nx ny nz float when the mesh has normals; one float
// property per vertex attribute, by name) and element face ("list uchar int vertex_indices",
// plus "int label" when the mesh has triangle labels). Atomic.
[[nodiscard]] Status WritePlyMesh(const std::string& path, const TriangleMesh& mesh,
                                  PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

// Reads element vertex (x y z required; nx ny nz become normals when all three are there; every
// other scalar property becomes a vertex attribute by name) and element face
// (vertex_indices or vertex_index; polygons with more than 3 vertices are fan-triangulated;
// an optional scalar "label" becomes triangle_labels). Other elements are skipped.
[[nodiscard]] Result<TriangleMesh> ReadPlyMesh(const std::string& path);

// Writes element vertex: x y z float and one float property per attribute, by name. Atomic.
[[nodiscard]] Status WritePlyPoints(const std::string& path, const PointCloud& cloud,
                                    PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

// Reads element vertex: x y z required, every other scalar property an attribute by name.
[[nodiscard]] Result<PointCloud> ReadPlyPoints(const std::string& path);

}  // namespace sonarmap::io
