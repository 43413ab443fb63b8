// The pictures of a mapped dive, what `sonarmap render` writes (and `sonarmap map` at its end):
//   render_top.png          orthographic view from above of the shaded mesh (cut away through
//                           the ceiling, render/mesh_renderer.hpp), coloured by height or
//                           confidence, with the trajectories, loop closures, start and end,
//                           a legend, a scale bar, a north arrow and a colour bar;
//   render_perspective.png  the same from above and to the side in perspective, trajectory
//                           parts hidden by the map drawn thin;
//   render_error.png        when the truth is known: position error along the dive against the
//                           distance swum.
// Without a mesh the two views show the trajectories only.
//
// The truth lives in its own world frame; it is drawn in the estimate's frame anchored at the
// first pose, and the position error is anchored the same way (engine/trajectory_metrics.hpp's
// "anchored" ATE):
//   T_est_gt = T_est(t0) T_gt(t0)^-1,   e(t) = | T_est_gt p_gt(t) - p_est(t) |              (4)
// with t0 the estimate's first stamp and p_gt interpolated at the estimate's stamps.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "core/trajectory.hpp"
#include "core/triangle_mesh.hpp"
#include "render/image.hpp"
#include "render/mesh_renderer.hpp"

namespace sonarmap::render {

// An accepted loop closure between keyframes `query` and `target` (rows of keyframes.csv).
struct DiveLoop {
    size_t query = 0;
    size_t target = 0;
    double stamp_query_s = 0.0;
    Eigen::Vector3d p_query_world = Eigen::Vector3d::Zero();  // optimised keyframe positions
    Eigen::Vector3d p_target_world = Eigen::Vector3d::Zero();
};

struct DiveInputs {
    std::optional<TriangleMesh> mesh;    // mesh.ply; none when the folder has no mesh
    Trajectory estimate;                 // trajectory.tum, else odometry.tum
    std::string estimate_name;           // "optimised" or "odometry"
    std::optional<Trajectory> odometry;  // odometry.tum too, when the estimate is optimised
    std::optional<Trajectory> truth;     // T_world_sonar in the truth's own world frame
    std::vector<DiveLoop> loops;
    std::vector<std::string> notes;  // what was missing and left out, one line each
};

// Reads a `sonarmap map` output folder: trajectory.tum (else odometry.tum, one of them needed
// with at least one pose), mesh.ply (optional), loops.csv with keyframes.csv (optional), and the
// groundtruth.tum of `truth_dataset` when not empty. Any file that is there but unreadable, a
// mesh with no triangles, or a truth dataset without ground truth is an error naming the file.
[[nodiscard]] Result<DiveInputs> LoadDive(const std::string& out_dir,
                                          const std::string& truth_dataset);

struct DiveRenderOptions {
    ColorBy color_by = ColorBy::kHeight;
    ImageSize size;
    int supersample = 2;  // rendered at this multiple of `size`, then averaged down
    // The perspective view looks along the scene's long horizontal axis turned by the offset,
    // from above at the elevation.
    double perspective_azimuth_offset_deg = 35.0;
    double perspective_elevation_deg = 35.0;

    [[nodiscard]] bool IsValid(std::string* why) const;
};

struct DiveRenderSummary {
    std::vector<std::string> files;  // written, in order
    size_t mesh_pixels_top = 0;      // pixels showing the mesh in the top view
    double max_error_m = 0.0;        // of the estimate, Eq. (4); 0 without truth
    double final_error_m = 0.0;
};

// Position error of Eq. (4) along the estimate: for each estimate pose with truth at its stamp,
// the distance swum along the truth so far (x, m), the stamp (s) and the error (m). t0 of
// Eq. (4) is the first estimate stamp the truth covers. Fewer than 2 matches is an error.
struct ErrorProfile {
    Eigen::Isometry3d T_est_gt = Eigen::Isometry3d::Identity();  // Eq. (4), at the first match
    std::vector<double> distance_m;
    std::vector<double> stamp_s;
    std::vector<double> error_m;
};
[[nodiscard]] Result<ErrorProfile> AnchoredError(const Trajectory& estimate,
                                                 const Trajectory& truth);

// Renders the pictures of `inputs` into `out_dir` (which must exist), each written atomically.
[[nodiscard]] Result<DiveRenderSummary> RenderDive(const DiveInputs& inputs,
                                                   const DiveRenderOptions& options,
                                                   const std::string& out_dir);

}  // namespace sonarmap::render
