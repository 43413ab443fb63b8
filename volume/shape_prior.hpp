// A shape prior for raycast validation: cylinders seen from outside, completed all round.
//
// Why. A convex steel cylinder (a tank, a pipe, a container wreck) is a mirror for the seabed
// beside it. The pixels that meet its lower flank return a ghost, the seabed's virtual image
// inside the cylinder, and almost never a direct echo (docs/benchmarks.md, volume section,
// sessions 20 and 36: 90-98 % ghosts there). No view maps that flank, so raycast validation
// (multipath_filter.hpp) has no wall to test those ghosts against, and they build a surface
// inside the steel. The part of the cylinder that is mapped fixes the rest, though: a cylinder
// is closed. So the validator's map gets the whole tube of each cylinder fitted to the local
// map, and an echo that lies inside it, behind its unmapped flank, is rejected like any echo
// behind a known wall. The tube is used for validation only; the map and its mesh keep what the
// sonar saw.
//
// The fit works on oriented samples of the mesh, its triangles' centroids p with their unit
// normals n (which point into the water, the TSDF's positive side), each weighted by its area.
// Only faces the sonar can have seen are sampled: those that face one of the places it has been
// (n . (o - p) >= cos 75 deg |o - p|, within the range of the sonar). A thin wall that views
// have seen through (the steel skin that ghost rays carve behind, the seabed above carved ghost
// space) is a sheet with a second, back face; no sonar position lies in front of that one.
// - RANSAC. Two samples with normals at least 10 deg apart give the axis a = n1 x n2 / |.|. In
//   the plane normal to a, the lines p_i - t n_i meet at the axis; t1 and t2 are the radius
//   seen from either sample and must agree within the tolerance. A sample is an inlier when
//   its distance d from the axis is within the tolerance of r and its normal points away from
//   the axis, n . (radial unit) >= cos 30 deg: the water is outside. A tunnel seen from inside
//   has its normals towards the axis and never fits.
// - Refinement on the inliers, twice: the axis is the direction least along their normals (the
//   eigenvector of the smallest eigenvalue of sum n n^T); the circle is the least-squares
//   (Kasa) fit of the inliers projected on the plane normal to it.
// - Acceptance: inlier area, the arc the inliers cover about the axis (10 deg bins), their
//   length along it, the radius in range, and an rms distance of at most max_rms_m: the prior
//   asserts a clean closed shape (a tank, a pipe; meshed to about 1 cm at 0.10 m voxels), and a
//   rough rock pillar, whose surface strays by a tenth of its radius, is not completed. The
//   tube spans the inliers' extent along the axis.
// Up to max_cylinders cylinders are fitted, each on the samples the earlier ones left.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "core/sensor_model.hpp"
#include "core/triangle_mesh.hpp"

namespace sonarmap::volume {

struct CylinderFitConfig {
    double tolerance_m = 0.05;   // inlier band about the radius (half a 0.10 m voxel)
    double min_area_m2 = 2.0;    // inlier surface area for a cylinder to count
    double min_arc_deg = 90.0;   // arc covered about the axis
    double max_rms_m = 0.015;    // a clean, man-made shape: rough rock is not completed
    double min_length_m = 1.0;   // extent along the axis
    double radius_min_m = 0.15;  // a thin pile at 0.10 m voxels
    double radius_max_m = 5.0;   // wider is a curved wall, not a closed shape in view
    int max_cylinders = 4;       // per local map
    int iterations = 400;        // RANSAC draws per cylinder
    int max_samples = 20000;     // triangles sampled from the mesh (every k-th)
};

struct Cylinder {
    Eigen::Vector3d point = Eigen::Vector3d::Zero();  // on the axis, at s = 0
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit
    double radius_m = 0.0;
    double s_min_m = 0.0, s_max_m = 0.0;  // extent along the axis from `point`
    double area_m2 = 0.0;                 // inlier area
    double rms_m = 0.0;                   // inliers' rms distance from the surface
    double arc_deg = 0.0;

    // Inside the tube (within the radius and the extent).
    bool Contains(const Eigen::Vector3d& p) const;
};

// The cylinders of `mesh` seen from outside (see above) from the sonar positions `viewpoints`
// (world frame), up to `range_m` away; deterministic.
std::vector<Cylinder> FitCylinders(const TriangleMesh& mesh,
                                   const std::vector<Eigen::Vector3d>& viewpoints, double range_m,
                                   const CylinderFitConfig& config);

// The tube of `cylinder` over its extent (no caps), `segments` around, normals outward: for
// drawing a fit (the tests build their scenes with it).
TriangleMesh CylinderTube(const Cylinder& cylinder, int segments = 48);

// The cylinders known so far updated with those fitted to the latest local map: a fit that
// matches a known one (axes within 5 deg and 2 tolerances of each other, radii within one)
// widens its extent to both and takes the better supported pose; others are added. A cylinder
// whose middle lies inside a wider one is dropped.
std::vector<Cylinder> MergeCylinders(std::vector<Cylinder> known,
                                     const std::vector<Cylinder>& fitted, double tolerance_m);

// Negates (rejects, as multipath_filter.hpp does) each echo of `range_m` (W x H, metres) that
// lies inside a cylinder, more than `band_m` plus three rms within its surface and `band_m`
// within its ends, seen by a sonar
// outside it; returns how many. Nothing the sonar sees from outside a closed cylinder lies in
// it: such an echo came back over a mirrored path (and the point is in the steel).
int RejectEchoesInside(const SensorModel& sensor, const Eigen::Isometry3d& T_world_sonar,
                       const std::vector<Cylinder>& cylinders, double band_m,
                       std::vector<float>* range_m);

}  // namespace sonarmap::volume
