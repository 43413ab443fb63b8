// cavern: a limestone chamber with rock pillars and an entrance tunnel; the diver enters, swims
// loops and figure eights that pass the same places again and again, and leaves.
//
// Chamber: star-shaped around the origin; along unit direction d the wall is at
//   r(d) = min(r_ellipsoid(d), r_floor(d)),  r_ellipsoid = 1 / |(dx / 16, dy / 14, dz / 6.5)|,
//   r_floor = 4.5 / (-dz) for dz < 0
// (32 x 28 m, 11 m high, a flat floor at z = -4.5), roughened by
//   r (1 + k fbm(p / 4 m)) + 0.03 noise(p / 0.35 m),  k = 8 % on walls fading to 2 % on the floor.
// Entrance: a rough elliptical tube (1.8 x 1.6 m half-axes) along +x at y = 0, z = -1.5, from a
// flared mouth at x = -32 to 0.8+ m inside the chamber wall (x = -13.5); chamber triangles inside
// 92 % of the tube section are removed to open the way.
// Pillars: four, at (+-4, +-4) +- 0.5 m, radius r0 in [0.9, 1.5] m flaring towards floor and
// ceiling as r0 (1 + 0.5 ((z - 0.7) / 6)^4), 10 % noise; from below the floor to above the roof.
//
// Route (z in [-1.5, 0.5], >= 3 m from floor and roof): entry along the tunnel axis to the hub
// H = (-Rx, 0), then pieces that each start and end at H with a pause and a turn on the spot:
//   big loop  ellipse (Rx, Rx - 1) around all pillars (Rx in [9.5, 12]: >= 1.6 m from any
//             pillar, >= 2 m from the wall), clockwise or counter-clockwise;
//   figure 8  around one pair of pillars: H -> (-6, 0) -> O -> M (between the pair) -> five
//             points on a circle of radius Rf in [2.7, 3.5] around the first pillar -> M ->
//             five points on the second, turning the other way -> O -> H.
// The piece count and a scale k in [0, 1] (Rx = 9.5 + 2.5k, Rf = 2.7 + 0.8k) fit the length.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "sim/mesh_builder.hpp"
#include "sim/noise.hpp"
#include "sim/random.hpp"
#include "sim/scenes/scenes.hpp"

