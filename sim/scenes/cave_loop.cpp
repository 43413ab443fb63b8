// cave_loop: a meandering limestone tunnel, swum in to an end chamber and back out.
//
// Centreline, parametrised by horizontal arc length s (m):
//   heading psi(s) = 0.5 sin(2 pi s / 70 + p1) + 0.25 sin(2 pi s / 31 + p2)    (rad)
//   z(s)           = z0 + 1.5 sin(2 pi s / 90 + p3) + 0.8 sin(2 pi s / 37 + p4)
//   (x, y)' = (cos psi, sin psi).
// |psi'| <= 0.5 (2 pi / 70) + 0.25 (2 pi / 31) = 0.095 /m: bend radius >= 10.5 m, more than the
// widest half-width (3 m), so rings never fold; |z'| <= 0.24 (slope <= 14 deg).
//
// Cross-section: an ellipse of half-width a(s) (horizontal) and half-height b(s), polar radius
//   rho_e(theta) = a b / sqrt((b cos theta)^2 + (a sin theta)^2),
// roughened at the nominal wall point p as
//   rho = rho_e (1 + 0.10 fbm(p / 2.5 m, 4 octaves)) + 0.03 noise(p / 0.35 m)
// (10 % multi-octave undulation plus ~3 cm bumps). a, b interpolate seeded knots every 12 m
// (a in [1.0, 2.2], b / a in [0.7, 1.1], b >= 0.9), then are blended into three features:
// a flared mouth (3.0 x 2.4 at s = 0), a neck (0.75 x 0.9, i.e. 1.5 m across) at 0.45 S, and an
// end chamber (3.0 x 2.4, 6 m across) over the last 14 m, closed by an ellipsoidal dome of
// 2.5 m. Rings every 0.2 m, 112 vertices a ring (<= 0.17 m around at 6 m across).
//
// Route: in along the left of the centreline at offset o(s) = clamp(0.4 (a - 0.75), 0, 0.35)
// from s0 = 5 m to the chamber (S - 4.5 m), stop and turn 180 deg, back out on the right.
// Clearance >= a 0.9 - 0.03 - o >= 0.5 a + 0.24 >= 0.61 m (worst-case noise). Start and end are
// 2 o(s0) <= 0.7 m apart. The route is ~2 (S - 9.5) m: S is solved for the requested length.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "sim/mesh_builder.hpp"
#include "sim/noise.hpp"
#include "sim/random.hpp"
#include "sim/scenes/scenes.hpp"

namespace sonarmap::sim::scenes {
namespace {

constexpr double kRingStepM = 0.2;
constexpr int kSegments = 112;
constexpr double kKnotSpacingM = 12.0;
constexpr double kDomeM = 2.5;
constexpr double kBaseZM = -22.0;  // the surface (z = 0) is ~20 m above the cave roof

double Clamp01(double x) { return std::clamp(x, 0.0, 1.0); }
double Smoothstep(double x) {
    x = Clamp01(x);
    return x * x * (3.0 - 2.0 * x);
}
double Lerp(double a, double b, double f) { return a + (b - a) * f; }

class CaveModel {
  public:
    CaveModel(double length_m, std::uint64_t seed) : length_(length_m) {
        Rng rng(StreamKey(seed, 0x63617665ull));  // "cave"
        for (double& p : phase_) p = rng.Uniform(0.0, 2.0 * M_PI);
        const int knots = static_cast<int>(std::ceil(length_m / kKnotSpacingM)) + 2;
        for (int k = 0; k < knots; ++k) {
            const double a = rng.Uniform(1.0, 2.2);
            knot_a_.push_back(a);
            knot_b_.push_back(std::clamp(a * rng.Uniform(0.7, 1.1), 0.9, 2.5));
        }
        // Integrate the heading with the midpoint rule, one sample a ring step.
        const int count = static_cast<int>(std::ceil(length_m / kRingStepM)) + 1;
        Eigen::Vector3d p(0.0, 0.0, 0.0);
        for (int i = 0; i < count; ++i) {
            const double s = i * kRingStepM;
            p.z() = kBaseZM + 1.5 * std::sin(2.0 * M_PI * s / 90.0 + phase_[2]) +
                    0.8 * std::sin(2.0 * M_PI * s / 37.0 + phase_[3]);
            centre_.push_back(p);
            const double psi = Heading(s + 0.5 * kRingStepM);
            p.x() += kRingStepM * std::cos(psi);
            p.y() += kRingStepM * std::sin(psi);
        }
    }

