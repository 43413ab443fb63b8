#include "backend/loop_closure.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <tuple>

#include "backend/surfel_icp.hpp"
#include "core/raycaster.hpp"
#include "sim/scene.hpp"
#include "sim/sonar_simulator.hpp"

namespace sonarmap::backend {
namespace {

Eigen::Isometry3d Perturb(const Eigen::Isometry3d& T, const Eigen::Vector3d& dp, double yaw_deg) {
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    delta.linear() =
        Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    delta.translation() = dp;
    return T * delta;
}

// Keyframes rendered from the true cave route: 21 on the way in (every 2 s around t = 150 s),
// and one on the way out at the place of the 11th.
class LoopClosureTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        sim::SceneOptions options;
        options.seed = 1;
        auto built = sim::BuildScene("cave_loop", options);
        ASSERT_TRUE(built.ok());
        scene_ = new sim::Scene(std::move(built).value());
        raycaster_ = new Raycaster;
        std::vector<sim::Material> materials;
        for (const auto& part : scene_->parts) {
            ASSERT_TRUE(raycaster_->AddMesh(part.mesh).ok());
            materials.push_back(sim::GetMaterial(part.material_id));
        }
        ASSERT_TRUE(raycaster_->Commit().ok());
        simulator_ = new sim::SonarSimulator(SensorModel{}, *raycaster_, materials, {});
    }
    static void TearDownTestSuite() {
        delete simulator_;
        delete raycaster_;
        delete scene_;
    }

    frontend::Keyframe Render(const Eigen::Isometry3d& T_world_sonar, double stamp_s, int key) {
        const sim::SonarFrame frame = simulator_->Render(T_world_sonar, key);
        frontend::Keyframe keyframe;
        keyframe.stamp_s = stamp_s;
        keyframe.T_world_sonar = T_world_sonar;
        keyframe.points_sonar = RangeImageToPoints(frame.range, SensorModel{});
        return keyframe;
    }

    // The 21 inbound keyframes (every 2 s from t = 150 s), their true poses, estimates = truth.
    void RenderInbound(std::vector<frontend::Keyframe>* keyframes,
                       std::vector<Eigen::Isometry3d>* truth,
                       std::vector<Eigen::Isometry3d>* estimate) {
        for (int i = 0; i <= 20; ++i) {
            const double t = 150.0 + 2.0 * i;
            truth->push_back(*scene_->T_world_sonar.Interpolate(t));
            keyframes->push_back(Render(truth->back(), t, i));
            estimate->push_back(truth->back());
        }
    }

    // RenderInbound() and each keyframe's path length (0.7 m apart).
    struct Inbound {
        std::vector<frontend::Keyframe> keyframes;
        std::vector<Eigen::Isometry3d> truth, estimate;
        std::vector<double> path_m;
    };
    Inbound RenderInboundWithPath() {
        Inbound in;
        RenderInbound(&in.keyframes, &in.truth, &in.estimate);
        for (size_t i = 0; i < in.keyframes.size(); ++i) in.path_m.push_back(0.7 * i);
        return in;
    }

    // The pose on the way out closest to `p_world`.
    Eigen::Isometry3d ReturnPoseNear(const Eigen::Vector3d& p_world, double after_s) const {
        double best = 1e9;
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        for (const StampedPose& s : scene_->T_world_sonar.poses()) {
            if (s.stamp_s < after_s) continue;
            const double d = (s.pose.translation() - p_world).norm();
            if (d < best) best = d, pose = s.pose;
        }
        return pose;
    }

    static sim::Scene* scene_;
    static Raycaster* raycaster_;
    static sim::SonarSimulator* simulator_;
};

sim::Scene* LoopClosureTest::scene_ = nullptr;
Raycaster* LoopClosureTest::raycaster_ = nullptr;
sim::SonarSimulator* LoopClosureTest::simulator_ = nullptr;

TEST_F(LoopClosureTest, RecoversTheRelativePoseOfARevisitAndRejectsAWrongPlace) {
    std::vector<frontend::Keyframe> keyframes;
    std::vector<Eigen::Isometry3d> truth, estimate;
    RenderInbound(&keyframes, &truth, &estimate);
    // The revisit: on the way back (after the turn at ~470 s), near keyframe 10, turned round.
    const Eigen::Isometry3d revisit = ReturnPoseNear(truth[10].translation(), 500.0);
    ASSERT_LT((revisit.translation() - truth[10].translation()).norm(), 1.0);
    keyframes.push_back(Render(revisit, 900.0, 99));
    // Its estimate has drifted by 0.7 m and 4 deg.
    estimate.push_back(Perturb(revisit, {0.5, -0.4, 0.3}, 4.0));
    const int query = 21;

    LoopClosureConfig config;
    config.min_keyframe_gap = 1;
    const LoopCloser closer(config);
    // The revisit looks the other way along the tunnel: register against whichever inbound
    // keyframe's submap is nearest, as the detector would.
    const LoopCandidate good = closer.Verify(keyframes, estimate, 700.0, query, 10);
    EXPECT_TRUE(good.accepted) << good.reason << " inliers " << good.inlier_ratio << " overlap "
                               << good.overlap;
    const Eigen::Isometry3d true_relative = truth[10].inverse() * revisit;
    const Eigen::Isometry3d error = true_relative.inverse() * good.T_target_query;
    // Well inside what counts as a true loop (0.5 m / 2 deg).
    EXPECT_LT(error.translation().norm(), 0.05);
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 1.5);

    // A wrong place: the query claims to be at keyframe 10 but was really 40 m further in.
    const Eigen::Isometry3d elsewhere = *scene_->T_world_sonar.Interpolate(280.0);
    ASSERT_GT((elsewhere.translation() - truth[10].translation()).norm(), 25.0);
    keyframes[query] = Render(elsewhere, 900.0, 98);
    estimate[query] = Perturb(truth[10], {0.3, 0.0, 0.0}, 2.0);
    const LoopCandidate wrong = closer.Verify(keyframes, estimate, 700.0, query, 10);
    EXPECT_FALSE(wrong.accepted) << "inliers " << wrong.inlier_ratio << " overlap "
                                 << wrong.overlap;
}

// Tilt of `T` (the angle between the up vectors it maps): 0 for a pure yaw and translation.
double TiltDeg(const Eigen::Isometry3d& T) {
    const Eigen::Vector3d up = T.linear().transpose() * Eigen::Vector3d::UnitZ();
    return std::acos(std::clamp(up.z(), -1.0, 1.0)) * 180.0 / M_PI;
}

