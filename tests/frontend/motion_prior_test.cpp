// Motion priors: constant velocity and the VIO prior conjugated by the camera-sonar extrinsic.
#include "frontend/motion_prior.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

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

// Eq. (8c): the roll damping scales the roll rate about the boresight (sonar x) alone, on top
// of Eq. (8b), in the sonar's frame wherever the sonar points.
TEST(MotionPriorTest, RollRateDampingDropsTheRollAboutTheBoresightOnly) {
    const Eigen::Isometry3d a = SonarPose(3.7);
    ASSERT_GT(Eigen::AngleAxisd(a.rotation()).angle(), 0.1);  // not the world's axes
    const Eigen::Vector3d w(0.02, -0.03, 0.08);               // rad a scan: roll, pitch, heading
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    step.translation() = Eigen::Vector3d(0.1, 0.02, -0.01);
    const Eigen::Isometry3d b = a * step;
    const auto increment_rate = [&](double tilt, double roll) {
        const Eigen::Isometry3d increment =
            b.inverse() * ConstantVelocityPrediction(a, b, tilt, roll);
        EXPECT_LT((increment.translation() - step.translation()).norm(), 1e-12) << tilt << roll;
        const Eigen::AngleAxisd turn(increment.linear());
        return Eigen::Vector3d(turn.angle() * turn.axis());
    };
    EXPECT_LT((increment_rate(0.0, 0.0) - w).norm(), 1e-12);
    EXPECT_LT((increment_rate(0.0, 0.5) - Eigen::Vector3d(0.01, -0.03, 0.08)).norm(), 1e-12);
    EXPECT_LT((increment_rate(0.0, 1.0) - Eigen::Vector3d(0.0, -0.03, 0.08)).norm(), 1e-12);
    EXPECT_LT((increment_rate(0.5, 0.5) - Eigen::Vector3d(0.005, -0.015, 0.08)).norm(), 1e-12);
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

// Eq. (10b, 10c): a VIO whose translations are 4 % long, and an ICP that goes only 30 % of the
// way from the guess to the truth along the step (a tunnel), with 5 mm of noise a scan. The
// correction still settles at the VIO's true scale, because it stops moving only where ICP
// stops correcting the guess.
TEST(VioScaleCorrectionTest, LearnsTheVioScaleWhereIcpStopsShortOfIt) {
    MotionPriorConfig config;
    config.vio_scale_window_m = 20.0;
    VioScaleCorrection correction(config);
    ASSERT_TRUE(correction.enabled());
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.005);
    const double vio_scale = 1.04;
    for (int k = 0; k < 3000; ++k) {  // 300 m at 0.1 m a scan, turning slowly
        const double heading = 0.002 * k;
        const Eigen::Vector3d truth =
            0.1 * Eigen::Vector3d(std::cos(heading), std::sin(heading), 0.1 * std::sin(0.01 * k));
        Eigen::Isometry3d vio = Eigen::Isometry3d::Identity();
        vio.translation() = vio_scale * truth;
        const Eigen::Vector3d predicted = correction.Apply(vio).translation();
        const Eigen::Vector3d registered =
            predicted + 0.3 * (truth - predicted) + Eigen::Vector3d(noise(rng), noise(rng), 0.0);
        correction.Learn(predicted, registered);
    }
    EXPECT_NEAR(correction.scale() * vio_scale, 1.0, 2e-3) << "c = " << correction.scale();

    // An ICP that keeps every guess teaches nothing: c stays where it was.
    const double learnt = correction.scale();
    const Eigen::Vector3d step(0.1, 0.0, 0.0);
    for (int k = 0; k < 1000; ++k) correction.Learn(step, step);
    EXPECT_DOUBLE_EQ(correction.scale(), learnt);
}

TEST(VioScaleCorrectionTest, IgnoresShortStepsAndBadInputAndStaysWithinItsBounds) {
    MotionPriorConfig config;
    VioScaleCorrection off(config);  // vio_scale_window_m 0: off
    EXPECT_FALSE(off.enabled());
    off.Learn(Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d(0.2, 0.0, 0.0));
    EXPECT_DOUBLE_EQ(off.scale(), 1.0);
    Eigen::Isometry3d increment = Eigen::Isometry3d::Identity();
    increment.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
    EXPECT_TRUE(off.Apply(increment).isApprox(increment));

    config.vio_scale_window_m = 10.0;
    VioScaleCorrection on(config);
    on.Learn(Eigen::Vector3d(0.01, 0.0, 0.0), Eigen::Vector3d(0.02, 0.0, 0.0));  // < 2 cm
    EXPECT_DOUBLE_EQ(on.scale(), 1.0);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    on.Learn(Eigen::Vector3d(nan, 0.0, 0.0), Eigen::Vector3d(0.1, 0.0, 0.0));
    on.Learn(Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d(0.1, nan, 0.0));
    EXPECT_DOUBLE_EQ(on.scale(), 1.0);
    // One step's lesson is at most 20 % of it, times step / window.
    on.Learn(Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d(1.0, 0.0, 0.0));
    EXPECT_NEAR(on.scale(), 1.0 + 0.2 * 0.01, 1e-12);
    // Registrations that halve every step drive c to its bound, not past it.
    for (int k = 0; k < 10000; ++k) {
        on.Learn(Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d(0.05, 0.0, 0.0));
    }
    EXPECT_DOUBLE_EQ(on.scale(), 1.0 - config.vio_scale_max_error);
    EXPECT_TRUE(std::isfinite(on.Apply(increment).translation().norm()));
    EXPECT_NEAR(on.Apply(increment).translation().norm(),
                (1.0 - config.vio_scale_max_error) * increment.translation().norm(), 1e-12);
}

}  // namespace
}  // namespace sonarmap::frontend
