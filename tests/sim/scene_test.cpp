// Scenes and motion: the properties the simulator's users rely on — valid meshes with known
// materials, routes of the requested length that never touch a wall, diver-like speeds and
// turn rates, and byte-identical output for a seed.
#include "sim/scene.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>

#include "core/raycaster.hpp"
#include "sim/materials.hpp"
#include "sim/motion.hpp"

namespace sonarmap::sim {
namespace {

constexpr double kDefaultLength[] = {300.0, 250.0, 200.0, 120.0};

const Scene& CachedScene(const std::string& name) {
    static std::map<std::string, Scene> cache;
    auto it = cache.find(name);
    if (it == cache.end()) {
        Result<Scene> scene = BuildScene(name, SceneOptions{});
        EXPECT_TRUE(scene.ok()) << scene.status().ToString();
        it = cache.emplace(name, std::move(scene).value()).first;
    }
    return it->second;
}

const Raycaster& CachedRaycaster(const std::string& name) {
    static std::map<std::string, Raycaster> cache;
    auto it = cache.find(name);
    if (it == cache.end()) {
        Raycaster raycaster;
        for (const ScenePart& part : CachedScene(name).parts) {
            EXPECT_TRUE(raycaster.AddMesh(part.mesh).ok());
        }
        EXPECT_TRUE(raycaster.Commit().ok());
        it = cache.emplace(name, std::move(raycaster)).first;
    }
    return it->second;
}

// Fibonacci sphere: n nearly uniform unit directions.
std::vector<Eigen::Vector3f> SphereDirections(int n) {
    std::vector<Eigen::Vector3f> dirs;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - z * z);
        dirs.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
    }
    return dirs;
}

RayHit CastFrom(const Raycaster& raycaster, const Eigen::Vector3d& origin,
                const Eigen::Vector3f& direction) {
    Ray ray;
    ray.origin = origin.cast<float>();
    ray.direction = direction.normalized();
    return raycaster.Cast(ray);
}

class EveryScene : public ::testing::TestWithParam<int> {
  protected:
    std::string name() const { return SceneNames()[GetParam()]; }
};

TEST_P(EveryScene, MeshesValidWithKnownMaterialsAndBoundedSize) {
    const Scene& scene = CachedScene(name());
    ASSERT_FALSE(scene.parts.empty());
    for (const ScenePart& part : scene.parts) {
        std::string why;
        EXPECT_TRUE(part.mesh.IsValid(&why)) << part.name << ": " << why;
        EXPECT_FALSE(part.mesh.empty()) << part.name;
        EXPECT_GE(part.material_id, 0);
        EXPECT_LT(part.material_id, MaterialCount());
    }
    const TriangleMesh merged = scene.MergedMesh();
    EXPECT_EQ(merged.triangle_labels.size(), merged.triangles.size());
    EXPECT_LT(merged.triangles.size(), 2000000u);
    EXPECT_FALSE(scene.description.empty());
}

TEST_P(EveryScene, RouteHasDefaultLengthAndDiverSpeeds) {
    const Scene& scene = CachedScene(name());
    const Trajectory& trajectory = scene.T_world_sonar;
    ASSERT_GT(trajectory.size(), 100u);
    EXPECT_NEAR(scene.route_length_m, kDefaultLength[GetParam()], 0.1 * kDefaultLength[GetParam()]);
    EXPECT_DOUBLE_EQ(trajectory.StartS(), 0.0);
    EXPECT_NEAR(trajectory[1].stamp_s - trajectory[0].stamp_s, 0.01, 1e-9);
    double max_speed = 0.0, max_rate_deg_s = 0.0;
    for (size_t i = 1; i < trajectory.size(); ++i) {
        const double dt = trajectory[i].stamp_s - trajectory[i - 1].stamp_s;
        const Eigen::Isometry3d& a = trajectory[i - 1].pose;
        const Eigen::Isometry3d& b = trajectory[i].pose;
        max_speed = std::max(max_speed, (b.translation() - a.translation()).norm() / dt);
        const double angle = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
        max_rate_deg_s = std::max(max_rate_deg_s, angle * 180.0 / M_PI / dt);
    }
    const double mean_speed = scene.route_length_m / trajectory.EndS();
    EXPECT_LE(max_speed, 0.55);
    EXPECT_GE(mean_speed, 0.2);
    EXPECT_LE(mean_speed, 0.5);
    EXPECT_LE(max_rate_deg_s, 60.0);
}

