// Internal to volume/: an owning handle to the grids that does not need OpenVDB's headers, so
// that only the translation units that touch voxels pay for them.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>

namespace sonarmap::volume {

struct Grids;
struct GridsDeleter {
    void operator()(Grids* grids) const;
};
using GridsPtr = std::unique_ptr<Grids, GridsDeleter>;

GridsPtr CreateGrids(double voxel_size_m, float truncation_m);

struct GridCounts {
    size_t tsdf_voxels = 0;       // observed TSDF voxels (weight > 0)
    size_t occupancy_leaves = 0;  // 8^3 blocks held voxel by voxel
    size_t occupancy_tiles = 0;   // 8^3 blocks held as one free-space value
    size_t memory_bytes = 0;      // all three trees
};
GridCounts CountGrids(const Grids& grids);

// Folds every occupancy leaf whose 512 voxels hold one value (free space carved to the clamp,
// all active) into one tile. Exact: no value changes; later updates re-densify as needed.
void PruneUniformOccupancy(Grids* grids);

// The voxel containing p_world (nearest voxel centre).
struct VoxelValues {
    float tsdf_m = 0.0f, weight = 0.0f, log_odds = 0.0f;
};
VoxelValues VoxelAt(const Grids& grids, const Eigen::Vector3d& p_world);

}  // namespace sonarmap::volume