// With gravity-aligned keyframes (fusion), the verified loop keeps the keyframes' relative
// tilt: its rotation error is then only about the vertical. The revisit's estimate has
// drifted in yaw and position, not in tilt, as the VIO's would.
TEST_F(LoopClosureTest, GravityAlignedKeyframesKeepTheLoopsTilt) {
    std::vector<frontend::Keyframe> keyframes;
    std::vector<Eigen::Isometry3d> truth, estimate;
    RenderInbound(&keyframes, &truth, &estimate);
    const Eigen::Isometry3d revisit = ReturnPoseNear(truth[10].translation(), 500.0);
    keyframes.push_back(Render(revisit, 900.0, 99));
    Eigen::Isometry3d drifted = revisit;
    drifted.translation() += Eigen::Vector3d(0.5, -0.4, 0.3);
    drifted.linear() =
        Eigen::AngleAxisd(4.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * revisit.linear();
    estimate.push_back(drifted);
    const Eigen::Isometry3d true_relative = truth[10].inverse() * revisit;

    LoopClosureConfig config;
    config.min_keyframe_gap = 1;
    const LoopCandidate free = LoopCloser(config).Verify(keyframes, estimate, 700.0, 21, 10);
    config.gravity_aligned_keyframes = true;
    const LoopCandidate aligned = LoopCloser(config).Verify(keyframes, estimate, 700.0, 21, 10);
    ASSERT_TRUE(aligned.accepted) << aligned.reason;
    const double free_tilt = TiltDeg(true_relative.inverse() * free.T_target_query);
    const double aligned_tilt = TiltDeg(true_relative.inverse() * aligned.T_target_query);
    EXPECT_LT(aligned_tilt, 0.02) << "without gravity: " << free_tilt << " deg";
    const Eigen::Isometry3d error = true_relative.inverse() * aligned.T_target_query;
    EXPECT_LT(error.translation().norm(), 0.05);
}

// Without gravity (sonar-only keyframes) the match's weakest direction is roll about the
// tunnel: revisits that start at the truth (plus 0.3 m / 2 deg of drift) end off by what the
// 0.25 m surfel normals leave. The last, 0.125 m stage without gravity halves that (cave700_s1
// Sonar PGO: false loops 24 -> 9 of 55, docs/benchmarks.md); with gravity it is not run.
TEST_F(LoopClosureTest, AFinerLastStageSettlesTheRollOfASonarOnlyLoop) {
    std::vector<frontend::Keyframe> keyframes;
    std::vector<Eigen::Isometry3d> truth, estimate;
    RenderInbound(&keyframes, &truth, &estimate);
    LoopClosureConfig config;  // gravity_aligned_keyframes false: sonar-only keyframes
    config.min_keyframe_gap = 1;
    ASSERT_GT(config.no_gravity_final_voxel_m, 0.0);
    LoopClosureConfig two_stages = config;
    two_stages.no_gravity_final_voxel_m = 0.0;
    double error_deg[2] = {0.0, 0.0}, worst_deg = 0.0;
    int revisits = 0;
    for (int target = 6; target <= 14; target += 2) {
        const Eigen::Isometry3d revisit = ReturnPoseNear(truth[target].translation(), 500.0);
        keyframes.push_back(Render(revisit, 900.0, 100 + target));
        estimate.push_back(Perturb(revisit, {0.2, -0.2, 0.1}, 2.0));
        const int query = static_cast<int>(keyframes.size()) - 1;
        const Eigen::Isometry3d true_relative = truth[target].inverse() * revisit;
        for (int k = 0; k < 2; ++k) {
            const LoopCandidate loop = LoopCloser(k == 0 ? config : two_stages)
                                           .Verify(keyframes, estimate, 700.0, query, target);
            const Eigen::Isometry3d error = true_relative.inverse() * loop.T_target_query;
            const double deg = Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI;
            error_deg[k] += deg / 5.0;
            if (k == 0) worst_deg = std::max(worst_deg, deg);
        }
        if (target == 10) {  // with gravity the final stage is not run: the same answer
            LoopClosureConfig gravity = config, gravity_two = two_stages;
            gravity.gravity_aligned_keyframes = gravity_two.gravity_aligned_keyframes = true;
            const LoopCandidate a =
                LoopCloser(gravity).Verify(keyframes, estimate, 700.0, query, 10);
            const LoopCandidate b =
                LoopCloser(gravity_two).Verify(keyframes, estimate, 700.0, query, 10);
            EXPECT_TRUE(a.T_target_query.isApprox(b.T_target_query, 0.0));
            EXPECT_EQ(a.iterations, b.iterations);
        }
        keyframes.pop_back();
        estimate.pop_back();
        ++revisits;
    }
    ASSERT_EQ(revisits, 5);
    std::printf("mean rotation error: three stages %.3f deg (worst %.3f), two stages %.3f deg\n",
                error_deg[0], worst_deg, error_deg[1]);
    EXPECT_LT(error_deg[0], 0.7 * error_deg[1]);
    EXPECT_LT(worst_deg, 1.0);
}

TEST_F(LoopClosureTest, DetectionSkipsRecentKeyframesAndClosesARegionOnce) {
    const Inbound in = RenderInboundWithPath();
    const auto& [keyframes, estimate, path] = std::tie(in.keyframes, in.estimate, in.path_m);
    LoopClosureConfig config;
    config.min_keyframe_gap = 5;
    config.min_time_gap_s = 0.0;
    config.hold_lone_loops_without_gravity = false;  // judged alone (holding: the next test)
    // This loop starts at the true pose, and two forward-looking scans 3.5 m apart pin its roll
    // weakly: with the default threshold the match follows the roll to 2.1 deg off; at 3e-3 it
    // keeps the start's (what the check below is about). The pipeline's starts are the
    // sonar-only odometry's, 2-6 deg off in roll, and there the default is the better one
    // (WithoutGravityADegenerateRollIsTurnedBack, docs/benchmarks.md "Session 32").
    config.no_gravity_degenerate_ratio = 3e-3;
    LoopCloser closer(config);
    // Keyframe 3 has no keyframe 5 older: nothing to try.
    EXPECT_TRUE(closer.Process(keyframes, estimate, path, 3).empty());
    // Keyframe 20 is 14 m from keyframe 0: out of the 8 m radius, near 15 (5 older).
    const auto tried = closer.Process(keyframes, estimate, path, 20);
    ASSERT_FALSE(tried.empty());
    for (const LoopCandidate& c : tried) {
        EXPECT_LE(c.target, 15);
        EXPECT_LE(c.distance_m, config.search_radius_m);
        EXPECT_GT(c.verify_s, 0.0) << "each tried candidate carries its verification time";
    }
    ASSERT_TRUE(tried.back().accepted) << tried.back().reason;
    // The estimates are the truth here: the verified pose must stay a true loop (the issue's
    // bar for a false one is 0.5 m / 2 deg). Measured: 0.11 m, along the tunnel axis, where
    // two forward-looking scans 3.5 m apart constrain the pose least.
    const LoopCandidate& loop = tried.back();
    const Eigen::Isometry3d error =
        (estimate[loop.target].inverse() * estimate[20]).inverse() * loop.T_target_query;
    EXPECT_LT(error.translation().norm(), 0.25);
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 1.0);
    // Its neighbour in the same region is not tried again.
    EXPECT_TRUE(closer.Process(keyframes, estimate, path, 19).empty());
}

