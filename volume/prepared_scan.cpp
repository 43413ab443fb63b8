#include "volume/prepared_scan.hpp"

#include <algorithm>
#include <cmath>

namespace sonarmap::volume {

namespace {

constexpr float kNone = -1e30f;

int Log2(int n) { return 31 - __builtin_clz(static_cast<unsigned>(n)); }

// The extremes of one tile, all as maxima (kNone where the tile has no such pixel).
void TileExtremes(const PreparedScan::Tile& t, float* e) {
    e[0] = t.echoes > 0 ? -t.min_range_m : kNone;
    e[1] = t.echoes > 0 ? t.max_range_m : kNone;
    e[2] = t.ghosts > 0 ? -t.ghost_min_m : kNone;
    e[3] = t.ghosts > 0 ? t.ghost_max_m : kNone;
    e[4] = -t.surface_min_m;
    e[5] = t.surface_max_m;
}

void BuildIndexes(PreparedScan* scan) {
    PreparedScan& s = *scan;
    constexpr int kE = PreparedScan::kExtremes;
    const int tx = s.tiles_x, ty = s.tiles_y, n = tx * ty;
    s.tile_count_sums.assign(static_cast<size_t>(4 * (tx + 1) * (ty + 1)), 0);
    for (int y = 0; y < ty; ++y) {
        for (int x = 0; x < tx; ++x) {
            const PreparedScan::Tile& t = s.tiles[static_cast<size_t>(y * tx + x)];
            const int c[4] = {t.echoes, t.no_returns, t.ghosts, t.hear_silence};
            int* out = &s.tile_count_sums[static_cast<size_t>(4 * ((y + 1) * (tx + 1) + x + 1))];
            const int* up = out - 4 * (tx + 1);
            for (int k = 0; k < 4; ++k) out[k] = c[k] + up[k] + out[k - 4] - up[k - 4];
        }
    }
    s.levels_x = Log2(tx) + 1, s.levels_y = Log2(ty) + 1;
    s.tile_extremes.resize(static_cast<size_t>(kE * n * s.levels_x * s.levels_y));
    const auto level = [&](int a, int b) {
        return &s.tile_extremes[static_cast<size_t>(kE * n * (b * s.levels_x + a))];
    };
    for (int i = 0; i < n; ++i) TileExtremes(s.tiles[static_cast<size_t>(i)], level(0, 0) + kE * i);
    for (int b = 0; b < s.levels_y; ++b) {
        for (int a = b == 0 ? 1 : 0; a < s.levels_x; ++a) {
            // From the level one step smaller along x (b == 0) or along y.
            const float* src = b == 0 ? level(a - 1, 0) : level(a, b - 1);
            const int step = b == 0 ? (1 << (a - 1)) : (1 << (b - 1)) * tx;
            float* dst = level(a, b);
            for (int y = 0; y < ty; ++y) {
                for (int x = 0; x < tx; ++x) {
                    const int i = y * tx + x;
                    const bool inside = b == 0 ? x + (1 << (a - 1)) < tx : y + (1 << (b - 1)) < ty;
                    for (int k = 0; k < kE; ++k) {
                        const float v = src[kE * i + k];
                        dst[kE * i + k] = inside ? std::max(v, src[kE * (i + step) + k]) : v;
                    }
                }
            }
        }
    }
    const int w = s.width, h = s.height;
    s.hear_sums.assign(static_cast<size_t>((w + 1) * (h + 1)), 0);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const size_t o = static_cast<size_t>((y + 1) * (w + 1) + x + 1);
            const int hears = s.cones.silent_g[static_cast<size_t>(y * w + x)] > 0.0f ? 1 : 0;
            s.hear_sums[o] = hears + s.hear_sums[o - static_cast<size_t>(w + 1)] +
                             s.hear_sums[o - 1] - s.hear_sums[o - static_cast<size_t>(w + 2)];
        }
    }
}

}  // namespace

