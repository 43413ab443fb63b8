// Small meshes of the render tests.
#pragma once

#include "core/triangle_mesh.hpp"

namespace sonarmap::render::testing {

// The box [lo, hi], 12 triangles; normals out of the box, or into it when `inward` (a cave's
// mesh faces the free space inside it).
inline TriangleMesh Box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, bool inward) {
    TriangleMesh mesh;
    for (int i = 0; i < 8; ++i) {
        mesh.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                                   i & 4 ? hi.z() : lo.z());
    }
    // Counter-clockwise seen from outside.
    const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) {
        if (inward) {
            mesh.triangles.emplace_back(f[0], f[2], f[1]);
            mesh.triangles.emplace_back(f[0], f[3], f[2]);
        } else {
            mesh.triangles.emplace_back(f[0], f[1], f[2]);
            mesh.triangles.emplace_back(f[0], f[2], f[3]);
        }
    }
    return mesh;
}

// The rectangle [x0, x1] x [y0, y1] at height z, normal +z.
inline TriangleMesh Rectangle(float x0, float x1, float y0, float y1, float z) {
    TriangleMesh mesh;
    mesh.vertices = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    return mesh;
}

}  // namespace sonarmap::render::testing
