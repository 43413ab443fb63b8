#include "volume/prepared_scan.hpp"

#include <algorithm>
#include <cmath>

namespace sonarmap::volume {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr float kEdgeM = 0.5f;  // neighbours farther apart in range than this are a depth edge

// Central (or one-sided) difference of the range along one image axis, per pixel step; 0 when
// no neighbour is usable.
float RangeStep(const std::vector<float>& r, int i, int stride, bool has_prev, bool has_next) {
    const float c = r[static_cast<size_t>(i)];
    const float p = has_prev ? r[static_cast<size_t>(i - stride)] : 0.0f;
    const float n = has_next ? r[static_cast<size_t>(i + stride)] : 0.0f;
    const bool p_ok = p > 0.0f && std::abs(p - c) < kEdgeM;
    const bool n_ok = n > 0.0f && std::abs(n - c) < kEdgeM;
    if (p_ok && n_ok) return 0.5f * (n - p);
    if (n_ok) return n - c;
    if (p_ok) return c - p;
    return 0.0f;
}

// Fills the cone_* arrays of `s` (header): min / max / any-silent filters over the window, then
// the centre-weighted free-space change.
void ConeSummaries(const VolumeConfig& config, const BeamCone& cone, PreparedScan* s) {
    const int w = s->width, h = s->height;
    const int wx = static_cast<int>(std::ceil(cone.HalfWindowPxX() + 0.5));
    const int wy = static_cast<int>(std::ceil(cone.HalfWindowPxY() + 0.5));
    const size_t n = static_cast<size_t>(w * h);
    std::vector<float> row_min(n), row_max(n);
    std::vector<std::uint8_t> row_silent(n);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            float mn = 1e30f, mx = 0.0f;
            std::uint8_t silent = 0;
            for (int q = std::max(0, x - wx); q <= std::min(w - 1, x + wx); ++q) {
                const float r = s->range_m[static_cast<size_t>(y * w + q)];
                if (r > 0.0f) mn = std::min(mn, r);
                mx = std::max(mx, std::abs(r));
                silent |= r == 0.0f;
            }
            row_min[static_cast<size_t>(y * w + x)] = mn;
            row_max[static_cast<size_t>(y * w + x)] = mx;
            row_silent[static_cast<size_t>(y * w + x)] = silent;
        }
    }
    s->cone_min_m.assign(n, 0.0f);
    s->cone_max_m.assign(n, 0.0f);
    s->cone_silent.assign(n, 0);
    s->cone_free_dl.assign(n, 0.0f);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            float mn = 1e30f, mx = 0.0f;
            std::uint8_t silent = 0;
            for (int q = std::max(0, y - wy); q <= std::min(h - 1, y + wy); ++q) {
                const size_t j = static_cast<size_t>(q * w + x);
                mn = std::min(mn, row_min[j]), mx = std::max(mx, row_max[j]);
                silent |= row_silent[j];
            }
            const size_t i = static_cast<size_t>(y * w + x);
            s->cone_min_m[i] = mn < 1e29f ? mn : 0.0f;
            s->cone_max_m[i] = mx;
            s->cone_silent[i] = silent;
            // Eq. (2) when every pixel of the cone says free, weights at the pixel centre.
            const int hx = static_cast<int>(cone.HalfWindowPxX());
            const int hy = static_cast<int>(cone.HalfWindowPxY());
            float sum_g = 0.0f, dl = 0.0f;
            for (int q = std::max(0, y - hy); q <= std::min(h - 1, y + hy); ++q) {
                for (int p = std::max(0, x - hx); p <= std::min(w - 1, x + hx); ++p) {
                    const float r = s->range_m[static_cast<size_t>(q * w + p)];
                    if (r < 0.0f) continue;
                    const float g = cone.Weight(float(p - x), float(q - y));
                    sum_g += g;
                    dl += g * static_cast<float>(r > 0.0f ? config.log_odds_miss
                                                          : config.log_odds_no_return);
                }
            }
            s->cone_free_dl[i] = sum_g > 0.0f ? dl / sum_g : 0.0f;
        }
    }
}

}  // namespace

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

PreparedScan PrepareScan(std::vector<float> range_m, const SensorModel& sensor,
                         const Eigen::Isometry3d& T_world_sonar, const VolumeConfig& config,
                         const BeamCone& cone) {
    PreparedScan s;
    s.width = sensor.width;
    s.height = sensor.height;
    s.T_world_sonar = T_world_sonar;
    s.range_m = std::move(range_m);
    s.weight.assign(s.range_m.size(), 0.0f);
    const double step_h = sensor.fov_horizontal_deg * kDegToRad / (sensor.width - 1);
    const double step_v = sensor.fov_vertical_deg * kDegToRad / (sensor.height - 1);
    const double bw_h = sensor.beam_width_horizontal_deg * kDegToRad;
    const double bw_v = sensor.beam_width_vertical_deg * kDegToRad;
    const double s0 = 0.5 * config.voxel_size_m;
    for (int py = 0; py < s.height; ++py) {
        for (int px = 0; px < s.width; ++px) {
            const int i = py * s.width + px;
            const float r = s.range_m[static_cast<size_t>(i)];
            if (!(r > 0.0f)) continue;
            // Eq. (5).
            const double dr_dyaw = RangeStep(s.range_m, i, 1, px > 0, px + 1 < s.width) / step_h;
            const double dr_dpitch =
                RangeStep(s.range_m, i, s.width, py > 0, py + 1 < s.height) / step_v;
            const double tan2 = (dr_dyaw * dr_dyaw + dr_dpitch * dr_dpitch) / (double(r) * r);
            const double cos_theta = 1.0 / std::sqrt(1.0 + tan2);
            const double s_fp2 = 0.25 * ((bw_h * dr_dyaw) * (bw_h * dr_dyaw) +
                                         (bw_v * dr_dpitch) * (bw_v * dr_dpitch));
            const double s_r = config.range_sigma_m + config.range_sigma_per_m * r;
            s.weight[static_cast<size_t>(i)] =
                static_cast<float>(cos_theta / (1.0 + (s_r * s_r + s_fp2) / (s0 * s0)));
        }
    }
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
    ConeSummaries(config, cone, &s);
    return s;
}

}  // namespace sonarmap::volume
