#include "sim/navigation_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/scene.hpp"

namespace sonarmap::sim {
namespace {

Trajectory CaveTruth(std::uint64_t seed) {
    SceneOptions options;
    options.seed = seed;
    Result<Scene> scene = BuildScene("cave_loop", options);
    EXPECT_TRUE(scene.ok()) << scene.status().ToString();
    return scene.ok() ? scene->T_world_sonar : Trajectory{};
}

// Relative translation error over segments of `segment_m` of travelled distance, in % of the
// distance (KITTI style): the prior's motion over a segment against the truth's.
double RelativeDriftPercent(const Trajectory& truth_sonar, const Trajectory& odom_camera,
                            const Eigen::Isometry3d& T_sonar_camera, double segment_m) {
    std::vector<double> stamps, along;
    double distance = 0.0;
    Eigen::Vector3d last = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < odom_camera.size(); i += 3) {
        const auto truth = truth_sonar.Interpolate(odom_camera[i].stamp_s);
        if (!truth) continue;
        if (!stamps.empty()) distance += (truth->translation() - last).norm();
        last = truth->translation();
        stamps.push_back(odom_camera[i].stamp_s);
        along.push_back(distance);
    }
    double sum = 0.0;
    int count = 0;
    for (size_t a = 0, b = 0; a < stamps.size(); a += 10) {
        while (b < stamps.size() && along[b] - along[a] < segment_m) ++b;
        if (b >= stamps.size()) break;
        const auto ta = truth_sonar.Interpolate(stamps[a]), tb = truth_sonar.Interpolate(stamps[b]);
        const auto oa = odom_camera.Nearest(stamps[a]), ob = odom_camera.Nearest(stamps[b]);
        const Eigen::Isometry3d truth_rel =
            (*ta * T_sonar_camera).inverse() * (*tb * T_sonar_camera);
        const Eigen::Isometry3d odom_rel = oa->inverse() * *ob;
        sum += (truth_rel.inverse() * odom_rel).translation().norm() / segment_m;
        ++count;
    }
    return count > 0 ? 100.0 * sum / count : 0.0;
}

TEST(NavigationSimTest, VioDriftsOneToThreePercentOfDistance) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        const Trajectory truth = CaveTruth(seed);
        ASSERT_GT(truth.size(), 100u);
        VioSimConfig config;
        config.failures_per_min = 0.0;  // drift alone
        const auto vio = SimulateVio(truth, DefaultSonarCamera(), config, seed);
        ASSERT_TRUE(vio.ok()) << vio.status().ToString();
        const double drift =
            RelativeDriftPercent(truth, vio->T_odom_camera, DefaultSonarCamera(), 50.0);
        EXPECT_GT(drift, 0.5) << "seed " << seed;
        EXPECT_LT(drift, 3.5) << "seed " << seed;
        // 30 Hz output starting at the first camera pose, in its own frame.
        EXPECT_NEAR(vio->T_odom_camera.size() / (truth.EndS() - truth.StartS()), 30.0, 0.5);
        EXPECT_LT(vio->T_odom_camera[0].pose.translation().norm(), 1e-9);
    }
}

TEST(NavigationSimTest, TrackingFailuresLeaveGapsAndJumps) {
    const Trajectory truth = CaveTruth(1);
    VioSimConfig config;
    config.failures_per_min = 1.0;
    const auto vio = SimulateVio(truth, DefaultSonarCamera(), config, 1);
    ASSERT_TRUE(vio.ok());
    EXPECT_GT(vio->failures, 3);
    int gaps = 0;
    const auto& poses = vio->T_odom_camera.poses();
    for (size_t i = 1; i < poses.size(); ++i) {
        const double dt = poses[i].stamp_s - poses[i - 1].stamp_s;
        if (dt > 0.5) {
            ++gaps;
            EXPECT_GE(dt, config.failure_min_s - 0.05);
            EXPECT_LE(dt, config.failure_max_s + 0.05);
        }
    }
    EXPECT_EQ(gaps, vio->failures);
}

