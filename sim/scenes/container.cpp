// container: a steel cylinder (a tank or a container wreck) lying on a sand seabed, with a
// door in one end cap; an ROV circles it, enters through the door on the axis, backs out and
// circles again. Many smooth steel faces in view: strong multipath.
//
// Shell: a double skin, outer radius 1.25 m and inner 1.22 m (3 cm steel plate), from
// x = -3 to 3 (6 m long, axis along x at z = -10.72, resting on the seabed at z = -12). Both
// skins are closed cylinders with flat end caps (outer caps at x = +-3, inner at +-2.97); the
// +x caps have a door, a superellipse |y / 0.7|^4 + |z / 0.9|^4 = 1 (a 1.4 x 1.8 m rounded
// rectangle) centred on the axis, whose edge is closed by a 3 cm rim. Normals face the water:
// outward on the outer skin, inward on the inner skin, into the opening on the rim. The door
// boundary in polar form: rho(theta) = (|cos theta / 0.7|^4 + |sin theta / 0.9|^4)^(-1/4).
// Seabed (sand): z = -12 + 0.04 fbm(p / 3 m) on a 0.15 m grid over 30 x 30 m.
//
// Route (depth 10 m, sonar tilted 20 deg down): an ellipse of semi-axes 7 x 5 m around the
// container (>= 3 m from the hull) counter-clockwise with the nose turned 70 deg towards the
// container (the ROV crabs, keeping the steel in its 90 deg view); stop at (7, 0), turn to face
// -x; descend to the axis and drive in through the door to x = 0.5 (2.5 m inside; >= 0.7 m from
// the door edge, >= 1.2 m from the inner skin); pause; back out to (7, 0) facing the door
// (reverse leg); turn and circle clockwise, nose 70 deg to the right, for the rest of the
// requested length.
#include <algorithm>
#include <cmath>

#include "sim/mesh_builder.hpp"
#include "sim/noise.hpp"
#include "sim/random.hpp"
#include "sim/scenes/scenes.hpp"

namespace sonarmap::sim::scenes {
namespace {

using Eigen::Vector3d;

constexpr double kAxisZ = -10.72;
constexpr double kOuterR = 1.25, kInnerR = 1.22, kHalfLength = 3.0, kPlate = 0.03;
constexpr double kCircleZ = -10.0;
constexpr int kSegments = 64;

double DoorRho(double theta) {
    return std::pow(std::pow(std::abs(std::cos(theta) / 0.7), 4.0) +
                        std::pow(std::abs(std::sin(theta) / 0.9), 4.0),
                    -0.25);
}

// One skin: a cylinder with its two caps, the +x cap with the door. Axis along +x: rings
// (lateral, up) = (y, z), the cap plane spanned by (y, z) with y x z = +x.
TriangleMesh Skin(double radius, double half_length, bool outward) {
    const std::vector<TubeRing> rings = StraightRings(Vector3d(-half_length, 0.0, kAxisZ),
                                                      Vector3d::UnitX(), 2.0 * half_length, 0.15);
    TriangleMesh skin = Tube(rings, kSegments, outward, [radius](int, double) { return radius; });
    const auto outer = [radius](double) { return radius; };
    const Vector3d e1 = Vector3d::UnitY(), e2 = Vector3d::UnitZ();
    // Outer skin: the +x cap faces +x, the -x cap faces -x; the inner skin the other way.
    skin.Append(Annulus(Vector3d(half_length, 0.0, kAxisZ), e1, e2, kSegments, 6, !outward, DoorRho,
                        outer));
    skin.Append(Annulus(
        Vector3d(-half_length, 0.0, kAxisZ), e1, e2, kSegments, 10, outward,
        [](double) { return 0.0; }, outer));
    return skin;
}

Leg Ellipse(double start_angle, double turns, double sense, double offset_deg) {
    Leg leg;
    const int steps = std::max(8, static_cast<int>(std::ceil(turns * 72)));
    for (int k = 0; k <= steps; ++k) {
        const double a = start_angle + sense * 2.0 * M_PI * turns * k / steps;
        leg.waypoints.emplace_back(7.0 * std::cos(a), 5.0 * std::sin(a), kCircleZ);
    }
    leg.heading_offset_deg = offset_deg;
    leg.stop_s_after = 2.0;
    return leg;
}

std::vector<Leg> ContainerLegs(double first_turns, double second_turns) {
    Leg in;
    in.waypoints = {{7.0, 0.0, kCircleZ},
                    {5.5, 0.0, kCircleZ - 0.5},
                    {4.5, 0.0, kAxisZ},
                    {3.0, 0.0, kAxisZ},
                    {0.5, 0.0, kAxisZ}};
    in.stop_s_after = 6.0;
    Leg out;
    out.waypoints.assign(in.waypoints.rbegin(), in.waypoints.rend());
    out.reverse = true;
    out.stop_s_after = 2.0;
    return {Ellipse(0.0, first_turns, 1.0, 70.0), in, out, Ellipse(0.0, second_turns, -1.0, -70.0)};
}

}  // namespace

Result<Scene> BuildContainer(double length_m, const SceneOptions& options) {
    const ValueNoise noise(StreamKey(options.seed, 0x636f6e74ull));  // "cont"
    Scene scene;
    scene.water_surface_z_m = 0.0;
    const auto add = [&scene](const std::string& name, TriangleMesh mesh, int material) {
        ComputeVertexNormals(&mesh);
        scene.parts.push_back({name, std::move(mesh), material});
    };
    add("seabed",
        Heightfield(-15.0, 15.0, -15.0, 15.0, 0.15,
                    [&noise](double x, double y) {
                        return -12.0 + 0.04 * noise.Fbm(Vector3d(x, y, 0.0) / 3.0, 4);
                    }),
        kSand);
    TriangleMesh shell = Skin(kOuterR, kHalfLength, true);
    shell.Append(Skin(kInnerR, kHalfLength - kPlate, false));
    // Door rim: a short tube from the inner cap (x = 2.97) to the outer one (x = 3) along the
    // door edge; its default (inward) normals face the opening.
    shell.Append(Tube(StraightRings(Vector3d(kHalfLength - kPlate, 0.0, kAxisZ), Vector3d::UnitX(),
                                    kPlate, kPlate),
                      kSegments, false, [](int, double theta) { return DoorRho(theta); }));
    add("container", std::move(shell), kSteel);

    // Length: one lap (more for long routes) before the visit inside, the rest after.
    const double lap = LegsLengthM({Ellipse(0.0, 1.0, 1.0, 0.0)});
    const std::vector<Leg> probe = ContainerLegs(1.0, 1.0);
    const double visit = LegsLengthM({probe[1], probe[2]});
    const double first = std::max(1.0, std::floor(0.5 * (length_m - visit) / lap));
    const double second = std::max(0.1, (length_m - visit - first * lap) / lap);
    MotionOptions motion;
    motion.tilt_deg = 20.0;
    SONARMAP_RETURN_IF_ERROR(AddMotion(ContainerLegs(first, second), motion, options, &scene));
    scene.description =
        "steel cylinder 2.5 x 6 m with a door on a sand seabed at 12 m; ROV circles it, enters "
        "2.5 m through the door, backs out, circles again";
    return scene;
}

}  // namespace sonarmap::sim::scenes
