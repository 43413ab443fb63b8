// One range image made ready for integration: per-pixel echo ranges (multipath-rejected echoes
// marked), the surface each pixel's cone saw with its weight (volume/surface_fit.hpp, Eqs. 3a
// and 5), what the cones covering each pixel's axis say about occupancy
// (volume/cone_window.hpp, Eq. 2), and 4 x 4-pixel tile summaries that let whole 8^3 voxel
// blocks be classified (free, near a surface, hidden) without visiting voxels.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/sensor_model.hpp"
#include "volume/beam_cone.hpp"
#include "volume/cone_window.hpp"
#include "volume/surface_fit.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

struct PreparedScan {
    static constexpr int kTile = 4;  // tile side, pixels

    struct Tile {
        float min_range_m = 0.0f, max_range_m = 0.0f;  // over echoes (0 when none)
        int echoes = 0, no_returns = 0;
        float ghost_min_m = 0.0f, ghost_max_m = 0.0f;  // over rejected echoes (0 when none)
        int ghosts = 0;
    };

    int width = 0, height = 0;
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();
    std::vector<float> range_m;  // > 0 echo, 0 no return, -r an echo at r rejected as a ghost
    SurfaceFit surface;
    ConeWindows cones;
    int tiles_x = 0, tiles_y = 0;
    std::vector<Tile> tiles;

    // Summary over the pixels [x0, x1] x [y0, y1] (inclusive, clipped by the caller).
    Tile Summarize(int x0, int y0, int x1, int y1) const;
};

// `range_m`: the scan's ranges with rejected echoes already negated. Fills `scan`, reusing its
// buffers (a few MB a scan: allocating them afresh cost more than filling them).
void PrepareScan(std::vector<float> range_m, const SensorModel& sensor,
                 const Eigen::Isometry3d& T_world_sonar, const VolumeConfig& config,
                 const BeamCone& cone, PreparedScan* scan);

}  // namespace sonarmap::volume
