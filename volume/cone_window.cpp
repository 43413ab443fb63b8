#include "volume/cone_window.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "volume/surface_fit.hpp"

namespace sonarmap::volume {

void BuildConeWindows(const std::vector<float>& range_m, const SensorModel& sensor,
                      const VolumeConfig& config, const BeamCone& cone, ConeWindows* windows) {
    const int w = sensor.width, h = sensor.height;
    const int kx = cone.WindowX(), ky = cone.WindowY();
    const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
    ConeWindows& c = *windows;
    c.stride = (2 * kx + 1) * (2 * ky + 1);
    // Every per-pixel value is written below; entries beyond count[p] are never read.
    c.entry_range_m.resize(n * static_cast<size_t>(c.stride));
    c.entry_g.resize(n * static_cast<size_t>(c.stride));
    c.entry_same_surface.resize(n * static_cast<size_t>(c.stride));
    c.count.resize(n);
    c.near_m.resize(n);
    c.far_m.resize(n);
    c.silent_g.resize(n);
    c.free_dl.resize(n);
    c.free_silent_dl.resize(n);
    c.behind_dl.resize(n);
    const float l_miss = static_cast<float>(config.log_odds_miss);
    const float l_noret = static_cast<float>(config.log_odds_no_return);
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y != rows.end(); ++y) {
            for (int x = 0; x < w; ++x) {
                const size_t p = static_cast<size_t>(y * w + x);
                size_t k = p * static_cast<size_t>(c.stride);
                float near = 1e30f, far = 0.0f, echo_g = 0.0f, silent_g = 0.0f;
                const float r_p = range_m[p];
                for (int q = std::max(0, y - ky); q <= std::min(h - 1, y + ky); ++q) {
                    for (int i = std::max(0, x - kx); i <= std::min(w - 1, x + kx); ++i) {
                        const float r = range_m[static_cast<size_t>(q * w + i)];
                        const float g = cone.WindowWeight(i - x, q - y);
                        if (g <= 0.0f) continue;
                        if (r == 0.0f) {
                            silent_g += g;
                            continue;
                        }
                        c.entry_same_surface[k] = OnSameSurface(r, r_p, i - x, q - y);
                        c.entry_range_m[k] = r, c.entry_g[k] = g, ++k;
                        near = std::min(near, std::abs(r)), far = std::max(far, std::abs(r));
                        if (r > 0.0f) echo_g += g;
                    }
                }
                c.count[p] = static_cast<std::uint8_t>(k - p * static_cast<size_t>(c.stride));
                c.near_m[p] = c.count[p] > 0 ? near : 0.0f;
                c.far_m[p] = far;
                c.silent_g[p] = silent_g;
                // Before every entry every echo is a miss (ghosts say nothing there); behind every
                // entry only the silent pixels speak, diluted by the echoes that hide the voxel.
                const float before_g = echo_g + silent_g;
                c.free_dl[p] =
                    before_g > 0.0f ? (echo_g * l_miss + silent_g * l_noret) / before_g : 0.0f;
                c.free_silent_dl[p] = before_g > 0.0f ? silent_g * l_noret / before_g : 0.0f;
                c.behind_dl[p] = silent_g > 0.0f ? silent_g * l_noret / (echo_g + silent_g) : 0.0f;
            }
        }
    });
}

}  // namespace sonarmap::volume