// With gravity a region holds more loops where they agree closely (dense_region_keyframes).
// Inbound keyframes 0.7 m apart, estimates = truth, loops 5 keyframes back along the tunnel:
// - after the loop of keyframe 19, keyframe 18 (within 2) is not tried, and keyframe 14 (5 away,
//   within the region) is, and kept: it agrees with 19's to 0.084 m / 0.07 deg;
// - had 19's loop been 0.3 m off, the same match would be rejected;
// - after 20's loop, every match of keyframe 17 disagrees with it; one of them passes every
//   other test but is 0.53 m / 4 deg off the truth: a false loop the rule keeps out;
// - with densifying off the region stays closed.
TEST_F(LoopClosureTest, WithGravityARegionTakesASecondLoopThatAgreesClosely) {
    const Inbound in = RenderInboundWithPath();
    const auto& [keyframes, estimate, path] = std::tie(in.keyframes, in.estimate, in.path_m);
    LoopClosureConfig config;
    config.min_keyframe_gap = 5;
    config.min_time_gap_s = 0.0;
    config.gravity_aligned_keyframes = true;
    // Query and target on one pass: a query window would hold the target's own neighbourhood.
    config.query_window_keyframes = 0;
    const auto accepted = [](const std::vector<LoopCandidate>& tried) {
        return std::count_if(tried.begin(), tried.end(),
                             [](const LoopCandidate& c) { return c.accepted; });
    };

    LoopCloser closer(config);
    const auto first = closer.Process(keyframes, estimate, path, 19);
    ASSERT_FALSE(first.empty());
    ASSERT_TRUE(first.back().accepted) << first.back().reason;
    EXPECT_TRUE(closer.Process(keyframes, estimate, path, 18).empty());
    const auto second = closer.Process(keyframes, estimate, path, 14);
    ASSERT_FALSE(second.empty());
    EXPECT_TRUE(second.back().accepted) << second.back().reason;

    LoopCloser misled(config);
    Eigen::Isometry3d off = first.back().T_target_query;
    off.translation() += off.linear() * Eigen::Vector3d(0.0, 0.3, 0.0);
    misled.Remember({19, first.back().target, off});
    const auto rejected = misled.Process(keyframes, estimate, path, 14);
    ASSERT_FALSE(rejected.empty());
    EXPECT_EQ(accepted(rejected), 0);
    EXPECT_NE(rejected.front().reason.find("a second loop of its region must agree"),
              std::string::npos)
        << rejected.front().reason;

    LoopCloser after20(config);
    ASSERT_EQ(accepted(after20.Process(keyframes, estimate, path, 20)), 1);
    const auto seventeen = after20.Process(keyframes, estimate, path, 17);
    EXPECT_EQ(accepted(seventeen), 0);
    bool kept_out = false;
    for (const LoopCandidate& c : seventeen) {
        if (c.reason.find("a second loop of its region") == std::string::npos) continue;
        const Eigen::Isometry3d e =
            (estimate[c.target].inverse() * estimate[c.query]).inverse() * c.T_target_query;
        kept_out |= e.translation().norm() > 0.5 ||
                    Eigen::AngleAxisd(e.linear()).angle() * 180.0 / M_PI > 2.0;
    }
    EXPECT_TRUE(kept_out) << "no false match among those the rule rejected";

    config.dense_region_keyframes = 0;
    LoopCloser sparse(config);
    ASSERT_EQ(accepted(sparse.Process(keyframes, estimate, path, 19)), 1);
    EXPECT_TRUE(sparse.Process(keyframes, estimate, path, 14).empty());
}

// A corridor 4 m wide along x (walls y = +-2 m, floor z = -1.5 m, no ends in view) with two
// pillars (x = -2.2 and 2.8 m, when `pillars`): the points within 10 m of the sonar at
// T_world_sonar, in its frame.
std::vector<Eigen::Vector3f> CorridorView(const Eigen::Isometry3d& T_world_sonar, bool pillars) {
    std::vector<Eigen::Vector3d> world;
    // 0.1 m apart: every 0.25 m surfel voxel of a wall holds two rows and columns at least.
    for (double x = -15.0; x <= 15.0; x += 0.1) {
        for (double a = -2.0; a <= 2.0; a += 0.1) {
            world.emplace_back(x, a, -1.5);                 // floor
            if (a >= -1.5) world.emplace_back(x, 2.0, a);   // left wall
            if (a >= -1.5) world.emplace_back(x, -2.0, a);  // right wall
        }
    }
    for (const double x0 : {2.8, -2.2}) {
        if (!pillars) break;
        for (double z = -1.5; z <= 1.5; z += 0.05) {
            for (double a = 0.0; a <= 0.4; a += 0.05) {
                world.emplace_back(x0 + a, 1.2, z);
                world.emplace_back(x0 + a, 1.6, z);
                world.emplace_back(x0, 1.2 + a, z);
                world.emplace_back(x0 + 0.4, 1.2 + a, z);
            }
        }
    }
    std::vector<Eigen::Vector3f> points;
    const Eigen::Isometry3d T_sonar_world = T_world_sonar.inverse();
    for (const Eigen::Vector3d& p : world) {
        if ((p - T_world_sonar.translation()).norm() <= 10.0) {
            points.push_back((T_sonar_world * p).cast<float>());
        }
    }
    return points;
}

// The query window (query_window_keyframes): a query keyframe that saw only the corridor's
// walls could slide along it, and is rejected as degenerate; its neighbours on the same pass
// saw the pillars, and with them the match is pinned. The target pass: keyframes 0-20, 1 m
// apart along the axis; the query pass: keyframes 21-25, 0.5 m apart and 0.3 m to the side, the
// query (23) with the pillars hidden, the pass's estimate off by 0.2 m along the axis and 1 deg.
TEST(LoopQueryWindowTest, NeighboursOfTheQueryPinAMatchItCouldNotPinAlone) {
    std::vector<frontend::Keyframe> keyframes;
    std::vector<Eigen::Isometry3d> truth, estimate;
    const auto add = [&](const Eigen::Vector3d& p, bool pillars) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.translation() = p;
        frontend::Keyframe keyframe;
        keyframe.stamp_s = static_cast<double>(keyframes.size());
        keyframe.T_world_sonar = T;
        keyframe.points_sonar = CorridorView(T, pillars);
        keyframes.push_back(std::move(keyframe));
        truth.push_back(T);
    };
    for (int i = 0; i <= 20; ++i) add({-10.0 + i, 0.0, 0.0}, true);
    for (int j = 21; j <= 25; ++j) add({0.5 + 0.5 * (j - 23), 0.3, 0.0}, j != 23);
    Eigen::Isometry3d drift = Eigen::Isometry3d::Identity();
    drift.linear() = Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    drift.translation() << 0.2, 0.0, 0.0;
    for (size_t k = 0; k < truth.size(); ++k)
        estimate.push_back(k > 20 ? drift * truth[k] : truth[k]);
    const int query = 23, target = 10;
    const Eigen::Isometry3d true_relative = truth[target].inverse() * truth[query];
    LoopClosureConfig config;
    config.min_keyframe_gap = 3;  // keyframes 21-25 stay out of the target's submap (0-20)
    config.gravity_aligned_keyframes = true;
    config.query_window_keyframes = 0;
    ASSERT_TRUE(config.IsValid(nullptr));
    const LoopCandidate alone = LoopCloser(config).Verify(keyframes, estimate, 10.0, query, target);
    EXPECT_FALSE(alone.accepted) << alone.constraint_ratio;
    EXPECT_NE(alone.reason.find("could slide"), std::string::npos) << alone.reason;

    config.query_window_keyframes = 2;
    ASSERT_TRUE(config.IsValid(nullptr));
    const LoopCandidate pinned =
        LoopCloser(config).Verify(keyframes, estimate, 10.0, query, target);
    ASSERT_TRUE(pinned.accepted) << pinned.reason;
    const Eigen::Isometry3d error = true_relative.inverse() * pinned.T_target_query;
    EXPECT_LT(error.translation().norm(), 0.02);
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.1);
    EXPECT_GT(pinned.inlier_ratio, 0.95);

    // Without gravity the window is not used: the match is the query's alone.
    config.gravity_aligned_keyframes = false;
    EXPECT_EQ(config.QueryWindow(), 0);
    const LoopCandidate sonar_only =
        LoopCloser(config).Verify(keyframes, estimate, 10.0, query, target);
    config.query_window_keyframes = 0;
    const LoopCandidate sonar_only_alone =
        LoopCloser(config).Verify(keyframes, estimate, 10.0, query, target);
    EXPECT_EQ(sonar_only.reason, sonar_only_alone.reason);
    EXPECT_TRUE(sonar_only.T_target_query.isApprox(sonar_only_alone.T_target_query));

    // The window must stay out of the target's submap.
    config.query_window_keyframes = 3;
    std::string why;
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("below min_keyframe_gap"), std::string::npos) << why;
}

