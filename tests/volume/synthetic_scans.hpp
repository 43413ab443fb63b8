// Test helpers: small meshes and thin-ray range images of them (no noise, no footprint).
#pragma once

#include <Eigen/Geometry>

#include "core/raycaster.hpp"
#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "core/triangle_mesh.hpp"

namespace sonarmap::volume::testing {

// A square in the plane x = x_m, spanning y, z in [-half_m, half_m].
TriangleMesh WallMesh(double x_m, double half_m);
// A UV sphere of `radius_m` at `centre`.
TriangleMesh SphereMesh(const Eigen::Vector3d& centre, double radius_m, int rings = 48);
// Committed raycaster over one mesh.
Raycaster MakeRaycaster(const TriangleMesh& mesh);
// The range image the sonar would see at T_world_sonar (centre ray of each pixel).
Scan RenderScan(const Raycaster& raycaster, const SensorModel& sensor,
                const Eigen::Isometry3d& T_world_sonar, int index);
// The same with the footprint smear of a real beam (sim/sonar_simulator.hpp): each pixel reports
// the range of one of 3 x 5 sub-rays over +-0.75 beam widths, the one with the largest Gaussian
// beam weight times a unit exponential fading draw (fixed seed: deterministic).
Scan RenderFootprintScan(const Raycaster& raycaster, const SensorModel& sensor,
                         const Eigen::Isometry3d& T_world_sonar, int index);
// A square in the plane through `centre` with unit normal `normal`, side 2 half_m.
TriangleMesh PlaneMesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double half_m);
// A pose at `position` looking at `target` (x forward, z down, world z up).
Eigen::Isometry3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target);

}  // namespace sonarmap::volume::testing
