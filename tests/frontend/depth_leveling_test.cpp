// Eq. (3c): the tilt of a trajectory estimate, measured by depth along its path.
#include "frontend/depth_leveling.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace sonarmap::frontend {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A descending path that turns through 90 deg: 40 m at 0.1 m a scan.
std::vector<Eigen::Vector3d> TurningPath() {
    std::vector<Eigen::Vector3d> path;
    for (int i = 0; i < 400; ++i) {
        const double s = 0.1 * i;
        const double heading = 0.5 * M_PI * s / 40.0;
        const Eigen::Vector3d previous = path.empty() ? Eigen::Vector3d(5, -3, -8) : path.back();
        path.push_back(previous + 0.1 * Eigen::Vector3d(std::cos(heading), std::sin(heading), 0) +
                       Eigen::Vector3d(0, 0, -0.004));
    }
    return path;
}

// The estimate: the truth turned by R_error about its start, so that z drifts with the path.
std::vector<Eigen::Vector3d> Tilted(const std::vector<Eigen::Vector3d>& truth,
                                    const Eigen::Matrix3d& R_error) {
    std::vector<Eigen::Vector3d> estimate;
    for (const Eigen::Vector3d& p : truth) estimate.push_back(truth[0] + R_error * (p - truth[0]));
    return estimate;
}

// One solve over the whole path, applied whole: what Eq. (3c) measures, without the loop.
DepthLevelingConfig OneFullSolve(size_t scans) {
    DepthLevelingConfig config;
    config.gain = 1.0;
    config.window_m = 100.0;
    config.every_scans = static_cast<int>(scans);
    config.max_step_deg = 10.0;
    config.prior_deg = 30.0;
    return config;
}

TEST(DepthLevelingTest, RecoversTheTiltOfATurningPathAndLevelsIt) {
    const std::vector<Eigen::Vector3d> truth = TurningPath();
    const Eigen::Matrix3d R_error = (Eigen::AngleAxisd(3.0 * kDeg, Eigen::Vector3d::UnitX()) *
                                     Eigen::AngleAxisd(-2.0 * kDeg, Eigen::Vector3d::UnitY()))
                                        .toRotationMatrix();
    const std::vector<Eigen::Vector3d> estimate = Tilted(truth, R_error);
    DepthLeveler leveler(OneFullSolve(truth.size()));
    for (size_t i = 0; i < truth.size(); ++i) leveler.Add(estimate[i], truth[i].z());
    const std::optional<Eigen::Isometry3d> C = leveler.Correction();
    ASSERT_TRUE(C.has_value());
    // The correction undoes the error: the corrected estimate's up is the truth's, and every
    // corrected position has the true height.
    const Eigen::Matrix3d R_corrected = C->linear() * R_error;
    const double tilt_deg =
        std::acos(std::min(1.0, (R_corrected * Eigen::Vector3d::UnitZ()).z())) / kDeg;
    EXPECT_LT(tilt_deg, 0.05);
    for (size_t i = 0; i < truth.size(); i += 20) {
        EXPECT_NEAR((*C * estimate[i]).z(), truth[i].z(), 0.01) << "scan " << i;
    }
    EXPECT_EQ(leveler.Corrections(), 1);
}

TEST(DepthLevelingTest, AStraightRunCorrectsItsPitchButNotItsRoll) {
    // Along x: a turn about y (pitch) moves the heights, a turn about x (roll) does not.
    std::vector<Eigen::Vector3d> truth;
    for (int i = 0; i < 300; ++i) truth.emplace_back(0.1 * i, 2.0, -5.0 - 0.002 * i);
    const Eigen::Matrix3d R_error = (Eigen::AngleAxisd(4.0 * kDeg, Eigen::Vector3d::UnitX()) *
                                     Eigen::AngleAxisd(1.5 * kDeg, Eigen::Vector3d::UnitY()))
                                        .toRotationMatrix();
    std::vector<Eigen::Vector3d> estimate = Tilted(truth, R_error);
    // Centimetre wiggles across the run that happen to match 1 cm of depth noise: a roll of
    // 18 deg explains them as well as anything, and without the lever-arm test the estimate
    // follows them (as sonar-only odometry on the pier did, 25 deg and more).
    std::vector<double> depth;
    for (size_t i = 0; i < estimate.size(); ++i) {
        estimate[i].y() += 0.03 * std::sin(0.37 * i);
        depth.push_back(truth[i].z() + 0.01 * std::sin(0.37 * i));
    }
    DepthLeveler leveler(OneFullSolve(truth.size()));
    for (size_t i = 0; i < truth.size(); ++i) leveler.Add(estimate[i], depth[i]);
    ASSERT_TRUE(leveler.Correction().has_value());
    EXPECT_NEAR(leveler.LastTiltRad().y() / kDeg, -1.5, 0.05);  // the pitch, undone
    // The roll has no lever arm. What is left is the 1.5 deg pitch seen about the run's own
    // axis, which the 4 deg roll turns 0.1 deg out of y.
    EXPECT_NEAR(leveler.LastTiltRad().x() / kDeg, 0.0, 0.01);
}

TEST(DepthLevelingTest, CorrectsOnlyWhenDueAndCapsTheStep) {
    const std::vector<Eigen::Vector3d> truth = TurningPath();
    const std::vector<Eigen::Vector3d> estimate =
        Tilted(truth, Eigen::AngleAxisd(5.0 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix());
    DepthLevelingConfig config;
    config.gain = 0.5;
    config.every_scans = 10;
    config.max_step_deg = 1.0;
    DepthLeveler leveler(config);
    std::vector<size_t> at;  // scans after which a correction came
    for (size_t i = 0; i < truth.size(); ++i) {
        leveler.Add(estimate[i], truth[i].z());
        if (const auto C = leveler.Correction()) {
            at.push_back(i);
            EXPECT_LE(Eigen::AngleAxisd(C->linear()).angle(), 1.0 * kDeg + 1e-9);
        }
    }
    ASSERT_FALSE(at.empty());
    // The first once the window holds 3 m of path (scan 30 at 0.1 m a scan), then every 10.
    EXPECT_GE(at.front(), 30u);
    EXPECT_LE(at.front(), 31u);
    for (size_t k = 1; k < at.size(); ++k) EXPECT_EQ(at[k] - at[k - 1], 10u);
    EXPECT_EQ(static_cast<int>(at.size()), leveler.Corrections());

    DepthLevelingConfig off;
    off.gain = 0.0;  // never
    DepthLeveler idle(off);
    for (size_t i = 0; i < truth.size(); ++i) {
        idle.Add(estimate[i], truth[i].z());
        EXPECT_FALSE(idle.Correction().has_value());
    }
}

TEST(DepthLevelingTest, BadSettingsSayWhichKey) {
    std::string why;
    DepthLevelingConfig config;
    EXPECT_TRUE(config.IsValid(&why)) << why;
    config.gain = 1.5;
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("depth.level_gain"), std::string::npos) << why;
    config = DepthLevelingConfig{};
    config.window_m = std::nan("");
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("depth.level_window_m"), std::string::npos) << why;
    config = DepthLevelingConfig{};
    config.every_scans = 0;
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("depth.level_every_scans"), std::string::npos) << why;
}

}  // namespace
}  // namespace sonarmap::frontend