namespace sonarmap::sim::scenes {
namespace {

using Eigen::Vector3d;

constexpr double kTunnelZ = -1.5;
constexpr double kFloorZ = -4.5;

double Smoothstep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

struct Pillar {
    Vector3d base;  // on the axis, at z = 0
    double radius_m;
};

std::vector<Pillar> MakePillars(std::uint64_t seed) {
    Rng rng(StreamKey(seed, 0x70696c6cull));  // "pill"
    std::vector<Pillar> pillars;
    for (const double sy : {1.0, -1.0}) {
        for (const double sx : {-1.0, 1.0}) {
            const Vector3d base(4.0 * sx + rng.Uniform(-0.5, 0.5),
                                4.0 * sy + rng.Uniform(-0.5, 0.5), 0.0);
            pillars.push_back({base, rng.Uniform(0.9, 1.5)});
        }
    }
    return pillars;  // order: top-left, top-right, bottom-left, bottom-right
}

Vector3d At(double x, double y, double z) { return {x, y, z}; }

// Figure eight around pillars p1, p2 (turning `sense` = +1 ccw around p1 first).
Leg FigureEight(const Vector3d& hub, const Pillar& p1, const Pillar& p2, double sense,
                double radius_m, double z) {
    Leg leg;
    const Vector3d mid = 0.5 * (p1.base + p2.base);
    const double zm = 0.5 * (kTunnelZ + z);
    leg.waypoints = {hub, At(-6.0, 0.0, zm), At(0.0, 0.0, z), At(mid.x(), mid.y(), z)};
    const auto circle = [&](const Pillar& p, double turn) {
        const double start = std::atan2(mid.y() - p.base.y(), mid.x() - p.base.x());
        for (int k = 1; k <= 5; ++k) {
            const double angle = start + turn * k * M_PI / 3.0;
            leg.waypoints.push_back(At(p.base.x() + radius_m * std::cos(angle),
                                       p.base.y() + radius_m * std::sin(angle), z));
        }
    };
    circle(p1, sense);
    leg.waypoints.push_back(At(mid.x(), mid.y(), z));
    circle(p2, -sense);
    leg.waypoints.push_back(At(0.0, 0.0, z));
    leg.waypoints.push_back(At(-6.0, 0.0, zm));
    leg.waypoints.push_back(hub);
    leg.stop_s_after = 3.0;
    return leg;
}

Leg BigLoop(double rx, double sense, double z_peak) {
    Leg leg;
    const int steps = 48;
    for (int k = 0; k <= steps; ++k) {
        const double theta = 2.0 * M_PI * k / steps;
        leg.waypoints.push_back(At(-rx * std::cos(theta), sense * (rx - 1.0) * std::sin(theta),
                                   kTunnelZ + (z_peak - kTunnelZ) * 0.5 * (1.0 - std::cos(theta))));
    }
    leg.stop_s_after = 3.0;
    return leg;
}

std::vector<Leg> CavernLegs(const std::vector<Pillar>& pillars, int pieces, double k) {
    const double rx = 9.5 + 2.5 * k, rf = 2.7 + 0.8 * k;
    const Vector3d hub(-rx, 0.0, kTunnelZ);
    std::vector<Leg> legs;
    Leg entry;
    for (double x = -29.0; x < -rx - 0.5; x += 2.0) entry.waypoints.push_back(At(x, 0.0, kTunnelZ));
    entry.waypoints.push_back(hub);
    entry.stop_s_after = 3.0;
    legs.push_back(entry);
    for (int i = 0; i < pieces; ++i) {
        const double z = (i / 4) % 2 == 0 ? 0.5 : -0.5;  // alternate heights per cycle
        switch (i % 4) {
            case 0:
                legs.push_back(BigLoop(rx, 1.0, z));
                break;
            case 1:
                legs.push_back(FigureEight(hub, pillars[0], pillars[1], 1.0, rf, z));
                break;
            case 2:
                legs.push_back(FigureEight(hub, pillars[2], pillars[3], -1.0, rf, -z));
                break;
            default:
                legs.push_back(BigLoop(rx, -1.0, -z));
                break;
        }
    }
    Leg exit{{hub}, 2.0};
    for (double x = -rx - 2.0; x > -29.0; x -= 2.0) exit.waypoints.push_back(At(x, 0.4, kTunnelZ));
    exit.waypoints.push_back(At(-29.0, 0.4, kTunnelZ));
    legs.push_back(exit);
    return legs;
}

TriangleMesh ChamberMesh(const ValueNoise& noise) {
    TriangleMesh mesh = RadialSurface(Vector3d::Zero(), 160, 440, true, [&](const Vector3d& d) {
        const double r_ellipsoid = 1.0 / Vector3d(d.x() / 16.0, d.y() / 14.0, d.z() / 6.5).norm();
        const double r_floor = d.z() < -1e-6 ? -kFloorZ / -d.z() : 1e9;
        const double r = std::min(r_ellipsoid, r_floor);
        const double k = 0.08 - 0.06 * Smoothstep((r_ellipsoid - r_floor) / 2.0);
        const Vector3d p = r * d;
        return r * (1.0 + k * noise.Fbm(p / 4.0, 4)) + 0.03 * noise.Sample(p / 0.35);
    });
    RemoveTriangles(&mesh, [](const Vector3d& c) {
        const double u = c.y() / 1.8, v = (c.z() - kTunnelZ) / 1.6;
        return c.x() < -8.0 && u * u + v * v < 0.92 * 0.92;
    });
    return mesh;
}

TriangleMesh TunnelMesh(const ValueNoise& noise) {
    const std::vector<TubeRing> rings =
        StraightRings(At(-32.0, 0.0, kTunnelZ), Vector3d::UnitX(), 18.5, 0.2);
    return Tube(rings, 64, false, [&](int r, double theta) {
        const double a = 1.8, b = 1.6;
        const double mouth =
            1.0 + 0.6 * std::pow(std::max(0.0, 1.0 - (rings[r].centre.x() + 32.0) / 4.0), 2);
        const double rho = mouth * a * b / std::hypot(b * std::cos(theta), a * std::sin(theta));
        const Vector3d p = rings[r].centre + rho * (std::cos(theta) * rings[r].lateral +
                                                    std::sin(theta) * rings[r].up);
        return rho * (1.0 + 0.08 * noise.Fbm(p / 2.5, 4)) + 0.03 * noise.Sample(p / 0.35);
    });
}

TriangleMesh PillarMesh(const Pillar& pillar, const ValueNoise& noise) {
    const Vector3d bottom = pillar.base + Vector3d(0.0, 0.0, kFloorZ - 1.0);
    const std::vector<TubeRing> rings = StraightRings(bottom, Vector3d::UnitZ(), 12.5, 0.2);
    return Tube(rings, 64, true, [&](int r, double theta) {
        const double z = rings[r].centre.z();
        const double rho = pillar.radius_m * (1.0 + 0.5 * std::pow((z - 0.7) / 6.0, 4));
        const Vector3d p = rings[r].centre + rho * (std::cos(theta) * rings[r].lateral +
                                                    std::sin(theta) * rings[r].up);
        return rho * (1.0 + 0.10 * noise.Fbm(p / 1.5, 4)) + 0.03 * noise.Sample(p / 0.3);
    });
}

}  // namespace

Result<Scene> BuildCavern(double length_m, const SceneOptions& options) {
    const std::vector<Pillar> pillars = MakePillars(options.seed);
    // The piece count whose length range over the scale k in [0, 1] comes closest to the
    // target, then bisect k (the length grows with k).
    int pieces = 1;
    double best = 1e18;
    for (int n = 1; n <= 40; ++n) {
        const double shortest = LegsLengthM(CavernLegs(pillars, n, 0.0));
        const double longest = LegsLengthM(CavernLegs(pillars, n, 1.0));
        const double error = std::max({shortest - length_m, length_m - longest, 0.0});
        if (error < best) best = error, pieces = n;
        if (shortest > length_m) break;
    }
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 12; ++i) {
        const double mid = 0.5 * (lo + hi);
        (LegsLengthM(CavernLegs(pillars, pieces, mid)) < length_m ? lo : hi) = mid;
    }
    const double scale = 0.5 * (lo + hi);

    const ValueNoise noise(StreamKey(options.seed, 0x636176657261ull));  // "cavera"
    Scene scene;
    scene.water_surface_z_m = 26.0;  // ~20 m of water above the roof
    const auto add = [&scene](const std::string& name, TriangleMesh mesh, int material) {
        ComputeVertexNormals(&mesh);
        scene.parts.push_back({name, std::move(mesh), material});
    };
    add("chamber", ChamberMesh(noise), kLimestone);
    add("entrance", TunnelMesh(noise), kLimestone);
    for (size_t i = 0; i < pillars.size(); ++i) {
        add("pillar_" + std::to_string(i), PillarMesh(pillars[i], noise), kRock);
    }
    MotionOptions motion;
    motion.tilt_deg = 10.0;
    SONARMAP_RETURN_IF_ERROR(
        AddMotion(CavernLegs(pillars, pieces, scale), motion, options, &scene));
    std::ostringstream text;
    text << "limestone cavern 32 x 28 x 11 m with 4 rock pillars and an entrance tunnel; " << pieces
         << " loops / figure eights from the entrance";
    scene.description = text.str();
    return scene;
}

}  // namespace sonarmap::sim::scenes
