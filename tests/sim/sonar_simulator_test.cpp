#include "sim/sonar_simulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/materials.hpp"
#include "sim/scene.hpp"

namespace sonarmap::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A square of side 2 * half centred at `centre`, spanned by unit vectors u and v; its winding
// normal is u x v.
TriangleMesh Square(const Eigen::Vector3f& centre, const Eigen::Vector3f& u,
                    const Eigen::Vector3f& v, float half) {
    TriangleMesh mesh;
    mesh.vertices = {centre - half * u - half * v, centre + half * u - half * v,
                     centre + half * u + half * v, centre - half * u + half * v};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    return mesh;
}

// A level sonar at the origin looking along world +x (sonar z is down, world z is up).
Eigen::Isometry3d LevelSonar() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
    return T;
}

struct World {
    Raycaster raycaster;
    std::vector<Material> materials;
    void Add(const TriangleMesh& mesh, int material) {
        ASSERT_TRUE(raycaster.AddMesh(mesh).ok());
        materials.push_back(GetMaterial(material));
    }
};

double NoReturnShare(int material, double incidence_deg) {
    // A wall 5 m ahead, turned about the vertical so the beam axis meets it at incidence_deg.
    World world;
    const float a = static_cast<float>(incidence_deg * kDeg);
    const Eigen::Vector3f normal(-std::cos(a), std::sin(a), 0.0f);
    const Eigen::Vector3f along(std::sin(a), std::cos(a), 0.0f);
    world.Add(Square({5, 0, 0}, Eigen::Vector3f::UnitZ(), along, 40.0f), material);
    EXPECT_GT(Eigen::Vector3f::UnitZ().cross(along).dot(normal), 0.99f);
    EXPECT_TRUE(world.raycaster.Commit().ok());
    const SensorModel sensor;
    SonarSimConfig config;
    config.speckle_probability = 0.0;
    const SonarSimulator sim(sensor, world.raycaster, world.materials, config);
    const SonarFrame frame = sim.Render(LevelSonar(), 1);
    // Only the central columns (+-10 deg) so incidence is within +-10 deg of the nominal.
    int none = 0, total = 0;
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 100; px < 156; ++px) {
            ++total;
            none += frame.labels.at(px, py) == static_cast<std::uint8_t>(PixelLabel::kNone);
        }
    }
    return static_cast<double>(none) / total;
}

TEST(SonarSimulatorTest, SmoothSteelAtObliqueIncidenceReturnsLessThanRoughLimestone) {
    // Rough rock echoes at every angle; smooth steel only inside its specular lobe, so the
    // share of silent pixels grows with incidence.
    const double steel_normal = NoReturnShare(kSteel, 0.0);
    const double steel_oblique = NoReturnShare(kSteel, 50.0);
    const double limestone_oblique = NoReturnShare(kLimestone, 50.0);
    EXPECT_LT(limestone_oblique, 0.02) << "rough rock at 40-60 deg and 5-9 m must echo";
    EXPECT_LT(NoReturnShare(kLimestone, 70.0), 0.05);
    EXPECT_GT(steel_oblique, 0.5);
    EXPECT_GT(steel_oblique, limestone_oblique + 0.45);
    EXPECT_GT(steel_oblique, steel_normal + 0.3);
    EXPECT_GT(NoReturnShare(kSteel, 70.0), steel_oblique);
}

TEST(SonarSimulatorTest, MirrorGivesAGhostAtTheUnfoldedPathLength) {
    // A steel mirror 3 m ahead at 45 deg turns the beam (world +x) to world -y, onto a rock
    // wall 4 m away: the echo returns over the same path, so the ghost appears about
    // 3 + 4 = 7 m along the beam, behind the mirror.
    World world;
    const Eigen::Vector3f n = Eigen::Vector3f(-1, -1, 0).normalized();  // faces the sonar
    const Eigen::Vector3f along = Eigen::Vector3f::UnitZ().cross(n);
    world.Add(Square({3, 0, 0}, along, Eigen::Vector3f::UnitZ(), 0.6f), kSteel);
    world.Add(Square({3, -4, 0}, Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitZ(), 5.0f),
              kLimestone);
    ASSERT_TRUE(world.raycaster.Commit().ok());
    const SensorModel sensor;
    SonarSimConfig config;
    config.speckle_probability = 0.0;
    const SonarSimulator sim(sensor, world.raycaster, world.materials, config);
    const Eigen::Isometry3d T = LevelSonar();
    const SonarFrame frame = sim.Render(T, 3);
    // Expected ghost range per pixel: the beam axis' unfolded path, traced independently.
    int mirror_pixels = 0, ghosts = 0, on_path = 0;
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            Ray axis;
            axis.direction = (T.linear() * sensor.Direction(px, py)).cast<float>();
            const RayHit first = world.raycaster.Cast(axis);
            if (!first.hit() || first.geometry_id != 0) continue;
            // Skip the mirror's rim, where part of the footprint misses it.
            const Eigen::Vector3f p = first.range_m * axis.direction;
            if ((p - Eigen::Vector3f(3, 0, 0)).cwiseAbs().maxCoeff() > 0.3f) continue;
            Ray mirrored;
            mirrored.origin = p + 1e-3f * first.normal;
            mirrored.direction =
                axis.direction - 2.0f * axis.direction.dot(first.normal) * first.normal;
            const RayHit second = world.raycaster.Cast(mirrored);
            ASSERT_TRUE(second.hit());
            const float expected = first.range_m + second.range_m;
            ++mirror_pixels;
            if (frame.labels.at(px, py) == static_cast<std::uint8_t>(PixelLabel::kMultipath)) {
                ++ghosts;
                on_path += std::abs(frame.range.at(px, py) - expected) < 0.1f;
            }
        }
    }
    ASSERT_GT(mirror_pixels, 100);
    // The ghost (rock at normal incidence over 7 m, twice off the mirror) is ~9 dB stronger
    // than the mirror's own echo at 45 deg: it wins in all but a few faded pixels.
    EXPECT_GT(ghosts, 0.9 * mirror_pixels);
    EXPECT_GT(on_path, 0.95 * ghosts);
}

