// pier: open water over a sloping sand seabed with three rows of wooden pilings; an ROV mows
// the lawn along and between the rows.
//
// Seabed (sand): z = -(3 + 0.158 (x + 4)) + 0.15 fbm(p / 4 m) + 0.03 sin(2 pi (x cos 0.3 +
// y sin 0.3) / 0.8 m) (depth 3 m at x = -4 to ~12.6 m at x = 57: a 9 deg slope, gentle
// undulation and sand ripples), on a 0.15 m grid over x in [-8, 65], y in [-10, 20].
// Pilings (wood): rows at y = 0, 3.5, 7, every 3.5 m from x = 2 to 51, each a cylinder of
// radius 0.15-0.2 m offset by up to 0.15 m and tilted up to 2 deg, from 0.3 m under the seabed
// to 0.5 m above the water surface (z = 0), 16 segments, 0.25 m rings, 1 cm surface noise.
// Four concrete blocks (1.2 x 1.0 x 0.6 m) sit half a block deep in the sand between rows.
// Repairs and debris, as on most working piers: the last piling of each row is steel-jacketed,
// and a steel pipe (r = 0.25 m, 12 m long) lies on the seabed beside the outer row. These few
// smooth surfaces are the pier's only multipath sources; open water has no walls to bounce on.
//
// Route: lanes along x from -2 to 55 (4 m beyond the first and last pilings) at
// y = -2, 1.75, 5.25, 9 (outside and between the rows, >= 1.3 m from any piling), joined by
// semicircular turns beyond the ends, visited 0,1,2,3,2,1,0,1,... The ROV stays 1.7-2.7 m above
// the nominal seabed; the route is cut at the requested length. Sonar tilted 20 deg down.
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

constexpr double kSlope = 0.158;  // tan(9 deg)

double NominalSeabedZ(double x) { return -(3.0 + kSlope * (x + 4.0)); }

std::vector<Vector3d> LawnMower(double length_m) {
    const double lanes[4] = {-2.0, 1.75, 5.25, 9.0};
    const double x0 = -2.0, x1 = 55.0;
    std::vector<Vector3d> points;
    const auto add = [&points](double x, double y) {
        // Height above the seabed drifts between 1.7 and 2.7 m.
        const double h = 2.2 + 0.5 * std::sin(2.0 * M_PI * (x + 0.37 * y) / 41.0);
        points.emplace_back(x, y, NominalSeabedZ(x) + h);
    };
    int lane = 0, step = 1;
    bool forward = true;
    while (PolylineLengthM(points) < length_m + 10.0) {
        const double y = lanes[lane];
        for (int i = 0; i <= 57; ++i) {
            const double f = i / 57.0;
            add(forward ? x0 + f * (x1 - x0) : x1 - f * (x1 - x0), y);
        }
        if (lane + step < 0 || lane + step > 3) step = -step;
        const double y_next = lanes[lane + step];
        // Semicircle beyond the lane end from y to y_next.
        const double xc = forward ? x1 : x0, r = 0.5 * std::abs(y_next - y);
        const double yc = 0.5 * (y + y_next);
        for (int k = 1; k < 8; ++k) {
            const double a = M_PI * k / 8.0;
            add(xc + (forward ? 1.0 : -1.0) * r * std::sin(a),
                yc - (y_next > y ? 1.0 : -1.0) * r * std::cos(a));
        }
        lane += step;
        forward = !forward;
    }
    return TruncatePolyline(SmoothPath(points, 0.1), length_m);
}

TriangleMesh PilingMesh(const Vector3d& base, const Vector3d& axis, double radius_m,
                        const ValueNoise& noise) {
    const double length = (0.5 - base.z()) / axis.z();
    const std::vector<TubeRing> rings = StraightRings(base, axis, length, 0.25);
    return Tube(rings, 16, true, [&](int r, double theta) {
        const Vector3d p = rings[r].centre + radius_m * (std::cos(theta) * rings[r].lateral +
                                                         std::sin(theta) * rings[r].up);
        return radius_m + 0.01 * noise.Sample(p / 0.2);
    });
}

}  // namespace