TEST(NavigationSimTest, DepthFollowsTheTruthWithCentimetreNoise) {
    const Trajectory truth = CaveTruth(1);
    const double surface = 0.0;
    const std::vector<io::DepthSample> depth = SimulateDepth(truth, surface, {}, 1);
    ASSERT_GT(depth.size(), 100u);
    EXPECT_NEAR(depth.size() / (truth.EndS() - truth.StartS()), 10.0, 0.1);
    double sum = 0.0, sum_sq = 0.0;
    for (const io::DepthSample& s : depth) {
        const double expected = surface - truth.Interpolate(s.stamp_s)->translation().z();
        const double e = s.depth_m - expected;
        sum += e;
        sum_sq += e * e;
    }
    const double mean = sum / depth.size();
    const double sigma = std::sqrt(sum_sq / depth.size() - mean * mean);
    EXPECT_LT(std::abs(mean), 0.005);
    EXPECT_NEAR(sigma, 0.02, 0.003);
}

// The rotation the gyro's samples integrate to over [a, b] (each sample holds over its 1 /
// rate_hz interval around its midpoint stamp).
Eigen::Matrix3d IntegrateGyro(const std::vector<io::GyroSample>& gyro, double a, double b) {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    for (const io::GyroSample& s : gyro) {
        const double from = std::max(a, s.stamp_s - 0.005), to = std::min(b, s.stamp_s + 0.005);
        if (to <= from) continue;
        const Eigen::Vector3d w = s.rate_rad_s * (to - from);
        if (w.norm() > 0.0) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()));
    }
    return q.toRotationMatrix();
}

double AngleDeg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI; }

TEST(NavigationSimTest, GyroIntegratesToTheTruthsTurnWithinItsNoiseAndBias) {
    const Trajectory truth = CaveTruth(1);
    GyroSimConfig exact;
    exact.noise_density_deg_s_sqrt_hz = exact.bias_sigma_deg_s = exact.bias_walk_deg_s_sqrt_s = 0;
    const std::vector<io::GyroSample> ideal = SimulateGyro(truth, exact, 1);
    const std::vector<io::GyroSample> noisy = SimulateGyro(truth, {}, 1);
    ASSERT_EQ(ideal.size(), noisy.size());
    EXPECT_NEAR(ideal.size() / (truth.EndS() - truth.StartS()), 100.0, 0.1);
    double turned = 0.0, ideal_worst = 0.0, noisy_sum = 0.0;
    int count = 0;
    for (double t = 10.0; t + 1.0 < truth.EndS() && count < 200; t += 7.3, ++count) {
        const Eigen::Matrix3d true_turn =
            truth.Interpolate(t)->linear().transpose() * truth.Interpolate(t + 1.0)->linear();
        turned = std::max(turned, AngleDeg(true_turn));
        ideal_worst = std::max(ideal_worst,
                               AngleDeg(true_turn.transpose() * IntegrateGyro(ideal, t, t + 1.0)));
        noisy_sum += AngleDeg(true_turn.transpose() * IntegrateGyro(noisy, t, t + 1.0));
    }
    ASSERT_GT(count, 50);
    EXPECT_GT(turned, 5.0) << "the cave turns";
    EXPECT_LT(ideal_worst, 1e-3);  // the truth's rates, exactly where they were sampled
    // Over 1 s: bias ~0.05 deg/s per axis, white noise 0.014 deg, so ~0.09 deg typical.
    const double noisy_mean = noisy_sum / count;
    EXPECT_GT(noisy_mean, 0.01);
    EXPECT_LT(noisy_mean, 0.25);
    // The same seed gives the same samples; another seed other noise.
    const std::vector<io::GyroSample> again = SimulateGyro(truth, {}, 1);
    EXPECT_EQ(again.back().rate_rad_s, noisy.back().rate_rad_s);
    EXPECT_NE(SimulateGyro(truth, {}, 2).back().rate_rad_s, noisy.back().rate_rad_s);
}

}  // namespace
}  // namespace sonarmap::sim