TEST(SonarSimulatorTest, SameKeySameFrameOtherKeyOtherNoise) {
    World world;
    world.Add(Square({6, 0, 0}, Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitZ(), 20.0f),
              kLimestone);
    ASSERT_TRUE(world.raycaster.Commit().ok());
    const SensorModel sensor;
    const SonarSimulator sim(sensor, world.raycaster, world.materials, {});
    const SonarFrame a = sim.Render(LevelSonar(), 7);
    const SonarFrame b = sim.Render(LevelSonar(), 7);
    const SonarFrame c = sim.Render(LevelSonar(), 8);
    EXPECT_EQ(a.range.range_m, b.range.range_m);
    EXPECT_EQ(a.labels.data, b.labels.data);
    EXPECT_NE(a.range.range_m, c.range.range_m);
    // Ranges are quantised to the sensor's range scale.
    for (float r : a.range.range_m) {
        const double units = r / sensor.range_scale_m;
        ASSERT_NEAR(units, std::round(units), 1e-2);
    }
}

// Every direct return, placed in the world with the true pose, lies on the scene within
// range noise plus the beam footprint.
TEST(SonarSimulatorTest, DirectReturnsLieOnTheCaveWall) {
    SceneOptions options;
    options.seed = 1;
    options.duration_s = 120.0;
    Result<Scene> scene = BuildScene("cave_loop", options);
    ASSERT_TRUE(scene.ok()) << scene.status().ToString();
    World world;
    for (const ScenePart& part : scene->parts) world.Add(part.mesh, part.material_id);
    ASSERT_TRUE(world.raycaster.Commit().ok());
    const SensorModel sensor;
    const SonarSimConfig config;
    const SonarSimulator sim(sensor, world.raycaster, world.materials, config);
    const double half_extent_rad = config.footprint_span * sensor.beam_width_vertical_deg * kDeg;
    size_t checked = 0, within = 0;
    std::vector<float> distances;
    const auto& poses = scene->T_world_sonar.poses();
    for (size_t k = 0; k < 8; ++k) {
        const Eigen::Isometry3d& T = poses[(k * poses.size()) / 8].pose;
        const SonarFrame frame = sim.Render(T, k);
        for (int py = 0; py < sensor.height; ++py) {
            for (int px = 0; px < sensor.width; ++px) {
                if (frame.labels.at(px, py) != static_cast<std::uint8_t>(PixelLabel::kDirect)) {
                    continue;
                }
                const double r = frame.range.at(px, py);
                const Eigen::Vector3d p_world = T * sensor.PixelToPoint(px, py, r);
                const auto closest = world.raycaster.ClosestPoint(p_world.cast<float>(), 2.0f);
                const float d = closest.found() ? closest.distance_m : 2.0f;
                const double sigma = config.noise_sigma_m + config.noise_sigma_per_m * r;
                const double tolerance =
                    4.0 * sigma + r * std::tan(half_extent_rad) + sensor.range_scale_m;
                ++checked;
                within += d <= tolerance;
                distances.push_back(d);
            }
        }
    }
    ASSERT_GT(checked, 20000u);
    EXPECT_GT(static_cast<double>(within) / checked, 0.995);
    std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
    EXPECT_LT(distances[distances.size() / 2], 0.03f) << "typical return within noise";
}

// Share of multipath-labelled pixels over poses spread along a scene's route.
double MultipathShare(const std::string& name) {
    SceneOptions options;
    options.seed = 1;
    Result<Scene> scene = BuildScene(name, options);
    EXPECT_TRUE(scene.ok()) << scene.status().ToString();
    if (!scene.ok()) return 0.0;
    World world;
    for (const ScenePart& part : scene->parts) world.Add(part.mesh, part.material_id);
    EXPECT_TRUE(world.raycaster.Commit().ok());
    const SensorModel sensor;
    const SonarSimulator sim(sensor, world.raycaster, world.materials, {});
    LabelCounts counts;
    const auto& poses = scene->T_world_sonar.poses();
    constexpr size_t kFrames = 24;
    for (size_t k = 0; k < kFrames; ++k) {
        counts += sim.Render(poses[(k * poses.size()) / kFrames].pose, k).counts;
    }
    return static_cast<double>(counts.multipath) / counts.total();
}

TEST(SonarSimulatorTest, SteelContainerGivesFarMoreMultipathThanThePier) {
    const double container = MultipathShare("container");
    const double pier = MultipathShare("pier");
    EXPECT_GT(container, 0.01);
    EXPECT_GT(container, 5.0 * pier) << "container " << container << " pier " << pier;
}

}  // namespace
}  // namespace sonarmap::sim