// A rippled seabed with a row of pilings down the middle. Passes
// in opposite directions on either side of the row each see the pilings' halves that face them.
// Nearest points pair one half with the other, and the match slides across the row; with
// the surface-consistent refinement (refine_surfaces) a point pairs only with a surface seen from
// its own side, and the loop lands nearer the truth, less sure across the row.
std::vector<Eigen::Vector3f> PierView(const Eigen::Isometry3d& T_world_sonar) {
    struct Point {
        Eigen::Vector3d p, n;  // n: the side that faces the water
    };
    std::vector<Point> world;
    // A seabed rippled mostly across the row, seen from above by both passes.
    const auto seabed = [](double x, double y) {
        return -3.0 + 0.03 * std::sin(x / 1.5) + 0.1 * std::sin(y / 1.3 + 0.2 * x);
    };
    for (double x = -12.0; x <= 12.0; x += 0.1) {
        for (double y = -3.5; y <= 3.5; y += 0.1) {
            const Eigen::Vector3d n(
                -0.03 / 1.5 * std::cos(x / 1.5) - 0.02 * std::cos(y / 1.3 + 0.2 * x),
                -0.1 / 1.3 * std::cos(y / 1.3 + 0.2 * x), 1.0);
            world.push_back({{x, y, seabed(x, y)}, n.normalized()});
        }
    }
    for (double x0 = -8.0; x0 <= 8.0; x0 += 2.0) {
        for (double a = 0.0; a < 2.0 * M_PI; a += M_PI / 36.0) {
            const Eigen::Vector3d n(std::cos(a), std::sin(a), 0.0);
            const Eigen::Vector3d foot = Eigen::Vector3d(x0, 0.0, 0.0) + 0.2 * n;
            for (double z = seabed(foot.x(), foot.y()); z <= 1.0; z += 0.05) {
                world.push_back({Eigen::Vector3d(foot.x(), foot.y(), z), n});
            }
        }
    }
    const Eigen::Vector3d eye = T_world_sonar.translation();
    const Eigen::Vector3d ahead = T_world_sonar.linear().col(0);
    std::vector<Eigen::Vector3f> points;
    const Eigen::Isometry3d T_sonar_world = T_world_sonar.inverse();
    for (const Point& w : world) {
        const Eigen::Vector3d to_eye = eye - w.p;
        const double range = to_eye.norm();
        if (range > 10.0 || w.n.dot(to_eye) <= 0.0) continue;  // out of range, or its back
        if (-to_eye.dot(ahead) < std::cos(M_PI / 3.0) * range) continue;  // outside a 120 deg cone
        points.push_back((T_sonar_world * w.p).cast<float>());
    }
    return points;
}

TEST(LoopSurfaceGateTest, PairsOnlySurfacesSeenFromTheSameSide) {
    std::vector<frontend::Keyframe> keyframes;
    std::vector<Eigen::Isometry3d> truth, estimate;
    const auto add = [&](double x, double y, double yaw_deg) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() =
            Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        T.translation() << x, y, 0.0;
        frontend::Keyframe keyframe;
        keyframe.stamp_s = static_cast<double>(keyframes.size());
        keyframe.T_world_sonar = T;
        keyframe.points_sonar = PierView(T);
        keyframes.push_back(std::move(keyframe));
        truth.push_back(T);
    };
    // The target pass along y = -2.5 heading +x, looking across the row (+y); the query pass
    // back along y = +2.5 heading -x, looking -y. Its estimate is 0.15 m and 1 deg off.
    for (int i = 0; i <= 20; ++i) add(-10.0 + i, -2.5, 90.0);
    for (int j = 21; j <= 41; ++j) add(10.0 - (j - 21), 2.5, -90.0);
    const Eigen::Isometry3d drift = Perturb(Eigen::Isometry3d::Identity(), {0.1, 0.1, 0.05}, 1.0);
    for (size_t k = 0; k < truth.size(); ++k)
        estimate.push_back(k > 20 ? drift * truth[k] : truth[k]);
    const int query = 31, target = 10;  // both at x = 0
    const Eigen::Isometry3d true_relative = truth[target].inverse() * truth[query];
    LoopClosureConfig config;
    config.min_keyframe_gap = 3;
    config.query_window_keyframes = 2;
    config.gravity_aligned_keyframes = true;
    ASSERT_TRUE(config.IsValid(nullptr));
    const LoopCandidate nearest =
        LoopCloser(config).Verify(keyframes, estimate, 20.0, query, target);
    config.refine_surfaces = true;
    const LoopCandidate refined =
        LoopCloser(config).Verify(keyframes, estimate, 20.0, query, target);
    ASSERT_TRUE(nearest.accepted) << nearest.reason;
    EXPECT_FALSE(nearest.refined);
    ASSERT_TRUE(refined.accepted) << refined.reason;
    ASSERT_TRUE(refined.refined) << refined.reason;
    EXPECT_EQ(refined.reason, "accepted (surface-consistent pose)");
    // The match with all pairs decides: the same acceptance figures.
    EXPECT_EQ(refined.inlier_ratio, nearest.inlier_ratio);
    EXPECT_EQ(refined.overlap, nearest.overlap);
    // The far faces pull the passes together: the error lies across the row, which is the
    // query's x (it looks at the row, world -y). The refinement takes most of it out.
    const Eigen::Vector3d e = (true_relative.inverse() * nearest.T_target_query).translation();
    EXPECT_GT(std::abs(e.x()), 0.015);
    const Eigen::Isometry3d error = true_relative.inverse() * refined.T_target_query;
    EXPECT_LT(std::abs(error.translation().x()), 0.01);
    EXPECT_LT(error.translation().norm(), 0.02);
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.1);
    // And it is less sure across the row, where the far faces had made it sure.
    const auto sigma_across_m = [&](const LoopCandidate& loop) {
        const Eigen::Matrix3d covariance = loop.information.inverse().topLeftCorner<3, 3>();
        const Eigen::Vector3d d = truth[target].linear().transpose() * Eigen::Vector3d::UnitY();
        return std::sqrt(d.dot(covariance * d));
    };
    EXPECT_GT(sigma_across_m(refined), 1.5 * sigma_across_m(nearest));
}

