// Building blocks for the scene meshes: parametric grids (tube, cylinder, heightfield, radial
// closed surface, annulus) and boxes. Every builder returns a TriangleMesh whose triangles wind
// counter-clockwise seen from the side named by the builder (`inward` / `outward` / up), i.e.
// their normals face the water the sonar looks from.
//
// Winding of a grid. Vertices v(r, c) of a rows x cols grid make two triangles a cell,
//   (v(r,c), v(r+1,c), v(r,c+1))  and  (v(r+1,c), v(r+1,c+1), v(r,c+1)),
// whose normal is dP/dr x dP/dc. For a tube with rings along the tangent t and the angle
// theta around it, P = c + rho (cos(theta) l + sin(theta) u) with (l, u, t) right-handed:
//   t x (-sin(theta) l + cos(theta) u) = -(cos(theta) l + sin(theta) u),
// so the normal points at the axis (inward); `flip` reverses every triangle.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "core/triangle_mesh.hpp"

namespace sonarmap::sim {

// rows x cols grid of vertex(r, c); wrap_cols joins column cols-1 to column 0.
TriangleMesh GridMesh(int rows, int cols, bool wrap_cols, bool flip,
                      const std::function<Eigen::Vector3d(int r, int c)>& vertex);

// Closes a ring of `count` consecutive vertices starting at `first` with a fan to a new vertex
// at `centre`. `before_first_row`: the ring is row 0 of a grid (the fan continues the grid
// backwards), else the last row; `flip` as for the grid it closes.
void AddFan(TriangleMesh* mesh, int first, int count, const Eigen::Vector3d& centre,
            bool before_first_row, bool flip);

// One ring of a tube: centre and two unit axes spanning the cross-section, with
// (lateral, up, tangent) right-handed.
struct TubeRing {
    Eigen::Vector3d centre;
    Eigen::Vector3d lateral;
    Eigen::Vector3d up;
};

// Tube through `rings` with `segments` vertices a ring at
//   centre + radius(ring, theta) (cos(theta) lateral + sin(theta) up), theta = 2 pi j / segments.
// Normals face the axis unless `outward`. Ends stay open.
TriangleMesh Tube(const std::vector<TubeRing>& rings, int segments, bool outward,
                  const std::function<double(int ring, double theta)>& radius);

// Rings along a straight axis from `base` (unit `axis`), `length_m` long, spaced ~`ring_step_m`.
std::vector<TubeRing> StraightRings(const Eigen::Vector3d& base, const Eigen::Vector3d& axis,
                                    double length_m, double ring_step_m);

// Height field z = height(x, y) over [x0, x1] x [y0, y1] with grid step `step_m`; normals up.
TriangleMesh Heightfield(double x0, double x1, double y0, double y1, double step_m,
                         const std::function<double(double x, double y)>& height);

// Closed star-shaped surface around `centre`: the point at unit direction d is
// centre + radius(d) d, on a latitude/longitude grid of `rows` x `cols` with fans at the poles.
// Normals face the centre when `inward` (a chamber), else away (a boulder).
TriangleMesh RadialSurface(const Eigen::Vector3d& centre, int rows, int cols, bool inward,
                           const std::function<double(const Eigen::Vector3d& d)>& radius);

// Flat ring between an inner and an outer boundary in the plane through `centre` spanned by
// (e1, e2): points centre + rho (cos(theta) e1 + sin(theta) e2) for rho from inner(theta) to
// outer(theta) in `radial_rows` steps. inner(theta) == 0 everywhere closes it into a disc.
// Normals along e1 x e2, or against it when `flip`.
TriangleMesh Annulus(const Eigen::Vector3d& centre, const Eigen::Vector3d& e1,
                     const Eigen::Vector3d& e2, int segments, int radial_rows, bool flip,
                     const std::function<double(double theta)>& inner,
                     const std::function<double(double theta)>& outer);

// Axis-aligned box (then turned by `yaw_rad` about z) with faces subdivided to ~`step_m`;
// normals outward.
TriangleMesh Box(const Eigen::Vector3d& centre, const Eigen::Vector3d& size_m, double yaw_rad,
                 double step_m);

// Drops triangles whose centroid satisfies `drop`, then vertices no triangle uses.
void RemoveTriangles(TriangleMesh* mesh, const std::function<bool(const Eigen::Vector3d&)>& drop);

// Area-weighted vertex normals from the triangle winding.
void ComputeVertexNormals(TriangleMesh* mesh);

}  // namespace sonarmap::sim