// Rays in 100 directions every second: nothing within 0.5 m, and the surfaces seen face the
// water (triangle winding points at the vehicle), as the echo model assumes.
TEST_P(EveryScene, RouteKeepsClearanceAndSeesFrontFaces) {
    const Scene& scene = CachedScene(name());
    const Raycaster& raycaster = CachedRaycaster(name());
    const std::vector<Eigen::Vector3f> dirs = SphereDirections(100);
    double min_range = 1e9;
    int hits = 0, back_faces = 0;
    for (double t = 0.0; t <= scene.T_world_sonar.EndS(); t += 1.0) {
        const Eigen::Vector3d p = scene.T_world_sonar.Interpolate(t)->translation();
        for (const Eigen::Vector3f& d : dirs) {
            const RayHit hit = CastFrom(raycaster, p, d);
            if (!hit.hit()) continue;
            ++hits;
            back_faces += hit.back_face ? 1 : 0;
            min_range = std::min<double>(min_range, hit.range_m);
        }
    }
    EXPECT_GE(min_range, 0.5) << name();
    EXPECT_LE(back_faces, 0.01 * hits) << name();
}

INSTANTIATE_TEST_SUITE_P(Scenes, EveryScene, ::testing::Values(0, 1, 2, 3),
                         [](const ::testing::TestParamInfo<int>& param) {
                             return SceneNames()[param.param];
                         });

TEST(BuildScene, RejectsUnknownNamesAndBadOptions) {
    const Result<Scene> unknown = BuildScene("wreck", SceneOptions{});
    ASSERT_FALSE(unknown.ok());
    EXPECT_EQ(unknown.status().code(), ErrorCode::kInvalidArgument);
    for (const std::string& name : SceneNames()) {
        EXPECT_NE(unknown.status().message().find(name), std::string::npos);
    }
    SceneOptions options;
    options.length_m = -1.0;
    EXPECT_FALSE(BuildScene("pier", options).ok());
    options.length_m = std::nan("");
    EXPECT_FALSE(BuildScene("pier", options).ok());
    options.length_m = 5.0;  // shorter than any route the scene can fly
    EXPECT_FALSE(BuildScene("cave_loop", options).ok());
    options = SceneOptions{};
    options.duration_s = -3.0;
    EXPECT_FALSE(BuildScene("container", options).ok());
}

TEST(BuildScene, DurationTruncatesTheRoute) {
    SceneOptions options;
    options.duration_s = 60.0;
    const Result<Scene> scene = BuildScene("container", options);
    ASSERT_TRUE(scene.ok()) << scene.status().ToString();
    EXPECT_NEAR(scene->T_world_sonar.EndS(), 60.0, 0.011);
    EXPECT_NEAR(scene->route_length_m, scene->T_world_sonar.PathLengthM(), 1e-9);
    EXPECT_LT(scene->route_length_m, 60.0 * 0.5);
}

TEST(BuildScene, LengthOptionSetsTheRouteLength) {
    for (const auto& [name, length] : std::vector<std::pair<std::string, double>>{
             {"cave_loop", 700.0}, {"cavern", 400.0}, {"pier", 90.0}, {"container", 200.0}}) {
        SceneOptions options;
        options.length_m = length;
        const Result<Scene> scene = BuildScene(name, options);
        ASSERT_TRUE(scene.ok()) << scene.status().ToString();
        EXPECT_NEAR(scene->route_length_m, length, 0.1 * length) << name;
    }
}