// Without gravity a verified loop with no accepted neighbour is held; a second loop of the
// revisit (outside its region, within consistency_keyframes) that agrees releases it.
TEST_F(LoopClosureTest, WithoutGravityALoneLoopIsHeldUntilASecondAgrees) {
    const Inbound in = RenderInboundWithPath();
    const auto& [keyframes, estimate, path] = std::tie(in.keyframes, in.estimate, in.path_m);
    LoopClosureConfig config;  // gravity_aligned_keyframes false: sonar-only keyframes
    config.min_keyframe_gap = 5;
    config.min_time_gap_s = 0.0;
    // These loops join keyframes of one pass, and the keyframes before q cannot see what t saw:
    // the reverse match of the cross-check fails on them (it has its own test, below).
    config.no_gravity_cross_check = false;
    LoopCloser closer(config);
    const auto first = closer.Process(keyframes, estimate, path, 20);
    ASSERT_FALSE(first.empty());
    EXPECT_FALSE(first.back().accepted);
    EXPECT_TRUE(first.back().held) << first.back().reason;
    EXPECT_NE(first.back().reason.find("held"), std::string::npos);
    ASSERT_EQ(closer.held().size(), 1u);
    const int held_target = first.back().target;
    // The held loop closes its region like an accepted one.
    EXPECT_TRUE(closer.Process(keyframes, estimate, path, 19).empty());
    // Keyframe 14 is 6 keyframes away: outside the region, inside consistency_keyframes.
    const auto second = closer.Process(keyframes, estimate, path, 14);
    ASSERT_GE(second.size(), 2u);
    const LoopCandidate& corroborating = second[second.size() - 2];
    EXPECT_EQ(corroborating.query, 14);
    EXPECT_TRUE(corroborating.accepted) << corroborating.reason;
    const LoopCandidate& released = second.back();
    EXPECT_EQ(released.query, 20);
    EXPECT_EQ(released.target, held_target);
    EXPECT_TRUE(released.accepted);
    EXPECT_FALSE(released.held);
    EXPECT_NE(released.reason.find("corroborated by loop 14"), std::string::npos)
        << released.reason;
    EXPECT_TRUE(closer.held().empty());
    // With gravity (fusion) the same lone loop is accepted at once.
    config.gravity_aligned_keyframes = true;
    LoopCloser fusion(config);
    const auto alone = fusion.Process(keyframes, estimate, path, 20);
    ASSERT_FALSE(alone.empty());
    EXPECT_TRUE(alone.back().accepted) << alone.back().reason;
    EXPECT_TRUE(fusion.held().empty());
}

// Keyframes 0-29 out along x, 30-59 back 0.5 m to the side with a slow turn: the poses of a
// revisit, and loops (q, t) from them.
class LoopConsistencyTest : public ::testing::Test {
  protected:
    void SetUp() override {
        for (int k = 0; k < 60; ++k) {
            Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
            const double x = k < 30 ? k : 59 - k;
            T.translation() = Eigen::Vector3d(x, k < 30 ? 0.0 : 0.5, 0.02 * k);
            T.linear() =
                Eigen::AngleAxisd(k < 30 ? 0.01 * k : M_PI + 0.01 * k, Eigen::Vector3d::UnitZ())
                    .toRotationMatrix();
            truth_.push_back(T);
        }
    }
    // The loop from query keyframe q to target t (59 - q is the same place on the way out),
    // moved by `error` in the target's frame.
    AcceptedLoop Loop(int q, const Eigen::Isometry3d& error = Eigen::Isometry3d::Identity()) const {
        const int t = 59 - q;
        return {q, t, truth_[t].inverse() * truth_[q] * error};
    }
    std::vector<Eigen::Isometry3d> truth_;
};

TEST_F(LoopConsistencyTest, TrueLoopsOfOneRevisitPredictEachOther) {
    const LoopDisagreement same = Disagreement(Loop(40), Loop(46), truth_);
    EXPECT_LT(same.translation_m, 1e-9);
    EXPECT_LT(same.rotation_deg, 1e-6);
    // A false match 1.5 m along the tunnel and 3 deg off: the disagreement says so.
    const Eigen::Isometry3d error = Perturb(Eigen::Isometry3d::Identity(), {1.5, 0, 0}, 3.0);
    const LoopDisagreement wrong = Disagreement(Loop(46, error), Loop(40), truth_);
    EXPECT_NEAR(wrong.translation_m, 1.5, 1e-6);
    EXPECT_NEAR(wrong.rotation_deg, 3.0, 1e-6);
}

TEST_F(LoopConsistencyTest, RejectsACandidateThatDisagreesWithEveryNeighbour) {
    LoopClosureConfig config;  // 20 keyframes, 1 m, 5 deg
    LoopCloser closer(config);
    closer.Remember(Loop(32));
    closer.Remember(Loop(38));
    LoopCandidate candidate;
    candidate.accepted = true;
    const auto check = [&](const AcceptedLoop& loop) {
        candidate.query = loop.query;
        candidate.target = loop.target;
        candidate.T_target_query = loop.T_target_query;
        return closer.Inconsistency(candidate, truth_);
    };
    EXPECT_EQ(check(Loop(44)), "") << "a true loop agrees with its neighbours";
    // Within the tolerance (0.3 m, 1 deg: the spread of true loops) it still agrees.
    EXPECT_EQ(check(Loop(44, Perturb(Eigen::Isometry3d::Identity(), {0.3, 0, 0}, 1.0))), "");
    const std::string why = check(Loop(44, Perturb(Eigen::Isometry3d::Identity(), {1.6, 0, 0}, 0)));
    EXPECT_NE(why.find("inconsistent with 2 neighbouring loop(s)"), std::string::npos) << why;
    // Far from every accepted loop (queries 32 and 38 are > 20 keyframes from 59): judged alone.
    EXPECT_EQ(check(Loop(59, Perturb(Eigen::Isometry3d::Identity(), {1.6, 0, 0}, 0))), "");
    // Switched off.
    config.consistency_keyframes = 0;
    LoopCloser off(config);
    off.Remember(Loop(36));
    candidate = LoopCandidate{};
    const AcceptedLoop bad = Loop(40, Perturb(Eigen::Isometry3d::Identity(), {2.0, 0, 0}, 0));
    candidate.query = bad.query;
    candidate.target = bad.target;
    candidate.T_target_query = bad.T_target_query;
    EXPECT_EQ(off.Inconsistency(candidate, truth_), "");
}