Result<Scene> BuildPier(double length_m, const SceneOptions& options) {
    Rng rng(StreamKey(options.seed, 0x70696572ull));                 // "pier"
    const ValueNoise noise(StreamKey(options.seed, 0x73616e64ull));  // "sand"
    const auto seabed = [&noise](double x, double y) {
        const Vector3d p(x, y, 0.0);
        return NominalSeabedZ(x) + 0.15 * noise.Fbm(p / 4.0, 4) +
               0.03 * std::sin(2.0 * M_PI * (x * std::cos(0.3) + y * std::sin(0.3)) / 0.8);
    };
    Scene scene;
    scene.water_surface_z_m = 0.0;
    const auto add = [&scene](const std::string& name, TriangleMesh mesh, int material) {
        ComputeVertexNormals(&mesh);
        scene.parts.push_back({name, std::move(mesh), material});
    };
    add("seabed", Heightfield(-8.0, 65.0, -10.0, 20.0, 0.15, seabed), kSand);

    TriangleMesh pilings, steel;
    for (const double row_y : {0.0, 3.5, 7.0}) {
        for (double x = 2.0; x <= 51.0 + 1e-9; x += 3.5) {
            const bool jacketed = x > 51.0 - 1e-9;
            const double px = x + rng.Uniform(-0.15, 0.15), py = row_y + rng.Uniform(-0.15, 0.15);
            const double tilt = rng.Uniform(0.0, 2.0) * M_PI / 180.0;
            const double azimuth = rng.Uniform(0.0, 2.0 * M_PI);
            const Vector3d axis(std::sin(tilt) * std::cos(azimuth),
                                std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
            const Vector3d base(px, py, seabed(px, py) - 0.3);
            const TriangleMesh piling = PilingMesh(base, axis, rng.Uniform(0.15, 0.2), noise);
            (jacketed ? steel : pilings).Append(piling);
        }
    }
    add("pilings", std::move(pilings), kWood);
    // The pipe: half buried, along x at y = -4.5 (1.5 m beyond the outer lane), x 20..32.
    const Vector3d pipe_base(20.0, -4.5, seabed(20.0, -4.5) + 0.1);
    const Vector3d pipe_end(32.0, -4.5, seabed(32.0, -4.5) + 0.1);
    const std::vector<TubeRing> pipe_rings = StraightRings(
        pipe_base, (pipe_end - pipe_base).normalized(), (pipe_end - pipe_base).norm(), 0.25);
    steel.Append(Tube(pipe_rings, 24, true, [](int, double) { return 0.25; }));
    add("steel", std::move(steel), kSteel);

    TriangleMesh blocks;
    const double block_xy[4][2] = {{8.7, 1.75}, {22.3, 5.25}, {33.5, 1.9}, {45.2, 5.0}};
    for (const auto& xy : block_xy) {
        const double x = xy[0] + rng.Uniform(-0.5, 0.5);
        blocks.Append(Box(Vector3d(x, xy[1], seabed(x, xy[1])), Vector3d(1.2, 1.0, 0.6),
                          rng.Uniform(0.0, M_PI), 0.2));
    }
    add("blocks", std::move(blocks), kConcrete);

    Leg leg{LawnMower(length_m), 2.0};
    MotionOptions motion;
    motion.tilt_deg = 20.0;
    SONARMAP_RETURN_IF_ERROR(AddMotion({leg}, motion, options, &scene));
    scene.description =
        "pier: sand seabed sloping 3-12 m, three rows of wooden pilings, concrete blocks; "
        "ROV lawn-mower 2 m above the seabed";
    return scene;
}

}  // namespace sonarmap::sim::scenes
