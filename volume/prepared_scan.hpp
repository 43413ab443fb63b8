// One range image made ready for integration: per-pixel echo ranges (multipath-rejected
// echoes marked), per-pixel measurement weights, and 4 x 4-pixel tile summaries that let whole
// 8^3 voxel blocks be classified (free, near a surface, hidden) without visiting voxels.
//
// Measurement weight of pixel i (Eq. 5, docs/volume.md). Let r be its range and
// grad r = (dr/dyaw, dr/dpitch) the angular range gradient from the neighbouring pixels. The
// surface is tilted by theta with tan(theta) = |grad r| / r, and the footprint spreads the echo
// over s_fp = 0.5 sqrt((bw_h dr/dyaw)^2 + (bw_v dr/dpitch)^2) metres of range. With the range
// noise s_r = a + b r and s_0 = voxel / 2,
//   w_i = cos(theta) / (1 + (s_r^2 + s_fp^2) / s_0^2)                                  (Eq. 5)
// so weights fall with range (s_r), incidence (cos theta) and footprint size (s_fp); a voxel's
// TSDF weight from pixel i is g_i * w_i (Eq. 1 for g).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "volume/beam_cone.hpp"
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
    std::vector<float> weight;   // Eq. (5), per pixel (0 where no echo)
    int tiles_x = 0, tiles_y = 0;
    std::vector<Tile> tiles;

    // Per pixel p, over the pixels whose cones can reach a direction whose nearest pixel is p
    // (+-ceil(cone half window + 0.5) pixels): nearest and farthest echo (0 when none), whether
    // one is silent, and the free-space log-odds change of Eq. (2) when every one of them says
    // "free" (angular weights at the pixel centre). Lets most voxels skip the cone loop.
    // cone_max_m includes rejected echoes (their ghost band must be visited).
    std::vector<float> cone_min_m, cone_max_m, cone_free_dl;
    std::vector<std::uint8_t> cone_silent;

    // Summary over the pixels [x0, x1] x [y0, y1] (inclusive, clipped by the caller).
    Tile Summarize(int x0, int y0, int x1, int y1) const;
};

// `range_m`: the scan's ranges with rejected echoes already negated.
PreparedScan PrepareScan(std::vector<float> range_m, const SensorModel& sensor,
                         const Eigen::Isometry3d& T_world_sonar, const VolumeConfig& config,
                         const BeamCone& cone);

}  // namespace sonarmap::volume