// The pruned 27-voxel search must find the nearest surfel point of the 27 voxels (checked
// against visiting every point of them), and a remembered answer (SurfelMap::NearestMemo)
// must be a fresh search's, along random walks of small and large steps.
// Walks of 30 queries from random points of `points` moved up to `away_m` off the walls (y = +-1.5
// m) towards the middle, each step `small_m` (and every tenth `large_m`); every answer of `map`
// checked against visiting every surfel point of the 27 voxels, with and without the memo. Returns
// {compared, remembered}.
std::pair<int, int> CompareNearest(const SurfelMap& map, const std::vector<Eigen::Vector3d>& points,
                                   double away_m, double small_m, double large_m,
                                   std::mt19937* random) {
    const double voxel_m = map.voxel_m();
    std::vector<Eigen::Vector3d> kept;  // the points Nearest can return
    for (const Eigen::Vector3d& p : points) {
        Eigen::Vector3d q, n;
        double d = 0.0;
        if (map.Nearest(p, &q, &n, &d) && d == 0.0) kept.push_back(p);
    }
    const auto voxel = [&](const Eigen::Vector3d& p) {
        return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / voxel_m)),
                               static_cast<int>(std::floor(p.y() / voxel_m)),
                               static_cast<int>(std::floor(p.z() / voxel_m)));
    };
    std::normal_distribution<double> move(0.0, 1.0);
    std::uniform_int_distribution<size_t> pick(0, points.size() - 1);
    int compared = 0, reused = 0;
    for (int walk = 0; walk < 100; ++walk) {
        const Eigen::Vector3d& start = points[pick(*random)];
        Eigen::Vector3d q =
            start + 0.02 * Eigen::Vector3d(move(*random), move(*random), move(*random));
        q.y() -= (start.y() > 0.0 ? 1.0 : -1.0) * away_m * (walk % 10) / 9.0;
        SurfelMap::NearestMemo memo;
        for (int step = 0; step < 30; ++step) {
            q += (step % 10 == 9 ? large_m : small_m) *
                 Eigen::Vector3d(move(*random), move(*random), move(*random));
            double best = std::numeric_limits<double>::infinity();
            const Eigen::Vector3i v = voxel(q);
            for (const Eigen::Vector3d& p : kept) {
                if ((voxel(p) - v).cwiseAbs().maxCoeff() <= 1)
                    best = std::min(best, (p - q).norm());
            }
            Eigen::Vector3d fresh, fresh_n, remembered, remembered_n;
            double fresh_m = 0.0, remembered_m = 0.0;
            const bool found = map.Nearest(q, &fresh, &fresh_n, &fresh_m);
            EXPECT_EQ(found, std::isfinite(best)) << "walk " << walk << " step " << step;
            const SurfelMap::NearestMemo before = memo;
            const bool remembered_found =
                map.Nearest(q, &remembered, &remembered_n, &remembered_m, &memo);
            EXPECT_EQ(found, remembered_found) << "walk " << walk << " step " << step;
            if (!found || !remembered_found) continue;
            EXPECT_NEAR(fresh_m, best, 1e-12) << "walk " << walk << " step " << step;
            EXPECT_EQ(fresh, remembered) << "walk " << walk << " step " << step;
            EXPECT_EQ(fresh_n, remembered_n);
            ++compared;
            reused += before.surfel >= 0 && memo.from == before.from;
        }
    }
    return {compared, reused};
}

// The pruned 27-voxel search must find the nearest surfel point of the 27 voxels, and a
// remembered answer (SurfelMap::NearestMemo) must be a fresh search's: on dense walls with the
// sub-millimetre steps of a converging match, and on a sparse map (points 0.2 m apart, so the
// margins are centimetres) with queries up to 0.8 m off the walls, where a step that crosses a
// voxel border within the margin changes which points are searched.
// An elliptic tube along x, a ring bulge at x = 6 m pinning the axis, sampled every `step`
// (phase: where the sampling starts, so two samplings differ).
std::vector<Eigen::Vector3d> EllipticTube(double flattening, double step, double phase) {
    std::vector<Eigen::Vector3d> points;
    for (double x = phase; x < 12.0; x += step) {
        const double bulge = 1.0 + 0.1 * std::exp(-(x - 6.0) * (x - 6.0) / 0.5);
        for (double a = phase; a < 2.0 * M_PI; a += step / 2.0) {
            points.emplace_back(x, 2.0 * bulge * std::cos(a),
                                2.0 * (1.0 - flattening) * bulge * std::sin(a));
        }
    }
    return points;
}

// Rolled about the tube's axis (x) by `deg`.
Eigen::Isometry3d Rolled(double deg) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
    return T;
}

double AngleDeg(const Eigen::Isometry3d& T) {
    return Eigen::AngleAxisd(T.linear()).angle() * 180.0 / M_PI;
}

// The match steps only along directions whose lever-scaled eigenvalue exceeds the degeneracy
// threshold. A tube flattened by a fifth pins its roll weakly (1.9e-3 of the largest): a
// threshold above that keeps the roll the match starts with, one below it turns the roll back.
TEST(AlignPointToPlaneTest, ADirectionBelowTheDegeneracyThresholdKeepsItsStart) {
    const SurfelMap map(EllipticTube(0.2, 0.05, 0.0), 0.25);
    const std::vector<Eigen::Vector3d> source = EllipticTube(0.2, 0.07, 0.013);
    const SurfelIcpResult kept =
        AlignPointToPlane(source, map, Rolled(4.0), 0.25, 100, {}, {}, 3e-3);
    const SurfelIcpResult turned =
        AlignPointToPlane(source, map, Rolled(4.0), 0.25, 100, {}, {}, 1e-3);
    // The premise: the roll's share of the largest eigenvalue lies between the two thresholds
    // (rotations scaled by the mean lever arm, as the match does).
    double lever = 0.0;
    for (const Eigen::Vector3d& p : source) lever += p.norm() / source.size();
    Eigen::Matrix<double, 6, 1> scale;
    scale << 1, 1, 1, lever, lever, lever;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(
        scale.asDiagonal().inverse() * turned.hessian * scale.asDiagonal().inverse());
    const double share = eigen.eigenvalues()(0) / eigen.eigenvalues()(5);
    EXPECT_GT(share, 1e-3);
    EXPECT_LT(share, 3e-3);
    EXPECT_GT(std::abs(eigen.eigenvectors()(3, 0)), 0.99) << "the weakest direction is the roll";
    EXPECT_NEAR(AngleDeg(kept.T), 4.0, 0.01);
    EXPECT_LT(AngleDeg(turned.T), 0.1);
    EXPECT_LT(turned.T.translation().norm(), 0.01);
}

// Loop verification without gravity takes no_gravity_degenerate_ratio (with gravity,
// degenerate_ratio): a query keyframe whose estimate is rolled 4 deg about the tube is turned
// back by the default, and kept rolled at 3e-3 (what sonar-only loops did before: cave700_s1
// Sonar PGO, 9 of 55 accepted loops 2-6 deg off in roll; docs/benchmarks.md, "Session 32").
TEST(LoopDegeneracyTest, WithoutGravityADegenerateRollIsTurnedBack) {
    std::vector<frontend::Keyframe> keyframes(2);
    for (const Eigen::Vector3d& p : EllipticTube(0.2, 0.05, 0.0)) {
        keyframes[0].points_sonar.push_back(p.cast<float>());
    }
    for (const Eigen::Vector3d& p : EllipticTube(0.2, 0.07, 0.013)) {
        keyframes[1].points_sonar.push_back(p.cast<float>());
    }
    const std::vector<Eigen::Isometry3d> estimate = {Eigen::Isometry3d::Identity(), Rolled(4.0)};
    LoopClosureConfig config;  // gravity_aligned_keyframes false: sonar-only keyframes
    config.min_keyframe_gap = 1;
    config.submap_window = 0;
    config.query_window_keyframes = 0;
    std::string why;
    ASSERT_TRUE(config.IsValid(&why)) << why;
    const LoopCandidate turned = LoopCloser(config).Verify(keyframes, estimate, 10.0, 1, 0);
    LoopClosureConfig frozen = config;
    frozen.no_gravity_degenerate_ratio = 3e-3;
    const LoopCandidate kept = LoopCloser(frozen).Verify(keyframes, estimate, 10.0, 1, 0);
    EXPECT_TRUE(turned.accepted) << turned.reason;
    EXPECT_LT(AngleDeg(turned.T_target_query), 0.1);
    EXPECT_NEAR(AngleDeg(kept.T_target_query), 4.0, 0.01);
    // degenerate_ratio is the threshold with gravity only, no_gravity_degenerate_ratio without.
    LoopClosureConfig other = config;
    other.degenerate_ratio = 0.5;
    const LoopCandidate same = LoopCloser(other).Verify(keyframes, estimate, 10.0, 1, 0);
    EXPECT_TRUE(same.T_target_query.isApprox(turned.T_target_query, 0.0));
    LoopClosureConfig gravity = config;
    gravity.gravity_aligned_keyframes = true;
    const LoopCandidate with_gravity = LoopCloser(gravity).Verify(keyframes, estimate, 10.0, 1, 0);
    gravity.no_gravity_degenerate_ratio = 0.5;
    const LoopCandidate unmoved = LoopCloser(gravity).Verify(keyframes, estimate, 10.0, 1, 0);
    EXPECT_TRUE(unmoved.T_target_query.isApprox(with_gravity.T_target_query, 0.0));
    gravity.degenerate_ratio = 0.5;  // above every direction but the strongest: little moves
    const LoopCandidate moved = LoopCloser(gravity).Verify(keyframes, estimate, 10.0, 1, 0);
    EXPECT_FALSE(moved.T_target_query.isApprox(with_gravity.T_target_query, 1e-9));
    // Bad thresholds are named.
    for (const double bad : {-1e-3, 1.0, std::numeric_limits<double>::quiet_NaN()}) {
        LoopClosureConfig broken = config;
        broken.no_gravity_degenerate_ratio = bad;
        EXPECT_FALSE(broken.IsValid(&why));
        EXPECT_NE(why.find("no_gravity_degenerate_ratio"), std::string::npos) << why;
        broken = config;
        broken.degenerate_ratio = bad;
        EXPECT_FALSE(broken.IsValid(&why));
        EXPECT_EQ(why.rfind("degenerate_ratio", 0), 0u) << why;
    }
}