TEST(CaveLoop, StartAndEndMeetAndTheDiverStopsToTurn) {
    const Trajectory& trajectory = CachedScene("cave_loop").T_world_sonar;
    const Eigen::Vector3d start = trajectory.poses().front().pose.translation();
    const Eigen::Vector3d end = trajectory.poses().back().pose.translation();
    EXPECT_LE((start - end).norm(), 1.0);
    // A stop: >= 2 s below 0.02 m/s, somewhere in the middle of the route.
    double still_s = 0.0, longest_s = 0.0;
    for (size_t i = 1; i < trajectory.size(); ++i) {
        const double dt = trajectory[i].stamp_s - trajectory[i - 1].stamp_s;
        const double v =
            (trajectory[i].pose.translation() - trajectory[i - 1].pose.translation()).norm() / dt;
        still_s = v < 0.02 ? still_s + dt : 0.0;
        if (trajectory[i].stamp_s > 10.0 && trajectory[i].stamp_s < trajectory.EndS() - 10.0) {
            longest_s = std::max(longest_s, still_s);
        }
    }
    EXPECT_GE(longest_s, 2.0);
    // The turn at the far end is a real about-turn: the sonar looks back the way it came.
    const Eigen::Vector3d x_start = trajectory.poses()[2000].pose.linear().col(0);
    const Eigen::Vector3d x_end = trajectory.poses()[trajectory.size() - 2000].pose.linear().col(0);
    EXPECT_LT(x_start.dot(x_end), -0.5);
}

// Horizontal rays across the travel direction measure the tunnel width along the way in.
TEST(CaveLoop, CrossSectionSpansNeckToChamberAndEveryPoseIsInside) {
    const Scene& scene = CachedScene("cave_loop");
    const Raycaster& raycaster = CachedRaycaster("cave_loop");
    const Trajectory& trajectory = scene.T_world_sonar;
    double min_width = 1e9, max_width = 0.0;
    for (size_t i = 50; i + 50 < trajectory.size(); i += 100) {
        const Eigen::Vector3d p = trajectory[i].pose.translation();
        const Eigen::Vector3d v =
            trajectory[i + 50].pose.translation() - trajectory[i - 50].pose.translation();
        const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
        const RayHit down = CastFrom(raycaster, p, -up), top = CastFrom(raycaster, p, up);
        if (std::hypot(v.x(), v.y()) > 0.2) {
            const Eigen::Vector3f side = Eigen::Vector3f(-v.y(), v.x(), 0.0).normalized();
            const RayHit left = CastFrom(raycaster, p, side), right = CastFrom(raycaster, p, -side);
            ASSERT_TRUE(left.hit() && right.hit()) << "t = " << trajectory[i].stamp_s;
            EXPECT_LT(std::max(left.range_m, right.range_m), 15.0);
            min_width = std::min<double>(min_width, left.range_m + right.range_m);
            max_width = std::max<double>(max_width, left.range_m + right.range_m);
        }
        ASSERT_TRUE(down.hit() && top.hit()) << "t = " << trajectory[i].stamp_s;
        EXPECT_LT(std::max(down.range_m, top.range_m), 15.0);
    }
    EXPECT_GT(min_width, 1.2);
    EXPECT_LT(min_width, 1.9);
    EXPECT_GT(max_width, 5.0);
    EXPECT_LT(max_width, 7.5);
}

TEST(Cavern, FloorAndRoofAreAlwaysInView) {
    const Scene& scene = CachedScene("cavern");
    const Raycaster& raycaster = CachedRaycaster("cavern");
    for (double t = 0.0; t <= scene.T_world_sonar.EndS(); t += 2.0) {
        const Eigen::Vector3d p = scene.T_world_sonar.Interpolate(t)->translation();
        for (const float sign : {1.0f, -1.0f}) {
            const RayHit hit = CastFrom(raycaster, p, Eigen::Vector3f(0.0f, 0.0f, sign));
            ASSERT_TRUE(hit.hit()) << "t = " << t;
            EXPECT_LT(hit.range_m, 15.0);
        }
    }
}

