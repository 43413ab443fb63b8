#include "sim/mesh_builder.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace sonarmap::sim {

TriangleMesh GridMesh(int rows, int cols, bool wrap_cols, bool flip,
                      const std::function<Eigen::Vector3d(int r, int c)>& vertex) {
    assert(rows >= 2 && cols >= 2);
    TriangleMesh mesh;
    mesh.vertices.reserve(static_cast<size_t>(rows) * cols);
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) mesh.vertices.push_back(vertex(r, c).cast<float>());
    }
    const int cells_c = wrap_cols ? cols : cols - 1;
    mesh.triangles.reserve(static_cast<size_t>(rows - 1) * cells_c * 2);
    const auto index = [cols](int r, int c) { return r * cols + (c % cols); };
    for (int r = 0; r + 1 < rows; ++r) {
        for (int c = 0; c < cells_c; ++c) {
            Eigen::Vector3i t1(index(r, c), index(r + 1, c), index(r, c + 1));
            Eigen::Vector3i t2(index(r + 1, c), index(r + 1, c + 1), index(r, c + 1));
            if (flip) {
                std::swap(t1[1], t1[2]);
                std::swap(t2[1], t2[2]);
            }
            mesh.triangles.push_back(t1);
            mesh.triangles.push_back(t2);
        }
    }
    return mesh;
}

// A fan is the grid's degenerate row: with the centre as row -1 the surviving triangle of
// cell c is (v(0,c), v(0,c+1), centre); with the centre as row R+1 it is (v(R,c), centre,
// v(R,c+1)).
void AddFan(TriangleMesh* mesh, int first, int count, const Eigen::Vector3d& centre,
            bool before_first_row, bool flip) {
    const int apex = static_cast<int>(mesh->vertices.size());
    mesh->vertices.push_back(centre.cast<float>());
    for (int c = 0; c < count; ++c) {
        const int a = first + c, b = first + (c + 1) % count;
        Eigen::Vector3i t =
            before_first_row ? Eigen::Vector3i(a, b, apex) : Eigen::Vector3i(a, apex, b);
        if (flip) std::swap(t[1], t[2]);
        mesh->triangles.push_back(t);
    }
}

TriangleMesh Tube(const std::vector<TubeRing>& rings, int segments, bool outward,
                  const std::function<double(int ring, double theta)>& radius) {
    return GridMesh(static_cast<int>(rings.size()), segments, true, outward,
                    [&](int r, int c) -> Eigen::Vector3d {
                        const double theta = 2.0 * M_PI * c / segments;
                        const TubeRing& ring = rings[r];
                        return ring.centre + radius(r, theta) * (std::cos(theta) * ring.lateral +
                                                                 std::sin(theta) * ring.up);
                    });
}

