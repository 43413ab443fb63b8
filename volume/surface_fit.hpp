// Internal to volume/: the surface each pixel's beam cone saw (Eq. 3a) and how much an
// observation of it weighs (Eq. 5); the TSDF (volume/integrator.cpp, Eq. 3) reads both.
//
// The sensor reports the range of the strongest echo in a pixel's footprint, so on an oblique
// wall r_i is the range of some point of the footprint, not of the axis: a "footprint smear" of
// up to r tan(span bw) tan(theta) along the beam. The pixels whose cones cover p's axis (the
// cone window of volume/cone_window.hpp) see overlapping footprints of the same wall and draw
// their strongest points independently (fading is independent per pixel). The cone model
// estimates the range along p's axis from all of them: the plane r(dx, dy) = a + bx dx + by dy
// fitted to the window's echoes by least squares weighted with the beam pattern g_i (Eq. 1),
//   min_{a, bx, by} sum_i g_i (r_i - a - bx dx_i - by dy_i)^2 + lambda (bx^2 + by^2)  (Eq. 3a)
// over the echoes within kEdgeM per pixel step of r_p (farther ones are another surface across
// a depth edge); the small ridge lambda keeps one-row windows at the image border solvable. A
// voxel at fractional offset (ex, ey) from p's centre reads the surface range a + bx ex + by ey:
// first-order exact on a plane, so averaging the footprint does not smear oblique walls. Thin
// rays: a = r_p, bx = by = 0 (the classic projective TSDF).
//
// Weight (Eq. 5). Let grad r = (dr/dyaw, dr/dpitch) be the angular range gradient from the
// neighbouring pixels. The surface is tilted by theta with tan(theta) = |grad r| / r, and one
// echo's footprint spreads over s_fp = 0.5 sqrt((bw_h dr/dyaw)^2 + (bw_v dr/dpitch)^2) metres of
// range. With the range noise s_r = a + b r, s_0 = voxel / 2 and n_eff = (sum g_i)^2 / sum g_i^2
// the number of independent echoes the fit averages (1 for thin rays),
//   w_p = cos(theta) / (1 + (s_r^2 + s_fp^2) / (n_eff s_0^2))                          (Eq. 5)
// so weights fall with range (s_r), incidence (cos theta) and footprint size (s_fp), and rise
// with the echoes that support the surface estimate.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "core/sensor_model.hpp"
#include "volume/beam_cone.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

// Neighbouring echoes farther apart in range than this per pixel step are across a depth edge:
// another surface, left out of the fit.
constexpr float kDepthEdgeMPerPixel = 0.5f;

// Whether the echo r at (dx, dy) pixels from an echo r0 lies on r0's surface (both > 0): the
// fit's depth-edge test, also Eq. 2d's "same surface" (volume/cone_window.hpp).
inline bool OnSameSurface(float r, float r0, int dx, int dy) {
    const int steps = std::max(std::abs(dx), std::abs(dy));
    return r > 0.0f && r0 > 0.0f && std::abs(r - r0) <= kDepthEdgeMPerPixel * steps;
}

struct SurfaceFit {
    std::vector<float> range_m;           // a of Eq. (3a); 0 where the pixel has no echo
    std::vector<float> slope_x, slope_y;  // bx, by: metres of range per pixel step
    std::vector<float> weight;            // w_p of Eq. (5); 0 where the pixel has no echo

    // The surface range along the direction at (ex, ey) pixels from pixel p's centre.
    float RangeAt(int p, float ex, float ey) const {
        const size_t i = static_cast<size_t>(p);
        return range_m[i] + slope_x[i] * ex + slope_y[i] * ey;
    }
};

// `range_m`: W x H, > 0 echo, 0 silent, -r rejected ghost (neither has a surface). Fills `fit`,
// reusing its buffers. Parallel over rows in the calling TBB arena.
void FitSurfaces(const std::vector<float>& range_m, const SensorModel& sensor,
                 const VolumeConfig& config, const BeamCone& cone, SurfaceFit* fit);

}  // namespace sonarmap::volume
