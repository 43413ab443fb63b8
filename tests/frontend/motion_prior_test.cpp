// Motion priors: constant velocity and the VIO prior conjugated by the camera-sonar extrinsic.
#include "frontend/motion_prior.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/navigation_sim.hpp"

namespace sonarmap::frontend {
namespace {

// A sonar swimming a curve while yawing and pitching: T_world_sonar(t).
Eigen::Isometry3d SonarPose(double t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.5 * t, 2.0 * std::sin(0.2 * t), -10.0 + 0.1 * t);
    T.linear() = (Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.1 * std::sin(t), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    return T;
}

// The camera's VIO in the world frame at 30 Hz: T_odom_camera = T_world_sonar T_sonar_camera.
Trajectory CameraTrajectory(const Eigen::Isometry3d& T_sonar_camera, double gap_from_s = -1.0,
                            double gap_to_s = -1.0) {
    Trajectory T_odom_camera;
    for (int k = 0; k <= 300; ++k) {
        const double t = k / 30.0;
        if (t > gap_from_s && t < gap_to_s) continue;
        EXPECT_TRUE(T_odom_camera.Append(t, SonarPose(t) * T_sonar_camera).ok());
    }
    return T_odom_camera;
}

double PoseDifference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    const Eigen::Isometry3d d = a.inverse() * b;
    return d.translation().norm() + Eigen::AngleAxisd(d.rotation()).angle();
}

TEST(MotionPriorTest, ConstantVelocityRepeatsTheLastMotion) {
    const Eigen::Isometry3d a = SonarPose(1.0), b = SonarPose(1.2);
    const Eigen::Isometry3d predicted = ConstantVelocityPrediction(a, b);
    EXPECT_LT(PoseDifference(b.inverse() * predicted, a.inverse() * b), 1e-12);
}

// Eq. (8b): the damping scales the increment's roll and pitch rate (sonar x and y), never its
// heading rate (z) or its translation.
TEST(MotionPriorTest, TiltRateDampingDropsRollAndPitchRateButKeepsTheTurn) {
    const Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d w(0.02, -0.03, 0.08);  // rad a scan: roll, pitch, heading
    Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
    b.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    b.translation() = Eigen::Vector3d(0.1, 0.02, -0.01);
    const auto increment_rate = [&](double damping) {
        const Eigen::Isometry3d increment = b.inverse() * ConstantVelocityPrediction(a, b, damping);
        EXPECT_LT((increment.translation() - b.translation()).norm(), 1e-12) << damping;
        const Eigen::AngleAxisd turn(increment.linear());
        return Eigen::Vector3d(turn.angle() * turn.axis());
    };
    EXPECT_LT((increment_rate(0.0) - w).norm(), 1e-12);
    EXPECT_LT((increment_rate(1.0) - Eigen::Vector3d(0.0, 0.0, 0.08)).norm(), 1e-12);
    EXPECT_LT((increment_rate(0.5) - Eigen::Vector3d(0.01, -0.015, 0.08)).norm(), 1e-12);
    // No motion stays no motion.
    EXPECT_LT(PoseDifference(ConstantVelocityPrediction(a, a, 1.0), a), 1e-15);
}

TEST(MotionPriorTest, VioIncrementIsTheSonarMotionUnderANonIdentityExtrinsic) {
    const Eigen::Isometry3d T_sonar_camera = sim::DefaultSonarCamera();
    ASSERT_GT(Eigen::AngleAxisd(T_sonar_camera.rotation()).angle(), 0.5);
    const VioPrior prior(CameraTrajectory(T_sonar_camera), T_sonar_camera, MotionPriorConfig{});
    for (double t : {1.0, 2.5, 7.3}) {
        const double t2 = t + 0.2;
        const auto increment = prior.Increment(t, t2);
        ASSERT_TRUE(increment.has_value());
        const Eigen::Isometry3d truth = SonarPose(t).inverse() * SonarPose(t2);
        // Interpolating 30 Hz samples of a smooth motion: millimetres at most.
        EXPECT_LT(PoseDifference(*increment, truth), 2e-3) << "t = " << t;
        // The ways to get the extrinsic wrong are far off, so the check above has teeth.
        const Eigen::Isometry3d camera =
            (SonarPose(t) * T_sonar_camera).inverse() * (SonarPose(t2) * T_sonar_camera);
        EXPECT_GT(PoseDifference(camera, truth), 0.02);  // conjugation dropped
        const Eigen::Isometry3d inverted =
            T_sonar_camera.inverse() * camera * T_sonar_camera;  // conjugation inverted
        EXPECT_GT(PoseDifference(inverted, truth), 0.02);
    }
    // The first pose's gravity: T_odom_sonar = T_odom_camera T_sonar_camera^-1.
    const auto T_odom_sonar = prior.OdomSonarAt(3.0);
    ASSERT_TRUE(T_odom_sonar.has_value());
    EXPECT_LT(PoseDifference(*T_odom_sonar, SonarPose(3.0)), 2e-3);
}

TEST(MotionPriorTest, NearestSampleModeUsesTheClosestVioPose) {
    const Eigen::Isometry3d T_sonar_camera = sim::DefaultSonarCamera();
    MotionPriorConfig config;
    config.nearest_sample = true;
    const VioPrior prior(CameraTrajectory(T_sonar_camera), T_sonar_camera, config);
    const auto increment = prior.Increment(1.01, 1.21);  // nearest samples: 1.0 and 1.2
    ASSERT_TRUE(increment.has_value());
    EXPECT_LT(PoseDifference(*increment, SonarPose(1.0).inverse() * SonarPose(1.2)), 1e-9);
}

TEST(MotionPriorTest, GapsAndJumpsGiveNoIncrement) {
    const Eigen::Isometry3d T_sonar_camera = sim::DefaultSonarCamera();
    const VioPrior gapped(CameraTrajectory(T_sonar_camera, 4.0, 5.0), T_sonar_camera,
                          MotionPriorConfig{});
    EXPECT_FALSE(gapped.Increment(3.9, 4.1).has_value());    // inside the gap
    EXPECT_FALSE(gapped.Increment(3.95, 5.05).has_value());  // across it
    EXPECT_TRUE(gapped.Increment(5.1, 5.3).has_value());
    EXPECT_FALSE(gapped.Increment(9.9, 10.5).has_value());  // past the end

    // A jump: the VIO re-initialises 1 m away between two regular samples.
    Trajectory jumping;
    for (int k = 0; k <= 60; ++k) {
        const double t = k / 30.0;
        Eigen::Isometry3d T = SonarPose(t) * T_sonar_camera;
        if (t > 1.0) T.translation().x() += 1.0;
        ASSERT_TRUE(jumping.Append(t, T).ok());
    }
    const VioPrior jumped(jumping, T_sonar_camera, MotionPriorConfig{});
    EXPECT_FALSE(jumped.Increment(0.9, 1.1).has_value());
    EXPECT_TRUE(jumped.Increment(0.5, 0.7).has_value());
}

}  // namespace
}  // namespace sonarmap::frontend
