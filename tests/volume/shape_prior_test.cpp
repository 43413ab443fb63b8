#include "volume/shape_prior.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "synthetic_scans.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::volume {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Part of a cylinder about the x axis through (0, 0, 0): angles theta0..theta1 (from +y towards
// +z), x in [-half, half], 2 cm cells. Normals outward (towards the water outside) or inward
// (a tunnel's wall seen from inside), the radius scaled by 1 + rough * noise.
TriangleMesh ArcMesh(double radius, double theta0_deg, double theta1_deg, double half_m,
                     bool outward, double rough = 0.0) {
    TriangleMesh mesh;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> noise(-1.0, 1.0);
    const int na = static_cast<int>(std::ceil((theta1_deg - theta0_deg) * kDeg * radius / 0.02));
    const int nx = static_cast<int>(std::ceil(2.0 * half_m / 0.02));
    for (int i = 0; i <= nx; ++i) {
        for (int j = 0; j <= na; ++j) {
            const double x = -half_m + 2.0 * half_m * i / nx;
            const double t = (theta0_deg + (theta1_deg - theta0_deg) * j / na) * kDeg;
            const double r = radius * (1.0 + rough * noise(rng));
            mesh.vertices.emplace_back(x, r * std::cos(t), r * std::sin(t));
        }
    }
    for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < na; ++j) {
            const int a = i * (na + 1) + j, b = a + 1, c = a + na + 1, d = c + 1;
            // (a, b, c): (b - a) x (c - a) = theta x x, which points away from the axis.
            if (outward) {
                mesh.triangles.emplace_back(a, b, c);
                mesh.triangles.emplace_back(b, d, c);
            } else {
                mesh.triangles.emplace_back(a, c, b);
                mesh.triangles.emplace_back(b, c, d);
            }
        }
    }
    return mesh;
}

TEST(ShapePrior, FitsTheCylinderOfAnArcSeenFromOutside) {
    // 6 m of a 1.25 m cylinder, 120 deg of it (as a sonar above its side maps it), beside a
    // seabed plane: the plane fits no cylinder and does not disturb this one.
    TriangleMesh mesh = ArcMesh(1.25, -20.0, 100.0, 3.0, true);
    mesh.Append(testing::PlaneMesh({0.0, 5.0, -1.3}, Eigen::Vector3d::UnitZ(), 3.0));
    const std::vector<Eigen::Vector3d> views = {{-2.0, 5.0, 2.5}, {2.0, 5.0, 2.5}};
    const std::vector<Cylinder> found = FitCylinders(mesh, views, 15.0, CylinderFitConfig{});
    ASSERT_EQ(found.size(), 1u);
    const Cylinder& c = found[0];
    EXPECT_GT(std::abs(c.axis.x()), std::cos(0.5 * kDeg));
    EXPECT_NEAR(c.radius_m, 1.25, 0.01);
    const Eigen::Vector3d v = c.point;
    EXPECT_LT(std::hypot(v.y(), v.z()), 0.01) << "the axis passes through the y-z origin";
    EXPECT_NEAR(c.s_max_m - c.s_min_m, 6.0, 0.1);
    EXPECT_GE(c.arc_deg, 110.0);
    EXPECT_LT(c.rms_m, 0.005);
    EXPECT_TRUE(c.Contains({0.0, 0.0, -1.0})) << "the unmapped lower flank is inside the tube";
    EXPECT_FALSE(c.Contains({0.0, 0.0, -1.3}));
}

TEST(ShapePrior, ATunnelSeenFromInsideABackFaceAndRoughRockAreNotFitted) {
    const CylinderFitConfig config;
    // A tunnel's wall: the water, and the sonar, inside.
    EXPECT_TRUE(
        FitCylinders(ArcMesh(1.25, -20.0, 100.0, 3.0, false), {{0.0, 0.0, 0.0}}, 15.0, config)
            .empty());
    // The outer arc's back face (the far side of a sheet that views have seen through): it
    // faces away from every place the sonar has been.
    EXPECT_TRUE(
        FitCylinders(ArcMesh(1.25, -20.0, 100.0, 3.0, false), {{0.0, 5.0, 0.7}}, 15.0, config)
            .empty());
    // The front face from those views fits; from a viewpoint out of range it is not sampled.
    EXPECT_EQ(FitCylinders(ArcMesh(1.25, -20.0, 100.0, 3.0, true), {{0.0, 5.0, 0.7}}, 15.0, config)
                  .size(),
              1u);
    EXPECT_TRUE(
        FitCylinders(ArcMesh(1.25, -20.0, 100.0, 3.0, true), {{0.0, 40.0, 0.7}}, 15.0, config)
            .empty());
    // A rock pillar whose radius strays by 4 %: not a clean shape to complete.
    EXPECT_TRUE(
        FitCylinders(ArcMesh(1.25, -20.0, 100.0, 3.0, true, 0.04), {{0.0, 5.0, 0.7}}, 15.0, config)
            .empty());
    // 60 deg of arc is too little to fix the radius: not accepted at the default 90 deg.
    EXPECT_TRUE(FitCylinders(ArcMesh(1.25, 20.0, 80.0, 3.0, true), {{0.0, 5.0, 0.7}}, 15.0, config)
                    .empty());
}