    double length() const { return length_; }
    double Heading(double s) const {
        return 0.5 * std::sin(2.0 * M_PI * s / 70.0 + phase_[0]) +
               0.25 * std::sin(2.0 * M_PI * s / 31.0 + phase_[1]);
    }
    Eigen::Vector3d Centre(double s) const {
        const double f = std::clamp(s / kRingStepM, 0.0, double(centre_.size() - 1));
        const size_t i = std::min(static_cast<size_t>(f), centre_.size() - 2);
        return centre_[i] + (f - i) * (centre_[i + 1] - centre_[i]);
    }
    Eigen::Vector3d Tangent(double s) const {
        return (Centre(s + 0.3) - Centre(s - 0.3)).normalized();
    }
    // Horizontal, to the left of the tangent: (lateral, up, tangent) right-handed.
    Eigen::Vector3d Lateral(double s) const {
        return Eigen::Vector3d::UnitZ().cross(Tangent(s)).normalized();
    }
    // Half-width a and half-height b of the cross-section at s (before the dome).
    Eigen::Vector2d HalfAxes(double s) const {
        const double k = std::clamp(s / kKnotSpacingM, 0.0, double(knot_a_.size() - 2));
        const size_t i = static_cast<size_t>(k);
        const double f = Smoothstep(k - i);
        double a = Lerp(knot_a_[i], knot_a_[i + 1], f);
        double b = Lerp(knot_b_[i], knot_b_[i + 1], f);
        const double mouth = 1.0 - Smoothstep(s / 10.0);
        const double neck = 1.0 - Smoothstep((std::abs(s - NeckS()) - 2.0) / 5.0);
        const double chamber = Smoothstep((s - (length_ - 14.0)) / 5.0);
        a = Lerp(Lerp(Lerp(a, 3.0, mouth), 0.75, neck), 3.0, chamber);
        b = Lerp(Lerp(Lerp(b, 2.4, mouth), 0.9, neck), 2.4, chamber);
        return {a, b};
    }
    double NeckS() const { return 0.45 * length_; }
    double TurnS() const { return length_ - 4.5; }
    double Offset(double s) const { return std::clamp(0.4 * (HalfAxes(s).x() - 0.75), 0.0, 0.35); }

  private:
    double length_;
    double phase_[4];
    std::vector<double> knot_a_, knot_b_;
    std::vector<Eigen::Vector3d> centre_;
};

std::vector<Leg> CaveLegs(const CaveModel& cave) {
    const double s0 = 5.0, s1 = cave.TurnS();
    const int steps = static_cast<int>(std::ceil(s1 - s0));
    Leg in, out;
    for (int i = 0; i <= steps; ++i) {
        const double s = s0 + (s1 - s0) * i / steps;
        in.waypoints.push_back(cave.Centre(s) + cave.Offset(s) * cave.Lateral(s));
    }
    for (int i = steps; i >= 0; --i) {
        const double s = s0 + (s1 - s0) * i / steps;
        // Cross from the left to the right side over the first 6 m out of the chamber.
        const double side = -1.0 + 2.0 * Smoothstep((s - (s1 - 6.0)) / 6.0);
        out.waypoints.push_back(cave.Centre(s) + side * cave.Offset(s) * cave.Lateral(s));
    }
    in.stop_s_after = 8.0;
    out.stop_s_after = 2.0;
    return {in, out};
}

TriangleMesh CaveMesh(const CaveModel& cave, std::uint64_t seed) {
    const ValueNoise noise(StreamKey(seed, 0x77616c6cull));  // "wall"
    const double wall_end = cave.length() - 0.1;
    const int count = static_cast<int>(std::ceil(wall_end / kRingStepM)) + 1;
    std::vector<TubeRing> rings;
    std::vector<Eigen::Vector2d> axes;
    for (int i = 0; i < count; ++i) {
        const double s = wall_end * i / (count - 1);
        const Eigen::Vector3d t = cave.Tangent(s), l = cave.Lateral(s);
        rings.push_back({cave.Centre(s), l, t.cross(l)});
        // Ellipsoidal dome over the last kDomeM: the section shrinks as sqrt(1 - u^2).
        const double u = std::max(0.0, (s - (cave.length() - kDomeM)) / kDomeM);
        axes.push_back(cave.HalfAxes(s) * std::sqrt(std::max(0.0, 1.0 - u * u)));
    }
    TriangleMesh mesh = Tube(rings, kSegments, false, [&](int r, double theta) {
        const double a = axes[r].x(), b = axes[r].y();
        const double rho = a * b / std::hypot(b * std::cos(theta), a * std::sin(theta));
        const Eigen::Vector3d p = rings[r].centre + rho * (std::cos(theta) * rings[r].lateral +
                                                           std::sin(theta) * rings[r].up);
        return rho * (1.0 + 0.10 * noise.Fbm(p / 2.5, 4)) + 0.03 * noise.Sample(p / 0.35);
    });
    AddFan(&mesh, (count - 1) * kSegments, kSegments, cave.Centre(cave.length()), false, false);
    return mesh;
}

}  // namespace

Result<Scene> BuildCaveLoop(double length_m, const SceneOptions& options) {
    // The route is ~2 (S - 9.5) m; two corrections of S absorb the 3D and offset terms.
    double tunnel_m = 0.5 * length_m + 9.5;
    for (int iteration = 0; iteration < 3; ++iteration) {
        const CaveModel trial(tunnel_m, options.seed);
        tunnel_m += 0.5 * (length_m - LegsLengthM(CaveLegs(trial)));
    }
    const CaveModel cave(tunnel_m, options.seed);
    Scene scene;
    scene.water_surface_z_m = 0.0;
    TriangleMesh wall = CaveMesh(cave, options.seed);
    ComputeVertexNormals(&wall);
    scene.parts.push_back({"tunnel", std::move(wall), kLimestone});
    MotionOptions motion;
    motion.tilt_deg = 5.0;
    SONARMAP_RETURN_IF_ERROR(AddMotion(CaveLegs(cave), motion, options, &scene));
    std::ostringstream text;
    text.precision(3);
    text << "limestone tunnel " << tunnel_m << " m long, 1.5-6 m across (neck at " << cave.NeckS()
         << " m, end chamber), swum in and back out";
    scene.description = text.str();
    return scene;
}

}  // namespace sonarmap::sim::scenes
