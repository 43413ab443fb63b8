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
        // Extremes of the fitted surface range a + bx ex + by ey over the pixels' squares
        // (|ex|, |ey| <= 1/2; volume/surface_fit.hpp): the TSDF reaches no voxel nearer than
        // surface_min_m - truncation or farther than surface_max_m + truncation. +-1e30 (none).
        float surface_min_m = 1e30f, surface_max_m = -1e30f;
        int hear_silence = 0;  // pixels whose cone window holds a silent pixel (silent_g > 0)
    };

    int width = 0, height = 0;
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();
    std::vector<float> range_m;  // > 0 echo, 0 no return, -r an echo at r rejected as a ghost
    SurfaceFit surface;
    ConeWindows cones;
    int tiles_x = 0, tiles_y = 0;
    std::vector<Tile> tiles;

    // Summary over the tiles that hold the pixels [x0, x1] x [y0, y1] (inclusive, clipped by
    // the caller), in constant time: what a loop over those tiles would give.
    Tile Summarize(int x0, int y0, int x1, int y1) const;
    // The same with the counts only (extremes left at their defaults): cheaper.
    Tile SummarizeCounts(int x0, int y0, int x1, int y1) const;
    // Pixels of [x0, x1] x [y0, y1] (inclusive) whose cone window holds a silent pixel: exact to
    // the pixel, not to the tile.
    int HearSilence(int x0, int y0, int x1, int y1) const;

    // Indexes behind Summarize() and HearSilence(), rebuilt by PrepareScan: prefix sums of the
    // tile counts (echoes, no_returns, ghosts, hear_silence) and of the pixels that hear silence,
    // and a 2-D sparse table of the tile extremes (level (a, b) holds the maxima over 2^a x 2^b
    // tiles of -min_range, max_range, -ghost_min, ghost_max, -surface_min, surface_max).
    static constexpr int kExtremes = 6;
    std::vector<int> tile_count_sums;  // 4 per entry, (tiles_x + 1) x (tiles_y + 1)
    std::vector<int> hear_sums;        // (width + 1) x (height + 1)
    std::vector<float> tile_extremes;  // kExtremes per tile per level
    int levels_x = 0, levels_y = 0;
};

// `range_m`: the scan's ranges with rejected echoes already negated. Fills `scan`, reusing its
// buffers (a few MB a scan: allocating them afresh cost more than filling them).
void PrepareScan(std::vector<float> range_m, const SensorModel& sensor,
                 const Eigen::Isometry3d& T_world_sonar, const VolumeConfig& config,
                 const BeamCone& cone, PreparedScan* scan);

}  // namespace sonarmap::volume