// no_gravity_cross_check: a target keyframe whose estimate is rolled against its neighbours
// bends its submap, and the forward match inherits the roll (the sonar-only false loops,
// docs/benchmarks.md "Session 32"). The reverse match, the target's own points against the
// query's submap, does not: a bend past cross_check_max_deg is rejected, a smaller one halved
// by the midpoint, and a straight one left near the truth.
TEST_F(LoopClosureTest, WithoutGravityTheReverseMatchCatchesABentTargetSubmap) {
    Inbound in = RenderInboundWithPath();
    const int target = 10;
    // The way out past the target: eleven keyframes 4 s (1.4 m) apart, the last the nearest.
    double nearest_s = 0.0, best = 1e9;
    for (const StampedPose& s : scene_->T_world_sonar.poses()) {
        if (s.stamp_s < 500.0) continue;
        const double d = (s.pose.translation() - in.truth[target].translation()).norm();
        if (d < best) best = d, nearest_s = s.stamp_s;
    }
    for (int i = 10; i >= 0; --i) {
        const double stamp = nearest_s - 4.0 * i;
        in.truth.push_back(*scene_->T_world_sonar.Interpolate(stamp));
        in.keyframes.push_back(Render(in.truth.back(), stamp, 200 + i));
        in.estimate.push_back(in.truth.back());
        in.path_m.push_back(700.0 + 1.4 * (10 - i));
    }
    const int query = static_cast<int>(in.keyframes.size()) - 1;
    LoopClosureConfig config;  // sonar-only keyframes
    // t's submap: inbound 0..20 (q = 31 is more than the gap away); q's: outbound 21..31 only.
    config.min_keyframe_gap = 11;
    config.no_gravity_cross_check = true;
    const LoopCloser closer(config);
    const Eigen::Isometry3d true_relative = in.truth[target].inverse() * in.truth[query];
    const auto error_deg = [&](const LoopCandidate& loop) {
        return AngleDeg(true_relative.inverse() * loop.T_target_query);
    };
    double forward_deg[3] = {0, 0, 0}, checked_deg[3] = {0, 0, 0};
    const double bends[3] = {0.0, 1.5, 3.0};
    for (int b = 0; b < 3; ++b) {
        std::vector<Eigen::Isometry3d> estimate = in.estimate;
        estimate[target] = in.truth[target] * Rolled(bends[b]);  // about the boresight
        const LoopCandidate forward = closer.Verify(in.keyframes, estimate, 700.0, query, target);
        ASSERT_TRUE(forward.accepted) << bends[b] << " deg: " << forward.reason;
        LoopCandidate checked = forward;
        closer.CrossCheck(in.keyframes, estimate, 700.0, &checked);
        forward_deg[b] = error_deg(forward);
        checked_deg[b] = error_deg(checked);
        std::printf("bend %.1f deg: forward %.2f deg off, cross-checked %.2f deg (%s)\n", bends[b],
                    forward_deg[b], checked_deg[b], checked.reason.c_str());
        if (b < 2) {
            EXPECT_TRUE(checked.accepted) << checked.reason;
            EXPECT_TRUE(checked.cross_checked);
        } else {
            EXPECT_FALSE(checked.accepted);
            EXPECT_NE(checked.reason.find("reverse match disagrees"), std::string::npos)
                << checked.reason;
        }
    }
    EXPECT_LT(checked_deg[0], 0.5);
    EXPECT_GT(forward_deg[1], 1.0) << "the premise: the bend reaches the forward match";
    EXPECT_LT(checked_deg[1], 0.7 * forward_deg[1]);
    // Process runs the cross-check on its candidates without gravity, and never with gravity
    // or without the key.
    const auto cross_checks = [&](const LoopClosureConfig& c) {
        const std::vector<LoopCandidate> tried =
            LoopCloser(c).Process(in.keyframes, in.estimate, in.path_m, query);
        EXPECT_FALSE(tried.empty());
        bool any = false;
        for (const LoopCandidate& t : tried) {
            any |= t.cross_checked || t.reason.find("reverse match") != std::string::npos;
        }
        return any;
    };
    EXPECT_TRUE(cross_checks(config));
    LoopClosureConfig off = config, gravity = config;
    off.no_gravity_cross_check = false;
    gravity.gravity_aligned_keyframes = true;
    EXPECT_FALSE(cross_checks(off));
    EXPECT_FALSE(cross_checks(gravity));
}

TEST(SurfelMapTest, PrunedAndRememberedSearchesGiveTheNearestPoint) {
    std::mt19937 random(5);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::vector<Eigen::Vector3d> points;  // two wavy walls: planar surfels
    for (int i = 0; i < 60000; ++i) {
        const double x = 4.0 * unit(random), z = 2.0 * unit(random);
        const double y = (i % 2 == 0 ? 1.0 : -1.0) * (1.5 + 0.1 * std::sin(2.0 * x));
        points.emplace_back(x, y, z);
    }
    const SurfelMap dense(points, 0.5);
    ASSERT_GT(dense.size(), 50u);
    const auto [compared, reused] = CompareNearest(dense, points, 0.0, 2e-4, 0.1, &random);
    EXPECT_GT(compared, 2000);
    EXPECT_GT(reused, compared / 2) << reused << " of " << compared << " answers remembered";

    const SurfelMap sparse(points, 0.5, /*sample_m=*/0.2, /*min_points=*/3);
    ASSERT_GT(sparse.size(), 20u);
    const auto [sparse_compared, sparse_reused] =
        CompareNearest(sparse, points, 0.8, 0.02, 0.1, &random);
    EXPECT_GT(sparse_compared, 2000);
    // Few are remembered this far from the walls, but enough that the memo's path is checked.
    EXPECT_GT(sparse_reused, 50) << sparse_reused << " of " << sparse_compared
                                 << " answers remembered";
}

