// Internal to volume/: the two co-registered OpenVDB grids of a map. Only volume/*.cpp include
// this header (OpenVDB headers are slow to compile and stay out of public headers).
#pragma once

#include <openvdb/openvdb.h>

namespace sonarmap::volume {

// One transform (voxel centres at integer index coordinates times the voxel size) for all:
//   tsdf       signed distance along the beam, metres, +truncation in front (background)
//   weight     TSDF weight (0 = never observed, background)
//   occupancy  log-odds of occupancy (0 = unknown, background); free space may be 8^3 tiles
struct Grids {
    openvdb::FloatGrid::Ptr tsdf;
    openvdb::FloatGrid::Ptr weight;
    openvdb::FloatGrid::Ptr occupancy;

    static Grids Create(double voxel_size_m, float truncation_m);
    Grids DeepCopy() const;
};

// openvdb::initialize() once per process (thread-safe).
void InitializeOpenVdb();

}  // namespace sonarmap::volume
