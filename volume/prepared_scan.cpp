#include "volume/prepared_scan.hpp"

#include <algorithm>

namespace sonarmap::volume {

PreparedScan::Tile PreparedScan::Summarize(int x0, int y0, int x1, int y1) const {
    Tile out;
    out.min_range_m = 1e30f;
    for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty) {
        for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx) {
            const Tile& t = tiles[static_cast<size_t>(ty * tiles_x + tx)];
            out.echoes += t.echoes;
            out.no_returns += t.no_returns;
            if (t.ghosts > 0) {
                out.ghost_min_m =
                    out.ghosts == 0 ? t.ghost_min_m : std::min(out.ghost_min_m, t.ghost_min_m);
                out.ghost_max_m = std::max(out.ghost_max_m, t.ghost_max_m);
                out.ghosts += t.ghosts;
            }
            if (t.echoes > 0) {
                out.min_range_m = std::min(out.min_range_m, t.min_range_m);
                out.max_range_m = std::max(out.max_range_m, t.max_range_m);
            }
        }
    }
    if (out.echoes == 0) out.min_range_m = 0.0f;
    return out;
}

void PrepareScan(std::vector<float> range_m, const SensorModel& sensor,
                 const Eigen::Isometry3d& T_world_sonar, const VolumeConfig& config,
                 const BeamCone& cone, PreparedScan* scan) {
    PreparedScan& s = *scan;
    s.width = sensor.width;
    s.height = sensor.height;
    s.T_world_sonar = T_world_sonar;
    s.range_m = std::move(range_m);
    FitSurfaces(s.range_m, sensor, config, cone, &s.surface);
    BuildConeWindows(s.range_m, sensor, config, cone, &s.cones);
    s.tiles_x = (s.width + PreparedScan::kTile - 1) / PreparedScan::kTile;
    s.tiles_y = (s.height + PreparedScan::kTile - 1) / PreparedScan::kTile;
    s.tiles.assign(static_cast<size_t>(s.tiles_x * s.tiles_y), PreparedScan::Tile{});
    for (int py = 0; py < s.height; ++py) {
        for (int px = 0; px < s.width; ++px) {
            const float r = s.range_m[static_cast<size_t>(py * s.width + px)];
            PreparedScan::Tile& t = s.tiles[static_cast<size_t>(
                (py / PreparedScan::kTile) * s.tiles_x + px / PreparedScan::kTile)];
            if (r > 0.0f) {
                t.min_range_m = t.echoes == 0 ? r : std::min(t.min_range_m, r);
                t.max_range_m = std::max(t.max_range_m, r);
                ++t.echoes;
            } else if (r == 0.0f) {
                ++t.no_returns;
            } else {
                t.ghost_min_m = t.ghosts == 0 ? -r : std::min(t.ghost_min_m, -r);
                t.ghost_max_m = std::max(t.ghost_max_m, -r);
                ++t.ghosts;
            }
        }
    }
}

}  // namespace sonarmap::volume
