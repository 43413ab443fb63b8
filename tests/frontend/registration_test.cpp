// Registration and the adaptive threshold on scans rendered from a simulated scene.
#include "frontend/registration.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "core/raycaster.hpp"
#include "frontend/adaptive_threshold.hpp"
#include "frontend/preprocess.hpp"
#include "sim/materials.hpp"
#include "sim/mesh_builder.hpp"
#include "sim/scene.hpp"
#include "sim/sonar_simulator.hpp"

namespace sonarmap::frontend {
namespace {

double AngleDeg(const Eigen::Isometry3d& T) {
    return Eigen::AngleAxisd(T.rotation()).angle() * 180.0 / M_PI;
}

// A rock chamber around the sonar: a star-shaped surface ~6 m away with bumps of several
// wavelengths, so every degree of freedom is seen by many pixels (a well-conditioned view; the
// simulated scenes' tunnels and tanks leave a weak sliding mode in a single 90 x 40 deg scan).
sim::ScenePart RockChamber() {
    sim::ScenePart part;
    part.name = "chamber";
    part.mesh = sim::RadialSurface(
        Eigen::Vector3d::Zero(), 120, 240, /*inward=*/true, [](const Eigen::Vector3d& d) {
            const double az = std::atan2(d.y(), d.x()), el = std::asin(d.z());
            return 6.0 + 0.5 * std::sin(3.0 * az) * std::cos(2.0 * el) +
                   0.3 * std::sin(7.0 * az + 2.0) * std::sin(5.0 * el + 1.0) +
                   0.15 * std::cos(13.0 * az - 3.0 * el);
        });
    return part;
}

struct TwoScans {
    std::vector<Eigen::Vector3d> a, b;  // preprocessed, sonar frame
};

// Scans of the chamber from T_world_a and T_world_b with the sensor's beam footprint but
// without range noise, speckle or multipath: the test is about the solver.
TwoScans RenderTwoScans(const Eigen::Isometry3d& T_world_a, const Eigen::Isometry3d& T_world_b) {
    Raycaster raycaster;
    const sim::ScenePart chamber = RockChamber();
    EXPECT_TRUE(raycaster.AddMesh(chamber.mesh).ok());
    EXPECT_TRUE(raycaster.Commit().ok());
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    sim::SonarSimConfig sonar_config;
    sonar_config.noise_sigma_m = 0.0;
    sonar_config.noise_sigma_per_m = 0.0;
    sonar_config.speckle_probability = 0.0;
    sonar_config.max_bounces = 0;
    const sim::SonarSimulator simulator(sensor, raycaster, {sim::GetMaterial(chamber.material_id)},
                                        sonar_config);
    Scan a, b;
    a.range = simulator.Render(T_world_a, 1).range;
    b.range = simulator.Render(T_world_b, 2).range;
    const PreprocessConfig preprocess;
    return {Preprocess(a, sensor, preprocess), Preprocess(b, sensor, preprocess)};
}

// The first sonar pose of the two-scan tests: in the chamber, looking along +x.
Eigen::Isometry3d ChamberStartPose() {
    Eigen::Isometry3d T_world_a = Eigen::Isometry3d::Identity();
    T_world_a.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    T_world_a.translation() = Eigen::Vector3d(0.4, -0.3, 0.2);
    return T_world_a;
}

// The local map of one scan placed at T_world (`with_normals` for point-to-plane).
VoxelHashMap MapOfScan(const std::vector<Eigen::Vector3d>& scan, const Eigen::Isometry3d& T_world,
                       bool with_normals) {
    const OdometryConfig config;
    VoxelHashMap map(config.map.voxel_size_m, config.map.max_distance_m, 64, with_normals);
    std::vector<Eigen::Vector3d> map_points = scan;
    for (Eigen::Vector3d& p : map_points) p = T_world * p;
    map.AddPoints(map_points);
    return map;
}

struct Recovery {
    double translation_m = 0.0, rotation_deg = 0.0;
    RegistrationResult result;
};

// One 5 Hz step (0.1 m, 1 deg about a skew axis: 0.5 m/s, 5 deg/s), registered from an initial
// guess off by the whole motion (identity prediction), the reference scan whole as the map.
// `motion` 1-3 picks other steps of the same size (kSteps).
struct Step {
    Eigen::Vector3d translation_m, axis;
    double angle_deg;
};
const Step kSteps[] = {{{0.08, -0.05, 0.03}, {0.2, 0.3, 1.0}, 1.0},
                       {{0.09, 0.03, -0.04}, {1.0, 0.2, 0.1}, 1.0},
                       {{-0.05, 0.08, 0.02}, {0.1, 1.0, 0.3}, 1.2},
                       {{0.11, 0.0, 0.01}, {0.0, 0.1, 1.0}, 0.8}};

Recovery RecoverStep(bool point_to_plane, double max_extrapolation = 4.0,
                     double convergence_step = 1e-6, bool converge_on_remaining = false,
                     int motion = 0) {
    const Eigen::Isometry3d T_world_a = ChamberStartPose();
    const Step& step = kSteps[motion];
    Eigen::Isometry3d T_a_b = Eigen::Isometry3d::Identity();
    T_a_b.translation() = step.translation_m;
    T_a_b.linear() =
        Eigen::AngleAxisd(step.angle_deg * M_PI / 180.0, step.axis.normalized()).toRotationMatrix();
    const Eigen::Isometry3d T_world_b = T_world_a * T_a_b;
    const TwoScans scans = RenderTwoScans(T_world_a, T_world_b);
    EXPECT_GT(scans.a.size(), 8000u);
    EXPECT_GT(scans.b.size(), 8000u);

    const VoxelHashMap map = MapOfScan(scans.a, T_world_a, point_to_plane);
    RegistrationConfig registration = OdometryConfig{}.registration;
    registration.point_to_plane = point_to_plane;
    registration.max_iterations = 100;
    registration.convergence_step = convergence_step;
    registration.converge_on_remaining = converge_on_remaining;
    registration.max_extrapolation = max_extrapolation;
    // Coarse to fine, as the adaptive threshold does over a run: a wide gate from the poor
    // start, then the gate of a converged run.
    Recovery recovery;
    recovery.result = RegisterScan(scans.b, map, T_world_a, 0.6, 0.2 / 3.0, registration);
    const int first_iterations = recovery.result.iterations;
    recovery.result =
        RegisterScan(scans.b, map, recovery.result.T_world_sonar, 0.15, 0.05 / 3.0, registration);
    recovery.result.iterations += first_iterations;
    const Eigen::Isometry3d error = T_world_b.inverse() * recovery.result.T_world_sonar;
    recovery.translation_m = error.translation().norm();
    recovery.rotation_deg = AngleDeg(error);
    return recovery;
}

TEST(RegistrationTest, RecoversKnownRigidMotionBetweenTwoSimulatedScans) {
    const Recovery plane = RecoverStep(/*point_to_plane=*/true);
    EXPECT_TRUE(plane.result.converged);
    EXPECT_LT(plane.translation_m, 0.01) << "translation error";
    EXPECT_LT(plane.rotation_deg, 0.1) << "rotation error";
    EXPECT_GT(plane.result.correspondences, 5000);
}

// Point-to-point against one scan keeps the bias of the scans' sampling (pixels 0.35 x 0.63 deg
// apart, ~4 x 7 cm on the chamber wall): it lands ~1.5 cm / 0.25 deg off (in the tunnels of
// the simulated scenes the local map is dense and point-to-point does better than
// point-to-plane, docs/odometry.md). It must still take out most of the 0.1 m / 1 deg step.
TEST(RegistrationTest, PointToPointRemovesMostOfTheStep) {
    const Recovery point = RecoverStep(/*point_to_plane=*/false);
    EXPECT_TRUE(point.result.converged);
    EXPECT_LT(point.translation_m, 0.25 * 0.1) << "translation error";
    EXPECT_LT(point.rotation_deg, 0.35) << "rotation error";
}

// Aitken extrapolation of the fine steps (RegistrationConfig::max_extrapolation) changes the
// path, not the fixed point: the same pose as plain Gauss-Newton, in fewer iterations.
TEST(RegistrationTest, ExtrapolationReachesTheSamePoseInFewerIterations) {
    const Recovery plain = RecoverStep(/*point_to_plane=*/false, /*max_extrapolation=*/1.0);
    const Recovery stretched = RecoverStep(/*point_to_plane=*/false, /*max_extrapolation=*/4.0);
    ASSERT_TRUE(plain.result.converged);
    ASSERT_TRUE(stretched.result.converged);
    const Eigen::Isometry3d difference =
        plain.result.T_world_sonar.inverse() * stretched.result.T_world_sonar;
    EXPECT_LT(difference.translation().norm(), 1e-3);
    EXPECT_LT(AngleDeg(difference), 0.01);
    EXPECT_LT(stretched.result.iterations, 0.8 * plain.result.iterations)
        << "plain " << plain.result.iterations << ", extrapolated " << stretched.result.iterations;
}

// Point-to-point creeps (steps shrinking by rho ~0.8-0.9), so stopping when the step falls below
// the default 3e-4 leaves ~step / (1 - rho) undone. Stopping on that remaining distance
// (RegistrationConfig::converge_on_remaining, with the sonar-only extrapolation of 10) must
// land nearer the fixed point that a 1e-6 stop reaches, at more iterations than the plain stop
// and fewer than the 1e-6 one. Over four steps, since where one plain stop lands is partly
// luck: the first step alone was 0.95 mm + mrad off (remaining 0.11) on the machine that
// measured it, 0.045 (remaining 0.115) on one whose Embree renders the scans a little
// differently. On that second machine, per step plain / remaining: 0.045 / 0.115, 6.1 / 0.41,
// 0.077 / 0.077, 11.2 / 11.2 (the last two stop at the same iteration).
TEST(RegistrationTest, StoppingOnTheRemainingDistanceLandsNearerTheFixedPoint) {
    double plain_off = 0.0, remaining_off = 0.0;
    int plain_iterations = 0, remaining_iterations = 0, fixed_iterations = 0;
    for (int motion = 0; motion < 4; ++motion) {
        const Recovery fixed = RecoverStep(false, /*max_extrapolation=*/10.0, 1e-6, false, motion);
        const Recovery plain = RecoverStep(false, 10.0, /*convergence_step=*/3e-4, false, motion);
        const Recovery remaining =
            RecoverStep(false, 10.0, 3e-4, /*converge_on_remaining=*/true, motion);
        ASSERT_TRUE(fixed.result.converged) << "step " << motion;
        ASSERT_TRUE(plain.result.converged) << "step " << motion;
        ASSERT_TRUE(remaining.result.converged) << "step " << motion;
        const auto off_fixed = [&](const Recovery& r) {
            const Eigen::Isometry3d d =
                fixed.result.T_world_sonar.inverse() * r.result.T_world_sonar;
            return d.translation().norm() + AngleDeg(d) * M_PI / 180.0;
        };
        // Never much farther than the plain stop on any one step.
        EXPECT_LT(off_fixed(remaining), off_fixed(plain) + 1e-4) << "step " << motion;
        plain_off += off_fixed(plain);
        remaining_off += off_fixed(remaining);
        plain_iterations += plain.result.iterations;
        remaining_iterations += remaining.result.iterations;
        fixed_iterations += fixed.result.iterations;
    }
    EXPECT_LT(remaining_off, 0.75 * plain_off)
        << "plain " << plain_off << ", remaining " << remaining_off;
    EXPECT_GT(remaining_iterations, plain_iterations);
    EXPECT_LT(remaining_iterations, fixed_iterations);
}

// The pruned 2 x 2 x 2 search (voxel_hash_map.cpp) must still find every map point within
// voxel / 2 of the query exactly: checked against brute force over random points and queries.
TEST(VoxelHashMapTest, ClosestNeighbourMatchesBruteForceWithinHalfAVoxel) {
    const double voxel_m = 0.15;
    VoxelHashMap map(voxel_m, 1e9, 8);
    std::mt19937 random(7);
    std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
    std::vector<Eigen::Vector3d> points(3000);
    for (Eigen::Vector3d& p : points)
        p = {coordinate(random), coordinate(random), coordinate(random)};
    map.AddPoints(points);
    const std::vector<Eigen::Vector3d> kept = map.Points();  // at most 8 a voxel stay
    int checked = 0;
    for (int i = 0; i < 5000; ++i) {
        const Eigen::Vector3d q(coordinate(random), coordinate(random), coordinate(random));
        double best = std::numeric_limits<double>::infinity();
        for (const Eigen::Vector3d& p : kept) best = std::min(best, (p - q).norm());
        if (best > 0.5 * voxel_m) continue;
        Eigen::Vector3d closest;
        double distance_m = 0.0;
        ASSERT_TRUE(map.ClosestNeighbour(q, &closest, &distance_m));
        ASSERT_NEAR(distance_m, best, 1e-6) << "query " << q.transpose();
        ++checked;
    }
    EXPECT_GT(checked, 1000);
}

// Two map points at the same distance: the search answers the first one stored, and the tie
// leaves the memo no margin, so a query moved a hair towards the other one gets the other one.
TEST(VoxelHashMapTest, ATieGoesToTheFirstPointAndIsNotRemembered) {
    // One voxel, [0, 0.25)^3, binary fractions so that the two distances are exactly equal: a
    // point on each side of the query, then a farther third.
    VoxelHashMap map(0.25, 1e9, 8);
    const Eigen::Vector3d first(0.0625, 0.125, 0.125), second(0.1875, 0.125, 0.125),
        third(0.125, 0.21875, 0.125);
    map.AddPoints({first, second, third});
    const Eigen::Vector3d midway(0.125, 0.125, 0.125);
    VoxelHashMap::NearestMemo memo;
    Eigen::Vector3d closest;
    double distance_m = 0.0;
    ASSERT_TRUE(map.ClosestNeighbour(midway, &closest, &distance_m, &memo));
    EXPECT_EQ(closest, first);
    EXPECT_EQ(distance_m, 0.0625);
    EXPECT_EQ(memo.margin, 0.0f);
    const Eigen::Vector3d nudged = midway + Eigen::Vector3d(1.0 / 1024.0, 0.0, 0.0);
    ASSERT_TRUE(map.ClosestNeighbour(nudged, &closest, &distance_m, &memo));
    EXPECT_EQ(closest, second);
}

// A remembered answer (VoxelHashMap::NearestMemo) must be the answer a fresh search gives, for
// queries that drift as ICP's do: many small moves that now and then cross a half-voxel border
// (a new set of 8 voxels) or bring another map point nearer than the remembered one. Most of
// the answers must come from the memo, or it saves nothing.
TEST(VoxelHashMapTest, RememberedNearestPointIsTheFreshSearchsAnswer) {
    const double voxel_m = 0.15;
    VoxelHashMap map(voxel_m, 1e9, 8, /*with_normals=*/true);
    std::mt19937 random(11);
    std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
    std::vector<Eigen::Vector3d> points(4000);
    for (Eigen::Vector3d& p : points)
        p = {coordinate(random), coordinate(random), coordinate(random)};
    map.AddPoints(points);
    std::normal_distribution<double> move(0.0, 1.0);
    int compared = 0, reused = 0;
    for (int walk = 0; walk < 300; ++walk) {
        Eigen::Vector3d q(0.8 * coordinate(random), 0.8 * coordinate(random),
                          0.8 * coordinate(random));
        VoxelHashMap::NearestMemo memo;
        for (int step = 0; step < 40; ++step) {
            // Steps of 0.3 mm to 3 cm: below and above the typical margins.
            const double size_m = step % 4 == 3 ? 0.03 : 3e-4 * (1 + step % 10);
            q += size_m * Eigen::Vector3d(move(random), move(random), move(random));
            Eigen::Vector3d fresh, remembered, fresh_normal, remembered_normal;
            double fresh_m = 0.0, remembered_m = 0.0;
            const bool fresh_found = map.ClosestSurface(q, &fresh, &fresh_normal, &fresh_m);
            const VoxelHashMap::NearestMemo before = memo;
            const bool remembered_found =
                map.ClosestSurface(q, &remembered, &remembered_normal, &remembered_m, &memo);
            ASSERT_EQ(fresh_found, remembered_found) << "walk " << walk << " step " << step;
            if (!fresh_found) continue;
            ASSERT_EQ(fresh, remembered) << "walk " << walk << " step " << step;
            ASSERT_EQ(fresh_normal, remembered_normal);
            ASSERT_NEAR(fresh_m, remembered_m, 1e-6);
            ++compared;
            reused += before.index >= 0 && memo.from == before.from;
        }
    }
    EXPECT_GT(compared, 10000);
    EXPECT_GT(reused, compared / 4) << reused << " of " << compared << " answers remembered";
}

// Eq. (3c) re-levels the odometry's map: every point moves with the correction, and the
// nearest-point searches (with normals) answer in the moved frame.
TEST(VoxelHashMapTest, TransformMovesEveryPointAndItsNormal) {
    VoxelHashMap map(0.15, 100.0, 1000, /*with_normals=*/true);
    std::mt19937 random(5);
    std::uniform_real_distribution<double> coordinate(-3.0, 3.0);
    std::vector<Eigen::Vector3d> points(4000);
    for (Eigen::Vector3d& p : points) p = {coordinate(random), coordinate(random), -2.0};
    map.AddPoints(points);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.4, -1.3, 0.07);
    map.Transform(T);
    EXPECT_EQ(map.Points().size(), points.size());
    const Eigen::Vector3d up = T.linear() * Eigen::Vector3d::UnitZ();  // the plane's normal
    int planar = 0;
    for (size_t i = 0; i < points.size(); i += 7) {
        Eigen::Vector3d closest, normal;
        double distance_m = 1.0;
        ASSERT_TRUE(map.ClosestSurface(T * points[i], &closest, &normal, &distance_m));
        EXPECT_LT(distance_m, 1e-5) << "point " << i;
        if (normal.norm() > 0.5) {
            ++planar;
            EXPECT_GT(std::abs(normal.dot(up)), 0.999) << "point " << i;
        }
    }
    EXPECT_GT(planar, 100);  // 161 of 572: voxels with too few points have no normal
}

// Far voxels go, each replaced by the last block: afterwards the map holds exactly the voxels
// whose first point is within max_distance_m of the origin (with their points), and every one of
// them is still found through the table.
TEST(VoxelHashMapTest, RemoveFarAwayKeepsExactlyTheNearVoxels) {
    const double voxel_m = 0.15, max_distance_m = 1.2;
    VoxelHashMap map(voxel_m, max_distance_m, 4);
    std::mt19937 random(3);
    std::uniform_real_distribution<double> coordinate(-2.0, 2.0);
    std::vector<Eigen::Vector3d> points(6000);
    for (Eigen::Vector3d& p : points)
        p = {coordinate(random), coordinate(random), coordinate(random)};
    map.AddPoints(points);
    // What must stay: per voxel the first 4 points, when the first is near the origin.
    const Eigen::Vector3d origin(0.3, -0.2, 0.1);
    std::map<std::tuple<int, int, int>, std::vector<Eigen::Vector3f>> voxels;
    for (const Eigen::Vector3d& p : points) {
        const Voxel v = ToVoxel(p, voxel_m);
        auto& members = voxels[{v.x(), v.y(), v.z()}];
        if (members.size() < 4) members.push_back(p.cast<float>());
    }
    std::vector<std::array<float, 3>> expected;
    for (const auto& [key, members] : voxels) {
        if ((members.front() - origin.cast<float>()).norm() > max_distance_m) continue;
        for (const Eigen::Vector3f& p : members) expected.push_back({p.x(), p.y(), p.z()});
    }
    ASSERT_GT(expected.size(), 500u);
    ASSERT_LT(expected.size(), points.size() / 2);
    map.RemoveFarAway(origin);
    std::vector<std::array<float, 3>> kept;
    for (const Eigen::Vector3d& p : map.Points()) {
        const Eigen::Vector3f f = p.cast<float>();
        kept.push_back({f.x(), f.y(), f.z()});
        Eigen::Vector3d closest;
        double distance_m = 1.0;
        ASSERT_TRUE(map.ClosestNeighbour(p, &closest, &distance_m));
        EXPECT_EQ(distance_m, 0.0);
    }
    std::sort(expected.begin(), expected.end());
    std::sort(kept.begin(), kept.end());
    EXPECT_EQ(kept, expected);
    // A removed voxel is not found any more.
    for (const auto& [key, members] : voxels) {
        if ((members.front() - origin.cast<float>()).norm() <= max_distance_m + 0.5) continue;
        Eigen::Vector3d closest;
        double distance_m = 0.0;
        EXPECT_FALSE(map.ClosestNeighbour(members.front().cast<double>(), &closest, &distance_m));
    }
}

// A walk that adds points around the sonar and drops the far voxels at every step, as the
// odometry does: the table loses each removed voxel in place (no rebuild), so after every step
// each kept voxel must still be found through it and every dropped one must not. Dense enough
// (0.05 m voxels, ~30 % of the table in use) that probe chains cross the removed slots.
TEST(VoxelHashMapTest, RemovingVoxelsAtEveryStepKeepsTheTableConsistent) {
    const double voxel_m = 0.05, max_distance_m = 1.0;
    VoxelHashMap map(voxel_m, max_distance_m, 1);
    std::mt19937 random(13);
    std::uniform_real_distribution<double> coordinate(-1.2, 1.2);
    std::map<std::tuple<int, int, int>, Eigen::Vector3f> model;  // voxel -> its one point
    size_t removed_total = 0;
    for (int step = 0; step < 40; ++step) {
        const Eigen::Vector3d origin(0.05 * step, 0.02 * step, 0.0);
        std::vector<Eigen::Vector3d> points(1500);
        for (Eigen::Vector3d& p : points) {
            p = origin +
                Eigen::Vector3d(coordinate(random), coordinate(random), coordinate(random));
            const Voxel v = ToVoxel(p, voxel_m);
            model.emplace(std::make_tuple(v.x(), v.y(), v.z()), p.cast<float>());
        }
        map.AddPoints(points);
        map.RemoveFarAway(origin);
        std::vector<Eigen::Vector3f> dropped;
        for (auto it = model.begin(); it != model.end();) {
            if ((it->second - origin.cast<float>()).norm() <= max_distance_m) {
                ++it;
                continue;
            }
            dropped.push_back(it->second);
            it = model.erase(it);
        }
        removed_total += dropped.size();
        ASSERT_EQ(map.Points().size(), model.size()) << "step " << step;
        for (const auto& [key, point] : model) {
            Eigen::Vector3d closest;
            double distance_m = 1.0;
            ASSERT_TRUE(map.ClosestNeighbour(point.cast<double>(), &closest, &distance_m))
                << "step " << step;
            ASSERT_EQ(distance_m, 0.0) << "step " << step;
        }
        for (const Eigen::Vector3f& point : dropped) {
            // Its own voxel is gone; a neighbour's point may still be within reach, never at 0.
            Eigen::Vector3d closest;
            double distance_m = 1.0;
            if (map.ClosestNeighbour(point.cast<double>(), &closest, &distance_m)) {
                ASSERT_GT(distance_m, 0.0) << "step " << step;
            }
        }
    }
    EXPECT_GT(removed_total, 20000u);
}

// The first point of every voxel of voxel_m / 2, in input order, negative coordinates included.
TEST(PreprocessTest, VoxelDownsampleKeepsTheFirstPointOfEachVoxelInOrder) {
    std::mt19937 random(9);
    std::uniform_real_distribution<double> coordinate(-3.0, 3.0);
    std::vector<Eigen::Vector3d> points(20000);
    for (Eigen::Vector3d& p : points)
        p = {coordinate(random), coordinate(random), coordinate(random) * 0.1};
    std::set<std::tuple<int, int, int>> seen;
    std::vector<Eigen::Vector3d> expected;
    for (const Eigen::Vector3d& p : points) {
        const Voxel v = ToVoxel(p, 0.2);
        if (seen.insert({v.x(), v.y(), v.z()}).second) expected.push_back(p);
    }
    ASSERT_LT(expected.size(), points.size());
    const std::vector<Eigen::Vector3d> kept = VoxelDownsample(points, 0.2);
    ASSERT_EQ(kept.size(), expected.size());
    for (size_t i = 0; i < kept.size(); ++i) ASSERT_EQ(kept[i], expected[i]) << "point " << i;
    EXPECT_TRUE(VoxelDownsample({}, 0.2).empty());
}

TEST(AdaptiveThresholdTest, ShrinksAsMotionGetsPredictable) {
    AdaptiveThresholdConfig config;
    AdaptiveThreshold threshold(config, 15.0);
    EXPECT_DOUBLE_EQ(threshold.ThresholdM(), config.initial_threshold_m);
    // A few badly predicted scans (0.3 m off): sigma grows to ~0.3 m.
    Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
    bad.translation().x() = 0.3;
    for (int i = 0; i < 5; ++i) threshold.UpdateModelDeviation(bad);
    const double after_bad = threshold.ThresholdM();
    EXPECT_NEAR(after_bad, 0.3, 1e-9);
    // Then many well predicted ones (2 cm, 0.05 deg): sigma falls monotonically.
    Eigen::Isometry3d good = Eigen::Isometry3d::Identity();
    good.translation().y() = 0.02;
    good.linear() =
        Eigen::AngleAxisd(0.05 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    double previous = after_bad;
    for (int i = 0; i < 200; ++i) {
        threshold.UpdateModelDeviation(good);
        EXPECT_LE(threshold.ThresholdM(), previous);
        previous = threshold.ThresholdM();
    }
    EXPECT_LT(threshold.ThresholdM(), 0.5 * after_bad);
    // Deviations below min_motion_m leave it unchanged.
    const double before = threshold.ThresholdM();
    threshold.UpdateModelDeviation(Eigen::Isometry3d::Identity());
    EXPECT_DOUBLE_EQ(threshold.ThresholdM(), before);
}

// Eq. (3c): the predicted pose as a soft constraint. Scan b of the chamber, registered
// point-to-plane against scan a, lands on its pose T_world_b (to 0.05 deg / 2 mm); the
// prediction is 0.5 deg off in yaw (about the world's vertical, as the VIO's heading drifts)
// and 3 cm off sideways. Without weight the registration lands on the scan's pose; with an
// overwhelming one on the prediction; in between, each heavier weight lands clearly nearer the
// prediction (by a fifth at least), in rotation and translation separately. A sign error in r_R or
// r_t, or a Jacobian turned the wrong way, pushes the result away from the prediction. (Each
// weight holds only its own part: held in rotation alone, the scan shifts the position to fit.)
TEST(RegistrationTest, TheMotionPriorPullsTowardsThePredictionByItsWeight) {
    const Eigen::Isometry3d T_world_a = ChamberStartPose();
    const Eigen::Isometry3d T_world_b =
        T_world_a * Eigen::Translation3d(kSteps[0].translation_m);  // a step without a turn
    const TwoScans scans = RenderTwoScans(T_world_a, T_world_b);
    const VoxelHashMap map = MapOfScan(scans.a, T_world_a, /*with_normals=*/true);
    RegistrationConfig registration = OdometryConfig{}.registration;
    registration.point_to_plane = true;  // lands on the scan's pose (RecoversKnownRigidMotion...)
    registration.max_iterations = 100;
    registration.convergence_step = 1e-7;

    // The prediction: turned 0.5 deg about the world's z at the sonar, moved 3 cm along world y.
    Eigen::Isometry3d T_pred = T_world_b;
    T_pred.linear() =
        Eigen::AngleAxisd(0.5 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * T_world_b.linear();
    T_pred.translation() += Eigen::Vector3d(0.0, 0.03, 0.0);
    struct Landing {
        double from_prediction_deg, from_scan_deg, from_prediction_m, from_scan_m;
    };
    const auto land = [&](double rotation_weight, double translation_weight) {
        RegistrationAiding aiding;
        aiding.motion = MotionPriorObservation{T_pred, translation_weight, rotation_weight};
        const RegistrationResult result =
            RegisterScan(scans.b, map, T_pred, 0.15, 0.05 / 3.0, registration, aiding);
        EXPECT_TRUE(result.converged);
        const Eigen::Isometry3d to_pred = T_pred.inverse() * result.T_world_sonar;
        const Eigen::Isometry3d to_scan = T_world_b.inverse() * result.T_world_sonar;
        return Landing{AngleDeg(to_pred), AngleDeg(to_scan),
                       (result.T_world_sonar.translation() - T_pred.translation()).norm(),
                       (result.T_world_sonar.translation() - T_world_b.translation()).norm()};
    };
    const Landing free = land(0.0, 0.0);
    EXPECT_LT(free.from_scan_deg, 0.05);
    EXPECT_LT(free.from_scan_m, 0.002);
    const Landing held = land(1e12, 1e12);
    EXPECT_LT(held.from_prediction_deg, 1e-3);
    EXPECT_LT(held.from_prediction_m, 1e-4);

    // Rotation weight alone: the yaw moves towards the prediction step by step.
    double previous_deg = free.from_prediction_deg;
    for (const double weight : {1e4, 1e5, 1e6, 1e7}) {
        const Landing l = land(weight, 0.0);
        EXPECT_LT(l.from_prediction_deg, 0.8 * previous_deg) << "rotation weight " << weight;
        previous_deg = l.from_prediction_deg;
    }
    EXPECT_LT(previous_deg, 0.01) << "1e7 outweighs the chamber's yaw evidence";
    // Translation weight alone: the position moves towards the prediction.
    double previous_m = free.from_prediction_m;
    for (const double weight : {1e3, 1e4, 1e5, 1e6}) {
        const Landing l = land(0.0, weight);
        EXPECT_LT(l.from_prediction_m, 0.8 * previous_m) << "translation weight " << weight;
        previous_m = l.from_prediction_m;
    }
    EXPECT_LT(previous_m, 0.001);
}

TEST(RegistrationTest, ExpSe3IsAProperRigidMotion) {
    Eigen::Matrix<double, 6, 1> dx;
    dx << 0.3, -0.2, 0.1, 0.4, -0.1, 0.7;
    const Eigen::Isometry3d T = ExpSe3(dx);
    EXPECT_TRUE(IsValidPose(T));
    EXPECT_NEAR(Eigen::AngleAxisd(T.rotation()).angle(), dx.tail<3>().norm(), 1e-12);
}

}  // namespace
}  // namespace sonarmap::frontend
