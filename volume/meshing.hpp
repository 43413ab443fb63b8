// Surface extraction from the TSDF: the zero crossing (OpenVDB volumeToMesh, adaptivity 0: one
// vertex per voxel cell, placed at the mean of the cell's edge crossings), gated by weight and
// occupancy, with a per-vertex confidence.
//
// A vertex in the cell whose 8 corner voxels are c_1..c_8 is kept when every corner has TSDF
// weight >= min_weight (the crossing is between observed voxels, not at the edge of the
// observed band) and, with occupancy gating, max_k L(c_k) >= min_log_odds (the occupancy grid
// agrees that something is there: ghosts that later views saw through fail this). A triangle is
// kept when its three vertices are. Confidence (Eq. 6):
//   confidence = (1 - exp(-W_min / W_c)) * sigmoid(L_max)
// with W_min the smallest corner weight, W_c = confidence_weight.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "core/triangle_mesh.hpp"

namespace sonarmap::volume {

struct MeshOptions {
    double min_weight = 0.5;     // TSDF weight every cell corner needs
    bool gate_occupancy = true;  // require occupancy support (Eq. above)
    // A cell is dropped only when the occupancy calls every corner free: below -1.0 (p < 0.27),
    // the integration's own "free" (VolumeConfig::decay_below_log_odds), i.e. seen through by
    // about two more misses than hits. Real surfaces seen at grazing incidence hover just below
    // p = 0.5 (cone hits are spread thin, neighbouring beams pass by as misses): a gate at 0
    // dropped them (300 scans, ground-truth poses: pier completeness 94.3 -> 96.2 %, cavern
    // 95.5 -> 96.1 %, same accuracy; container ghost survival 65.5 -> 66.3 %).
    double min_log_odds = -1.0;
    double confidence_weight = 10.0;  // W_c of Eq. (6)
    // Only this world box (min, max corners), e.g. around the sonar for raycast validation.
    std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> region;
};

struct Grids;

// Thread-safe for concurrent readers of `grids`; parallel in the calling TBB arena.
TriangleMesh ExtractMeshFromGrids(const Grids& grids, const MeshOptions& options);

}  // namespace sonarmap::volume
