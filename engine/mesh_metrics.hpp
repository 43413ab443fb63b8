// Map quality against simulated ground truth (the dataset's groundtruth_mesh.ply and labels/).
//
//   accuracy      distance of each mesh vertex to the true mesh (mean, median, 95th
//                 percentile), by Embree closest-point queries (core::Raycaster::ClosestPoint)
//   completeness  share of true surface points behind direct echoes (the first true surface
//                 along the pixel's centre ray, for pixels labelled direct) within
//                 completeness_radius_m of the mesh
//   ghost survival share of multipath echoes that lie more than ghost_min_truth_distance_m from
//                 every true surface and end up within ghost_radius_m of the mesh
// Scans and pixels are subsampled by the strides (deterministic).
#pragma once

#include <cstddef>
#include <functional>

#include "core/status.hpp"
#include "core/trajectory.hpp"
#include "core/triangle_mesh.hpp"
#include "io/dataset.hpp"

namespace sonarmap::engine {

struct MeshEvalOptions {
    int scan_stride = 4;   // every n-th scan
    int pixel_stride = 2;  // every n-th pixel in x and y
    double completeness_radius_m = 0.2;
    double ghost_min_truth_distance_m = 0.5;
    double ghost_radius_m = 0.2;
    double accuracy_cap_m = 2.0;  // vertices farther than this count as this far
    size_t scan_limit = 0;        // only the first n scans (those mapped); 0 = all
};

struct MeshEvaluation {
    size_t vertices = 0;
    double mean_distance_m = 0.0, median_distance_m = 0.0, p95_distance_m = 0.0;
    size_t direct_points = 0;
    double completeness = 0.0;  // 0..1
    size_t ghost_points = 0;
    double ghost_survival = 0.0;  // 0..1 (0 when there are no ghosts)
};

// `T_world_sonar` gives the pose of each scan (interpolated at its stamp). Fails when the dataset
// has no ground-truth mesh or labels, or a scan is outside the poses. `progress` (may be empty)
// is called on the calling thread with (scans evaluated, scans to evaluate).
[[nodiscard]] Result<MeshEvaluation> EvaluateMesh(
    const TriangleMesh& mesh, const io::Dataset& dataset, const Trajectory& T_world_sonar,
    const MeshEvalOptions& options = {},
    const std::function<void(size_t done, size_t total)>& progress = {});

}  // namespace sonarmap::engine
