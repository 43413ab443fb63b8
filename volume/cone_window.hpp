// Internal to volume/: what the beam cones that cover each pixel's axis say about occupancy,
// gathered once per scan so that a voxel costs one look-up at its nearest pixel.
//
// A voxel whose nearest pixel is p lies on p's axis to within half a pixel. It is inside the
// cones of the pixels i = p + (dx, dy) with |dx| <= kx, |dy| <= ky, where (kx, ky) is the cone
// half window (volume/beam_cone.hpp) rounded down to whole pixels: 1 x 2 at the default span
// (3 x 5 pixels), 0 x 0 for thin rays. Pixel i weighs g_i = g(dx, dy) (Eq. 1 at whole-pixel
// offsets: the voxel's direction is quantised to its nearest pixel, which widens the footprint
// by at most half a pixel). With r_i the echo of pixel i, the voxel at distance d gets (Eq. 2)
//   dL(d) = (sum_miss g_i L_miss + sum_hit g_i L_hit + sum_silent g_i L_noret
//            + sum_ghost g_i L_ghost) / (sum over the pixels that say anything of g_i)
// per pixel of the window: echo with r_i - d > band a miss, |r_i - d| <= band a hit, r_i - d <
// -band hidden (counts in the denominator only: the voxel may be occupied), silent pixel weak
// free when d < range_max, rejected ghost at r_i counter-evidence when |r_i - d| <= band.
//
// Per pixel the window's echoes and ghosts are kept as entries (range, g); the silent pixels
// only as their summed weight. The two common cases are precomputed: before every entry
// (free_dl) and behind every entry (behind_dl: only the silent pixels speak).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/sensor_model.hpp"
#include "volume/beam_cone.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

struct ConeWindows {
    int stride = 0;                     // entries per pixel: (2 kx + 1) (2 ky + 1)
    std::vector<float> entry_range_m;   // [p * stride + k]: r > 0 an echo, -r a rejected ghost
    std::vector<float> entry_g;         // g_i of that entry
    std::vector<std::uint8_t> count;    // entries of pixel p
    std::vector<float> near_m, far_m;   // nearest / farthest |r| over p's entries (0 when none)
    std::vector<float> silent_g;        // sum of g_i over the silent pixels of p's window
    std::vector<float> free_dl;         // Eq. (2) before every entry (free-space carving)
    std::vector<float> free_silent_dl;  // the silent pixels' part of free_dl
    std::vector<float> behind_dl;       // Eq. (2) behind every entry, d < range_max (carving)
    // [p * stride + k]: 1 when that echo is on the surface p's own echo is on (the fit's
    // depth-edge test, volume/surface_fit.hpp), 0 across a depth edge or for a ghost.
    std::vector<std::uint8_t> entry_same_surface;

    // Eq. (2) at distance d on p's axis, from the entries. `carve` false (TSDF band only):
    // misses count only within the truncation band and silent pixels not at all. Returns false
    // when no pixel says anything. `silent_dl` (optional): the silent pixels' part of *dl.
    struct Params {
        float band_m, truncation_m, range_max_m;
        float l_hit, l_miss, l_noret, l_ghost;
        bool carve;
    };
    // `surface_m` (Eq. 2d): the range of the surface p's own cone saw along the voxel's
    // direction (volume/surface_fit.hpp; 1e30 for none or with Eq. 2d off). An echo of that same
    // surface beyond the voxel is no miss when the voxel lies within the band of the surface:
    // it only counts in the denominator, as a hidden voxel does. A cone that meets a surface
    // obliquely spans a long range interval, and its strongest echo can lie far beyond the point
    // where it meets the surface at the voxel. Echoes across a depth edge stay misses.
    bool DeltaLogOdds(int p, float d, const Params& params, float* dl, float* silent_dl = nullptr,
                      float surface_m = 1e30f) const {
        const size_t begin = static_cast<size_t>(p) * static_cast<size_t>(stride);
        float sum_g = 0.0f, sum = 0.0f;
        if (params.carve && d < params.range_max_m) {
            sum_g = silent_g[static_cast<size_t>(p)];
            sum = sum_g * params.l_noret;
        }
        const float silent_sum = sum;
        for (size_t k = begin; k < begin + count[static_cast<size_t>(p)]; ++k) {
            const float r = entry_range_m[k], g = entry_g[k];
            if (r < 0.0f) {  // a rejected ghost at -r
                if (std::abs(d + r) <= params.band_m) sum_g += g, sum += g * params.l_ghost;
                continue;
            }
            const float sdf = r - d;
            if (sdf > params.band_m) {
                if (params.carve || sdf <= params.truncation_m) {
                    sum_g += g;
                    // Eq. (2d): no miss within the band of the surface the voxel's cone saw.
                    if (entry_same_surface[k] == 0 || std::abs(surface_m - d) > params.band_m)
                        sum += g * params.l_miss;
                }
            } else if (sdf >= -params.band_m) {
                sum_g += g, sum += g * params.l_hit;
            } else {
                sum_g += g;  // hidden behind this echo
            }
        }
        if (sum_g <= 0.0f) return false;
        *dl = sum / sum_g;
        if (silent_dl != nullptr) *silent_dl = silent_sum / sum_g;
        return true;
    }
};

// `range_m`: W x H, > 0 echo, 0 silent, -r rejected ghost. Fills `windows`, reusing its
// buffers. Parallel over rows in the calling TBB arena.
void BuildConeWindows(const std::vector<float>& range_m, const SensorModel& sensor,
                      const VolumeConfig& config, const BeamCone& cone, ConeWindows* windows);

}  // namespace sonarmap::volume