TEST(ShapePrior, EchoesInsideAreRejectedOnlyWhenSeenFromOutside) {
    Cylinder c;
    c.point = Eigen::Vector3d::Zero();
    c.axis = Eigen::Vector3d::UnitX();
    c.radius_m = 1.25, c.s_min_m = -3.0, c.s_max_m = 3.0, c.rms_m = 0.005;
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    // The sonar 5 m out along +y, looking at the axis.
    const Eigen::Isometry3d T = testing::LookAt({0.0, 5.0, 0.0}, {0.0, 0.0, 0.0});
    const int centre = (sensor.height / 2) * sensor.width + sensor.width / 2;
    std::vector<float> range(static_cast<size_t>(sensor.width * sensor.height), 0.0f);
    range[centre] = 4.5f;       // 0.5 m inside the steel: rejected
    range[centre + 1] = 3.78f;  // on the skin (1.22 m, the inner skin of a 3 cm plate): kept
    range[centre + 2] = 9.0f;   // beyond the far side, out of the tube: kept (not inside)
    std::vector<float> seen = range;
    EXPECT_EQ(RejectEchoesInside(sensor, T, {c}, 0.10, &seen), 1);
    EXPECT_LT(seen[centre], 0.0f);
    EXPECT_GT(seen[centre + 1], 0.0f);
    EXPECT_GT(seen[centre + 2], 0.0f);
    // Seen through an open end (a door): kept. The sonar 2 m beyond the +x end, on the axis and
    // off it, looking in.
    for (const Eigen::Vector3d& at :
         {Eigen::Vector3d(5.0, 0.0, 0.0), Eigen::Vector3d(5.0, 0.0, 1.5)}) {
        const Eigen::Isometry3d door = testing::LookAt(at, {0.0, 0.0, 0.0});
        std::vector<float> through(range.size(), 0.0f);
        through[centre] = static_cast<float>((at - Eigen::Vector3d(1.0, 0.0, 0.0)).norm());
        EXPECT_EQ(RejectEchoesInside(sensor, door, {c}, 0.10, &through), 0) << at.transpose();
    }
    // From inside (a visit through a door) the prior says nothing.
    const Eigen::Isometry3d inside = testing::LookAt({2.0, 0.0, 0.0}, {-3.0, 0.0, 0.0});
    seen = range;
    EXPECT_EQ(RejectEchoesInside(sensor, inside, {c}, 0.10, &seen), 0);
}

TEST(ShapePrior, MergingWidensAMatchingCylinderAndKeepsOthers) {
    Cylinder a;
    a.axis = Eigen::Vector3d::UnitX(), a.radius_m = 1.25, a.s_min_m = -3.0, a.s_max_m = 1.0;
    a.area_m2 = 5.0;
    Cylinder b = a;  // the same cylinder seen from further along, fitted slightly differently
    b.point = {2.0, 0.01, 0.0}, b.axis = -b.axis, b.radius_m = 1.26;
    b.s_min_m = -1.0, b.s_max_m = 1.0, b.area_m2 = 4.0;  // x from 1 to 3
    Cylinder pile;
    pile.point = {0.0, 6.0, 0.0}, pile.axis = Eigen::Vector3d::UnitZ(), pile.radius_m = 0.3;
    pile.s_min_m = -2.0, pile.s_max_m = 2.0;
    Cylinder nested = a;  // a curved sheet inside the steel, fitted as a small cylinder
    nested.point = {0.0, 0.2, -0.8}, nested.radius_m = 0.4, nested.area_m2 = 3.0;
    const std::vector<Cylinder> merged = MergeCylinders({a}, {b, pile, nested}, 0.05);
    ASSERT_EQ(merged.size(), 2u) << "the nested one is dropped";
    EXPECT_DOUBLE_EQ(merged[0].radius_m, 1.25) << "the better supported fit's pose";
    EXPECT_NEAR(merged[0].s_min_m, -3.0, 1e-9);
    EXPECT_NEAR(merged[0].s_max_m, 3.0, 1e-9);
    EXPECT_DOUBLE_EQ(merged[1].radius_m, 0.3);
}