// The container must fill the view (multipath): most of the time a good part of a coarse grid
// of beams over the 90 x 40 deg field hits steel; and the ROV backs out of the door.
TEST(Container, SteelFillsTheViewAndTheRovReverses) {
    const Scene& scene = CachedScene("container");
    const Raycaster& raycaster = CachedRaycaster("container");
    int poses = 0, steel_poses = 0;
    for (double t = 0.0; t <= scene.T_world_sonar.EndS(); t += 1.0) {
        const Eigen::Isometry3d pose = *scene.T_world_sonar.Interpolate(t);
        int steel = 0, beams = 0;
        for (int i = 0; i < 16; ++i) {
            for (int j = 0; j < 8; ++j) {
                const double yaw = (i / 15.0 - 0.5) * M_PI / 2.0;
                const double pitch = (j / 7.0 - 0.5) * 40.0 * M_PI / 180.0;
                const Eigen::Vector3d d_sonar(std::cos(pitch) * std::cos(yaw),
                                              std::cos(pitch) * std::sin(yaw), -std::sin(pitch));
                const RayHit hit = CastFrom(raycaster, pose.translation(),
                                            (pose.linear() * d_sonar).cast<float>());
                ++beams;
                steel += hit.hit() && hit.range_m < 15.0 &&
                         scene.parts[hit.geometry_id].material_id == kSteel;
            }
        }
        ++poses;
        steel_poses += steel >= 0.1 * beams;
    }
    EXPECT_GE(steel_poses, 0.7 * poses);
    double most_backward = 0.0;
    const Trajectory& trajectory = scene.T_world_sonar;
    for (size_t i = 10; i < trajectory.size(); i += 10) {
        const Eigen::Vector3d v =
            (trajectory[i].pose.translation() - trajectory[i - 10].pose.translation()) / 0.1;
        most_backward = std::min(most_backward, v.dot(trajectory[i].pose.linear().col(0)));
    }
    EXPECT_LT(most_backward, -0.15);
}

TEST(Scene, SameSeedSameSceneOtherSeedOtherRoughness) {
    SceneOptions options;
    options.length_m = 100.0;
    options.seed = 7;
    const Result<Scene> a = BuildScene("cave_loop", options);
    const Result<Scene> b = BuildScene("cave_loop", options);
    options.seed = 8;
    const Result<Scene> c = BuildScene("cave_loop", options);
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    EXPECT_EQ(a->parts[0].mesh.vertices, b->parts[0].mesh.vertices);
    ASSERT_EQ(a->T_world_sonar.size(), b->T_world_sonar.size());
    for (size_t i = 0; i < a->T_world_sonar.size(); i += 97) {
        EXPECT_EQ(a->T_world_sonar[i].pose.matrix(), b->T_world_sonar[i].pose.matrix());
    }
    EXPECT_NE(a->parts[0].mesh.vertices, c->parts[0].mesh.vertices);
}

TEST(Motion, LevelSonarFacingXAndTiltLooksDown) {
    EXPECT_TRUE(RotationWorldSonar(0.0, 0.0, 0.0, 0.0)
                    .isApprox(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal().toDenseMatrix()));
    const Eigen::Vector3d forward = RotationWorldSonar(0.0, 0.0, 0.0, 0.3).col(0);
    EXPECT_NEAR(forward.z(), -std::sin(0.3), 1e-12);
}

TEST(Motion, HeadingFollowsThePathAndLegsMustJoin) {
    MotionOptions options;
    options.wobble_yaw_deg = options.wobble_pitch_deg = options.wobble_roll_deg = 0.0;
    Leg leg{{{0.0, 0.0, 0.0}, {0.0, 10.0, 0.0}}, 1.0};
    const Result<Trajectory> trajectory = GenerateMotion({leg}, options, 1);
    ASSERT_TRUE(trajectory.ok());
    const Eigen::Isometry3d mid = *trajectory->Interpolate(0.5 * trajectory->EndS());
    EXPECT_GT(mid.linear().col(0).dot(Eigen::Vector3d::UnitY()), 0.999);
    EXPECT_NEAR(trajectory->poses().back().pose.translation().y(), 10.0, 1e-6);
    Leg apart{{{5.0, 0.0, 0.0}, {6.0, 0.0, 0.0}}, 0.0};
    EXPECT_FALSE(GenerateMotion({leg, apart}, options, 1).ok());
}

}  // namespace
}  // namespace sonarmap::sim