PreparedScan::Tile PreparedScan::SummarizeCounts(int x0, int y0, int x1, int y1) const {
    const int tx0 = x0 / kTile, tx1 = x1 / kTile, ty0 = y0 / kTile, ty1 = y1 / kTile;
    const int row = tiles_x + 1;
    const int* c11 = &tile_count_sums[static_cast<size_t>(4 * ((ty1 + 1) * row + tx1 + 1))];
    const int* c01 = &tile_count_sums[static_cast<size_t>(4 * (ty0 * row + tx1 + 1))];
    const int* c10 = &tile_count_sums[static_cast<size_t>(4 * ((ty1 + 1) * row + tx0))];
    const int* c00 = &tile_count_sums[static_cast<size_t>(4 * (ty0 * row + tx0))];
    Tile out;
    out.echoes = c11[0] - c01[0] - c10[0] + c00[0];
    out.no_returns = c11[1] - c01[1] - c10[1] + c00[1];
    out.ghosts = c11[2] - c01[2] - c10[2] + c00[2];
    out.hear_silence = c11[3] - c01[3] - c10[3] + c00[3];
    return out;
}

PreparedScan::Tile PreparedScan::Summarize(int x0, int y0, int x1, int y1) const {
    const int tx0 = x0 / kTile, tx1 = x1 / kTile, ty0 = y0 / kTile, ty1 = y1 / kTile;
    Tile out = SummarizeCounts(x0, y0, x1, y1);  // counts from the prefix sums
    // Extremes from four overlapping power-of-two rectangles of the sparse table.
    const int a = Log2(tx1 - tx0 + 1), b = Log2(ty1 - ty0 + 1);
    const int n = tiles_x * tiles_y;
    const float* lv = &tile_extremes[static_cast<size_t>(kExtremes * n * (b * levels_x + a))];
    const int xa = tx1 - (1 << a) + 1, yb = ty1 - (1 << b) + 1;
    const float* e[4] = {
        lv + kExtremes * (ty0 * tiles_x + tx0), lv + kExtremes * (ty0 * tiles_x + xa),
        lv + kExtremes * (yb * tiles_x + tx0), lv + kExtremes * (yb * tiles_x + xa)};
    float m[kExtremes];
    for (int k = 0; k < kExtremes; ++k) {
        m[k] = std::max(std::max(e[0][k], e[1][k]), std::max(e[2][k], e[3][k]));
    }
    if (out.echoes > 0) out.min_range_m = -m[0], out.max_range_m = m[1];
    if (out.ghosts > 0) out.ghost_min_m = -m[2], out.ghost_max_m = m[3];
    out.surface_min_m = -m[4], out.surface_max_m = m[5];
    return out;
}

int PreparedScan::HearSilence(int x0, int y0, int x1, int y1) const {
    const int row = width + 1;
    const auto at = [&](int x, int y) { return hear_sums[static_cast<size_t>(y * row + x)]; };
    return at(x1 + 1, y1 + 1) - at(x0, y1 + 1) - at(x1 + 1, y0) + at(x0, y0);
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
            const size_t i = static_cast<size_t>(py * s.width + px);
            const float r = s.range_m[i];
            PreparedScan::Tile& t = s.tiles[static_cast<size_t>(
                (py / PreparedScan::kTile) * s.tiles_x + px / PreparedScan::kTile)];
            if (s.cones.silent_g[i] > 0.0f) ++t.hear_silence;
            if (s.surface.range_m[i] > 0.0f) {
                const float a = s.surface.range_m[i];
                const float e =
                    0.5f * (std::abs(s.surface.slope_x[i]) + std::abs(s.surface.slope_y[i]));
                t.surface_min_m = std::min(t.surface_min_m, a - e);
                t.surface_max_m = std::max(t.surface_max_m, a + e);
            }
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
    BuildIndexes(&s);
}

}  // namespace sonarmap::volume