TEST(ShapePrior, BadSettingsAreNamed) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const auto problem = [&](const VolumeConfig& config) {
        const Result<SonarVolume> volume = SonarVolume::Create(config, sensor);
        return volume.ok() ? std::string() : volume.status().message();
    };
    for (double v : {0.0, -0.05, 2.0, std::nan("")}) {
        VolumeConfig c;
        c.cylinder_tolerance_m = v;
        EXPECT_NE(problem(c).find("cylinder tolerance"), std::string::npos) << v;
    }
    for (double v : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
        VolumeConfig c;
        c.cylinder_min_area_m2 = v;
        EXPECT_NE(problem(c).find("cylinder minimum area"), std::string::npos) << v;
    }
    for (double v : {-1.0, 361.0, std::nan("")}) {
        VolumeConfig c;
        c.cylinder_min_arc_deg = v;
        EXPECT_NE(problem(c).find("cylinder minimum arc"), std::string::npos) << v;
    }
    for (double v : {0.0, 0.06, std::nan("")}) {  // above the 0.05 m tolerance
        VolumeConfig c;
        c.cylinder_max_rms_m = v;
        EXPECT_NE(problem(c).find("cylinder maximum rms"), std::string::npos) << v;
    }
    EXPECT_EQ(problem(VolumeConfig{}), "");
}

// The container's mechanism end to end: a steel cylinder on a seabed, seen from one side and
// from above its axis. Every pixel that meets its lower flank returns a ghost 1.5 m further on,
// inside the steel (the seabed's mirror image), never the flank itself. Raycast validation
// alone has no wall to test those against; with the shape prior the upper flank's fit closes
// the cylinder and the ghosts leave no surface inside it.
TEST(ShapePrior, GhostsInsideACylinderSeenFromOutsideLeaveNoSurface) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    Cylinder steel;
    steel.axis = Eigen::Vector3d::UnitX(), steel.radius_m = 1.25;
    steel.s_min_m = -3.0, steel.s_max_m = 3.0;
    TriangleMesh scene = CylinderTube(steel, 256);
    scene.Append(testing::PlaneMesh({0.0, 0.0, -1.25}, Eigen::Vector3d::UnitZ(), 12.0));
    const Raycaster truth = testing::MakeRaycaster(scene);
    const auto inside_vertices = [](const TriangleMesh& mesh) {
        int n = 0;
        for (const Eigen::Vector3f& v : mesh.vertices) {
            n += std::abs(v.x()) < 2.8f && std::hypot(v.y(), v.z()) < 1.0f;
        }
        return n;
    };
    const auto map_with = [&](bool prior, int* rejected) {
        VolumeConfig config;
        config.validation_cylinders = prior;
        Result<SonarVolume> volume = SonarVolume::Create(config, sensor);
        EXPECT_TRUE(volume.ok());
        for (int i = 0; i < 72; ++i) {
            const double a = 5.0 * i * kDeg;  // round it, 5 m from the axis, as the ROV does
            const Eigen::Vector3d o(6.0 * std::sin(a), 5.0 * std::cos(a), 0.7);
            const Eigen::Isometry3d T = testing::LookAt(o, {0.0, 0.0, -0.5});
            Scan scan = testing::RenderScan(truth, sensor, T, i);
            for (int py = 0; py < sensor.height; ++py) {
                for (int px = 0; px < sensor.width; ++px) {
                    const float r = scan.range.at(px, py);
                    if (!(r > 0.0f)) continue;
                    const Eigen::Vector3d p = T * (r * sensor.Direction(px, py));
                    const bool flank = std::abs(p.x()) < 3.0 && p.z() < -0.15 && p.z() > -1.2 &&
                                       std::hypot(p.y(), p.z()) < 1.3;
                    if (flank) scan.range.at(px, py) = r + 1.5f;
                }
            }
            const Result<ScanStats> stats = volume->Integrate(scan, T);
            EXPECT_TRUE(stats.ok());
        }
        *rejected = static_cast<int>(volume->Stats().suppressed_multipath);
        return volume->ExtractMesh();
    };
    int rejected_without = 0, rejected_with = 0;
    const TriangleMesh without = map_with(false, &rejected_without);
    const TriangleMesh with = map_with(true, &rejected_with);
    EXPECT_GT(inside_vertices(without), 200) << "without the prior the ghosts must be a surface";
    EXPECT_EQ(inside_vertices(with), 0);
    EXPECT_GT(rejected_with, rejected_without + 10000);
    // The mapped upper flank stays.
    int flank = 0;
    for (const Eigen::Vector3f& v : with.vertices) {
        flank += std::abs(std::hypot(v.y(), v.z()) - 1.25f) < 0.1f && v.z() > 0.0f;
    }
    EXPECT_GT(flank, 300);
}

}  // namespace
}  // namespace sonarmap::volume