std::vector<TubeRing> StraightRings(const Eigen::Vector3d& base, const Eigen::Vector3d& axis,
                                    double length_m, double ring_step_m) {
    // Any unit vector not parallel to the axis gives the cross-section basis.
    const Eigen::Vector3d helper =
        std::abs(axis.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d lateral = helper.cross(axis).normalized();
    const Eigen::Vector3d up = axis.cross(lateral);  // (lateral, up, axis) right-handed
    const int count = std::max(2, static_cast<int>(std::ceil(length_m / ring_step_m)) + 1);
    std::vector<TubeRing> rings;
    for (int i = 0; i < count; ++i) {
        rings.push_back({base + axis * (length_m * i / (count - 1)), lateral, up});
    }
    return rings;
}

// Rows along x, columns along y: dP/dr x dP/dc = x x y = +z, normals up.
TriangleMesh Heightfield(double x0, double x1, double y0, double y1, double step_m,
                         const std::function<double(double x, double y)>& height) {
    const int rows = std::max(2, static_cast<int>(std::ceil((x1 - x0) / step_m)) + 1);
    const int cols = std::max(2, static_cast<int>(std::ceil((y1 - y0) / step_m)) + 1);
    return GridMesh(rows, cols, false, false, [&](int r, int c) -> Eigen::Vector3d {
        const double x = x0 + (x1 - x0) * r / (rows - 1);
        const double y = y0 + (y1 - y0) * c / (cols - 1);
        return {x, y, height(x, y)};
    });
}

// Rows are polar angles phi (from +z down), columns azimuths theta. dP/dphi points south and
// dP/dtheta east, south x east = outward: `inward` flips. The poles close with fans.
TriangleMesh RadialSurface(const Eigen::Vector3d& centre, int rows, int cols, bool inward,
                           const std::function<double(const Eigen::Vector3d& d)>& radius) {
    const auto direction = [rows, cols](int r, int c) {
        const double phi = M_PI * (r + 1.0) / (rows + 1.0);
        const double theta = 2.0 * M_PI * c / cols;
        return Eigen::Vector3d(std::sin(phi) * std::cos(theta), std::sin(phi) * std::sin(theta),
                               std::cos(phi));
    };
    TriangleMesh mesh = GridMesh(rows, cols, true, inward, [&](int r, int c) -> Eigen::Vector3d {
        const Eigen::Vector3d d = direction(r, c);
        return centre + radius(d) * d;
    });
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    AddFan(&mesh, 0, cols, centre + radius(up) * up, true, inward);
    AddFan(&mesh, (rows - 1) * cols, cols, centre - radius(-up) * up, false, inward);
    return mesh;
}

// Rows run outward in rho, columns counter-clockwise in theta: radial x tangential = e1 x e2.
TriangleMesh Annulus(const Eigen::Vector3d& centre, const Eigen::Vector3d& e1,
                     const Eigen::Vector3d& e2, int segments, int radial_rows, bool flip,
                     const std::function<double(double theta)>& inner,
                     const std::function<double(double theta)>& outer) {
    const bool disc = inner(0.0) <= 0.0;
    // A disc starts one row out from the centre and closes with a fan.
    const int first_row = disc ? 1 : 0;
    TriangleMesh mesh = GridMesh(
        radial_rows + 1 - first_row, segments, true, flip, [&](int r, int c) -> Eigen::Vector3d {
            const double theta = 2.0 * M_PI * c / segments;
            const double f = double(r + first_row) / radial_rows;
            const double rho = (1.0 - f) * inner(theta) + f * outer(theta);
            return centre + rho * (std::cos(theta) * e1 + std::sin(theta) * e2);
        });
    if (disc) AddFan(&mesh, 0, segments, centre, true, flip);
    return mesh;
}

// Each face is a grid over two of the box axes (u, v) with u x v = the outward face normal.
TriangleMesh Box(const Eigen::Vector3d& centre, const Eigen::Vector3d& size_m, double yaw_rad,
                 double step_m) {
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    const Eigen::Vector3d axes[3] = {{c, s, 0.0}, {-s, c, 0.0}, {0.0, 0.0, 1.0}};
    // (normal axis, sign, u axis, v axis) with axes[u] x axes[v] = sign * axes[normal].
    const int faces[6][4] = {{0, 1, 1, 2},  {0, -1, 2, 1}, {1, 1, 2, 0},
                             {1, -1, 0, 2}, {2, 1, 0, 1},  {2, -1, 1, 0}};
    TriangleMesh box;
    for (const auto& face : faces) {
        const int n = face[0], u = face[2], v = face[3];
        const int rows = std::max(2, static_cast<int>(std::ceil(size_m[u] / step_m)) + 1);
        const int cols = std::max(2, static_cast<int>(std::ceil(size_m[v] / step_m)) + 1);
        box.Append(GridMesh(rows, cols, false, false, [&](int r, int col) -> Eigen::Vector3d {
            return centre + axes[n] * (0.5 * face[1] * size_m[n]) +
                   axes[u] * size_m[u] * (double(r) / (rows - 1) - 0.5) +
                   axes[v] * size_m[v] * (double(col) / (cols - 1) - 0.5);
        }));
    }
    return box;
}

void RemoveTriangles(TriangleMesh* mesh, const std::function<bool(const Eigen::Vector3d&)>& drop) {
    std::vector<Eigen::Vector3i> kept;
    kept.reserve(mesh->triangles.size());
    for (const Eigen::Vector3i& t : mesh->triangles) {
        const Eigen::Vector3d centroid =
            (mesh->vertices[t[0]] + mesh->vertices[t[1]] + mesh->vertices[t[2]]).cast<double>() /
            3.0;
        if (!drop(centroid)) kept.push_back(t);
    }
    std::vector<int> remap(mesh->vertices.size(), -1);
    std::vector<Eigen::Vector3f> vertices;
    for (Eigen::Vector3i& t : kept) {
        for (int k = 0; k < 3; ++k) {
            if (remap[t[k]] < 0) {
                remap[t[k]] = static_cast<int>(vertices.size());
                vertices.push_back(mesh->vertices[t[k]]);
            }
            t[k] = remap[t[k]];
        }
    }
    mesh->vertices = std::move(vertices);
    mesh->triangles = std::move(kept);
    mesh->vertex_normals.clear();
}

void ComputeVertexNormals(TriangleMesh* mesh) {
    std::vector<Eigen::Vector3f> normals(mesh->vertices.size(), Eigen::Vector3f::Zero());
    for (const Eigen::Vector3i& t : mesh->triangles) {
        // The cross product's length is twice the area: summing it weights by area.
        const Eigen::Vector3f n = (mesh->vertices[t[1]] - mesh->vertices[t[0]])
                                      .cross(mesh->vertices[t[2]] - mesh->vertices[t[0]]);
        for (int k = 0; k < 3; ++k) normals[t[k]] += n;
    }
    for (Eigen::Vector3f& n : normals) {
        const float length = n.norm();
        n = length > 0.0f ? Eigen::Vector3f(n / length) : Eigen::Vector3f::UnitZ();
    }
    mesh->vertex_normals = std::move(normals);
}

}  // namespace sonarmap::sim
