#include "volume/surface_fit.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace sonarmap::volume {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr float kEdgeM = kDepthEdgeMPerPixel;
constexpr float kRidge = 1e-3f;  // lambda of Eq. (3a), relative to sum g_i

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

struct Plane {
    float a = 0.0f, bx = 0.0f, by = 0.0f;
    float n_eff = 1.0f;
};

// Eq. (3a) over pixel (x, y)'s cone window. In coordinates centred on the weighted mean offset
// (mx, my) and range mr, the slopes solve the 2 x 2 system
//   [Cxx + lambda, Cxy; Cxy, Cyy + lambda] [bx; by] = [Cxr; Cyr],  C.. weighted covariances,
// and a = mr - bx mx - by my.
Plane FitPlane(const std::vector<float>& range_m, int w, int h, int x, int y, int kx, int ky,
               const BeamCone& cone) {
    const float r0 = range_m[static_cast<size_t>(y * w + x)];
    float s = 0.0f, s2 = 0.0f, sx = 0.0f, sy = 0.0f, sr = 0.0f;
    float sxx = 0.0f, sxy = 0.0f, syy = 0.0f, sxr = 0.0f, syr = 0.0f;
    for (int q = std::max(0, y - ky); q <= std::min(h - 1, y + ky); ++q) {
        for (int i = std::max(0, x - kx); i <= std::min(w - 1, x + kx); ++i) {
            const int dx = i - x, dy = q - y;
            // Ranges relative to r0 keep the float sums well conditioned.
            const float r = range_m[static_cast<size_t>(q * w + i)];
            const float e = r - r0;
            if (!OnSameSurface(r, r0, dx, dy)) continue;
            const float g = cone.WindowWeight(dx, dy);
            if (g <= 0.0f) continue;
            const float fx = static_cast<float>(dx), fy = static_cast<float>(dy);
            s += g, s2 += g * g;
            sx += g * fx, sy += g * fy, sr += g * e;
            sxx += g * fx * fx, sxy += g * fx * fy, syy += g * fy * fy;
            sxr += g * fx * e, syr += g * fy * e;
        }
    }
    Plane plane;
    plane.a = r0;
    if (s <= 0.0f) return plane;
    const float mx = sx / s, my = sy / s, mr = sr / s;
    const float lambda = kRidge * s;
    const float cxx = sxx - s * mx * mx + lambda, cyy = syy - s * my * my + lambda;
    const float cxy = sxy - s * mx * my;
    const float cxr = sxr - s * mx * mr, cyr = syr - s * my * mr;
    const float det = cxx * cyy - cxy * cxy;
    plane.bx = (cyy * cxr - cxy * cyr) / det;
    plane.by = (cxx * cyr - cxy * cxr) / det;
    plane.a = r0 + mr - plane.bx * mx - plane.by * my;
    plane.n_eff = s * s / s2;
    return plane;
}

}  // namespace

void FitSurfaces(const std::vector<float>& range_m, const SensorModel& sensor,
                 const VolumeConfig& config, const BeamCone& cone, SurfaceFit* out) {
    const int w = sensor.width, h = sensor.height;
    const int kx = cone.WindowX(), ky = cone.WindowY();
    const size_t n = range_m.size();
    SurfaceFit& fit = *out;
    fit.range_m.assign(n, 0.0f);
    fit.slope_x.resize(n);
    fit.slope_y.resize(n);
    fit.weight.assign(n, 0.0f);
    const double step_h = sensor.fov_horizontal_deg * kDegToRad / (sensor.width - 1);
    const double step_v = sensor.fov_vertical_deg * kDegToRad / (sensor.height - 1);
    const double bw_h = sensor.beam_width_horizontal_deg * kDegToRad;
    const double bw_v = sensor.beam_width_vertical_deg * kDegToRad;
    const double s0 = 0.5 * config.voxel_size_m;
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
        for (int py = rows.begin(); py != rows.end(); ++py) {
            for (int px = 0; px < w; ++px) {
                const int i = py * w + px;
                const float r = range_m[static_cast<size_t>(i)];
                if (!(r > 0.0f)) continue;
                Plane plane;
                plane.a = r;
                if (cone.cones()) plane = FitPlane(range_m, w, h, px, py, kx, ky, cone);
                fit.range_m[static_cast<size_t>(i)] = plane.a;
                fit.slope_x[static_cast<size_t>(i)] = plane.bx;
                fit.slope_y[static_cast<size_t>(i)] = plane.by;
                // Eq. (5).
                const double dr_dyaw = RangeStep(range_m, i, 1, px > 0, px + 1 < w) / step_h;
                const double dr_dpitch = RangeStep(range_m, i, w, py > 0, py + 1 < h) / step_v;
                const double tan2 = (dr_dyaw * dr_dyaw + dr_dpitch * dr_dpitch) / (double(r) * r);
                const double cos_theta = 1.0 / std::sqrt(1.0 + tan2);
                const double s_fp2 = 0.25 * ((bw_h * dr_dyaw) * (bw_h * dr_dyaw) +
                                             (bw_v * dr_dpitch) * (bw_v * dr_dpitch));
                const double s_r = config.range_sigma_m + config.range_sigma_per_m * r;
                fit.weight[static_cast<size_t>(i)] = static_cast<float>(
                    cos_theta / (1.0 + (s_r * s_r + s_fp2) / (plane.n_eff * s0 * s0)));
            }
        }
    });
}

}  // namespace sonarmap::volume