// Two surfel points at the same distance: the search answers the first one stored, and the tie
// leaves the memo no margin, so a query moved a hair towards the other one gets the other one.
TEST(SurfelMapTest, ATieGoesToTheFirstPointAndIsNotRemembered) {
    // A flat 4 x 4 patch in the middle of one 2 m voxel (its faces farther than any point),
    // binary fractions so that distances tie exactly.
    std::vector<Eigen::Vector3d> points;
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) points.emplace_back(0.625 + 0.25 * i, 0.625 + 0.25 * j, 1.0);
    }
    const SurfelMap map(points, /*voxel_m=*/2.0, /*sample_m=*/0.0625);
    ASSERT_EQ(map.size(), 1u);
    const Eigen::Vector3d midway(0.75, 0.625, 1.0);  // between points 0 and 1
    SurfelMap::NearestMemo memo;
    Eigen::Vector3d point, normal;
    double distance_m = 0.0;
    ASSERT_TRUE(map.Nearest(midway, &point, &normal, &distance_m, &memo));
    EXPECT_EQ(point, points[0]);
    EXPECT_EQ(distance_m, 0.125);
    EXPECT_EQ(memo.margin, 0.0);
    const Eigen::Vector3d nudged = midway + Eigen::Vector3d(1.0 / 1024.0, 0.0, 0.0);
    ASSERT_TRUE(map.Nearest(nudged, &point, &normal, &distance_m, &memo));
    EXPECT_EQ(point, points[1]);
}

// A submap is a tunnel along its keyframe's x: thousands of voxels that differ in x alone.
// Its index must spread them (a hash that dropped x put each such column in one slot, and
// every lookup probed along the tunnel: 42 % of a loop verification's time).
TEST(SurfelMapTest, ATunnelAlongXSpreadsOverTheIndex) {
    std::vector<Eigen::Vector3d> points;  // a tube of radius 2 m, 40 m along x
    for (double x = 0.0; x < 40.0; x += 0.05) {
        for (int k = 0; k < 250; ++k) {
            const double a = 2.0 * M_PI * k / 250.0;
            points.emplace_back(x, 2.0 * std::cos(a), 2.0 * std::sin(a));
        }
    }
    const SurfelMap map(points, 0.25);
    ASSERT_GT(map.size(), 5000u);
    // Linear probing at a load of at most one half: a few slots, not a tunnel's length.
    EXPECT_LT(map.LongestProbe(), 40u) << map.size() << " surfels";
    // Lookups still find what is there (a point on the wall: at distance ~0).
    Eigen::Vector3d point, normal;
    double distance = 0.0;
    ASSERT_TRUE(map.Nearest({20.01, 0.0, 2.0}, &point, &normal, &distance));
    EXPECT_LT(distance, 0.05);
    EXPECT_FALSE(map.Nearest({20.0, 0.0, 0.0}, &point, &normal, &distance));  // the axis: empty
}

TEST(SurfelMapTest, OrientsNormalsTowardsWhereThePointsWereSeenFrom) {
    // A floor patch at z = 0.1 m, seen from 3 m above (or below).
    std::vector<Eigen::Vector3d> points, above, below;
    for (double x = 0.0; x < 1.0; x += 0.05) {
        for (double y = 0.0; y < 1.0; y += 0.05) {
            points.emplace_back(x, y, 0.1);
            above.emplace_back(0.5, 0.5, 3.1);
            below.emplace_back(0.5, 0.5, -2.9);
        }
    }
    const SurfelMap up(points, above, 0.5);
    const SurfelMap down(points, below, 0.5);
    const SurfelMap plain(points, 0.5);
    EXPECT_TRUE(up.oriented());
    EXPECT_FALSE(plain.oriented());
    Eigen::Vector3d normal;
    double view_cos = 0.0;
    ASSERT_TRUE(up.SurfaceAt({0.2, 0.2, 0.1}, &normal, &view_cos));
    EXPECT_GT(normal.z(), 0.99) << "towards the sensor above";
    // Seen from 3 m above the patch's centre, the voxel's points lie 0-0.71 m off to the side:
    // incidence 1.7-13.3 deg, about 8 deg on average (cos 0.990).
    EXPECT_GT(view_cos, std::cos(13.3 * M_PI / 180.0));
    EXPECT_LT(view_cos, std::cos(5.0 * M_PI / 180.0)) << "its points are not all seen squarely";
    EXPECT_LE(view_cos, 1.0);
    ASSERT_TRUE(down.SurfaceAt({0.2, 0.2, 0.1}, &normal));  // the incidence is optional
    EXPECT_LT(normal.z(), -0.99) << "towards the sensor below";
    ASSERT_TRUE(plain.SurfaceAt({0.2, 0.2, 0.1}, &normal, &view_cos));
    EXPECT_EQ(view_cos, 1.0) << "unoriented: no incidence known";
    EXPECT_FALSE(up.SurfaceAt({0.2, 0.2, 1.1}, &normal)) << "a voxel with no surfel";
    // A viewpoint count that is not one a point is misuse: asserted, and in a release build
    // the map says it is not oriented rather than pairing points with the wrong sensors.
    const std::vector<Eigen::Vector3d> one(1, Eigen::Vector3d(0.5, 0.5, 3.1));
#ifdef NDEBUG
    EXPECT_FALSE(SurfelMap(points, one, 0.5).oriented());
#else
    EXPECT_DEATH(SurfelMap(points, one, 0.5), "one viewpoint a point");
#endif
}

TEST(LoopInformationTest, FollowsTheHessianIntoThePoseGraphsErrorCoordinates) {
    // A Hessian that knows y, z and all rotations but nothing along x (a tunnel's axis).
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    H.diagonal() << 0.0, 400.0, 400.0, 900.0, 900.0, 900.0;
    const Eigen::Isometry3d identity = Eigen::Isometry3d::Identity();
    const auto omega = LoopInformation(H, identity, 0.02, 100, 100.0);
    // At the identity the coordinates agree: H / sigma^2 plus the ridge.
    EXPECT_NEAR(omega(1, 1), 400.0 / 0.0004 + 0.01, 1e-6);
    EXPECT_NEAR(omega(0, 0), 0.01, 1e-9) << "no evidence along the axis: only the ridge";
    EXPECT_EQ(omega.llt().info(), Eigen::Success);
    // Half the effective points, half the information.
    const auto half = LoopInformation(H, identity, 0.02, 200, 100.0);
    EXPECT_NEAR(half(1, 1) - 0.01, 0.5 * (omega(1, 1) - 0.01), 1e-6);
    // Fewer correspondences than effective points are not inflated to effective_points.
    const auto few = LoopInformation(H, identity, 0.02, 25, 100.0);
    EXPECT_NEAR(few(1, 1), omega(1, 1), 1e-6) << "25 pairs count as 25, not as 100";
    // Moved and turned, the blind direction moves with the pose: e_p = rho - [p]x phi, so the
    // axis (x of the target frame) stays the weakly known translation.
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(3.0, 1.0, -0.5);
    T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const auto moved = LoopInformation(H, T, 0.02, 100, 100.0);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(moved);
    EXPECT_LT(eigen.eigenvalues()(0), 1.0);
    EXPECT_GT(std::abs(eigen.eigenvectors().col(0).head<3>().normalized().x()), 0.9);
}

}  // namespace
}  // namespace sonarmap::backend
