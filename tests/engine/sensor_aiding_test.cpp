// The gyro side of engine::SensorAiding: its rates integrated between scans, gaps, and what
// it refuses.
#include "engine/sensor_aiding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

namespace sonarmap::engine {
namespace {

double AngleDeg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI; }

SensorAiding Aiding() {
    return SensorAiding(frontend::MotionPriorConfig{}, Eigen::Isometry3d::Identity(), 0.0);
}

// Samples at 100 Hz from t = 0, midpoint-stamped (as the simulator writes them).
void PushRate(SensorAiding* aiding, double from_s, double to_s,
              const std::function<Eigen::Vector3d(double)>& rate) {
    for (double t = from_s + 0.005; t < to_s; t += 0.01) {
        ASSERT_TRUE(aiding->PushGyro(t, rate(t)).ok());
    }
}

TEST(SensorAidingGyroTest, AConstantRateIntegratesToItsRotation) {
    SensorAiding aiding = Aiding();
    const Eigen::Vector3d w(0.1, -0.3, 0.5);  // rad/s
    PushRate(&aiding, 0.0, 2.0, [&](double) { return w; });
    // Between samples and over a sample boundary alike: exp(w dt).
    for (const auto& [from, to] : {std::pair{0.2, 0.4}, {0.213, 0.4137}, {1.0, 1.9}}) {
        const auto R = aiding.GyroRotation(from, to);
        ASSERT_TRUE(R.has_value()) << from;
        const Eigen::Vector3d angle_axis = w * (to - from);
        const Eigen::Matrix3d expected =
            Eigen::AngleAxisd(angle_axis.norm(), angle_axis.normalized()).toRotationMatrix();
        EXPECT_LT(AngleDeg(expected.transpose() * *R), 1e-9) << from << " " << to;
    }
    // The scan's aiding carries it (and none for the first scan).
    const frontend::ScanAiding scan = aiding.ForScan(0.4, 0.2, false, false);
    ASSERT_TRUE(scan.gyro_rotation.has_value());
    EXPECT_NEAR(AngleDeg(*scan.gyro_rotation), w.norm() * 0.2 * 180.0 / M_PI, 1e-9);
    EXPECT_FALSE(aiding.ForScan(0.4, std::nullopt, false, false).gyro_rotation.has_value());
}

TEST(SensorAidingGyroTest, ANonConstantTurnIntegratesToTheTruthBetweenScans) {
    // Yaw rate ramping up and a roll wobble: the truth is the same rate integrated finely.
    SensorAiding aiding = Aiding();
    const auto rate = [](double t) {
        return Eigen::Vector3d(0.2 * std::sin(3.0 * t), 0.0, 0.4 * t);
    };
    PushRate(&aiding, 0.0, 3.0, rate);
    Eigen::Quaterniond truth = Eigen::Quaterniond::Identity();
    const double from = 1.1, to = 1.3, dt = 1e-5;
    for (double t = from; t < to - 0.5 * dt; t += dt) {
        const Eigen::Vector3d step = rate(t + 0.5 * dt) * dt;
        truth = truth * Eigen::Quaterniond(Eigen::AngleAxisd(step.norm(), step.normalized()));
    }
    const auto R = aiding.GyroRotation(from, to);
    ASSERT_TRUE(R.has_value());
    EXPECT_GT(AngleDeg(truth.toRotationMatrix()), 5.0);
    EXPECT_LT(AngleDeg(truth.toRotationMatrix().transpose() * *R), 2e-3);
}

TEST(SensorAidingGyroTest, GapsAndUncoveredIntervalsGiveNothing) {
    SensorAiding aiding = Aiding();  // prior.max_gap_s 0.2
    PushRate(&aiding, 0.0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 0.2); });
    PushRate(&aiding, 1.5, 2.0, [](double) { return Eigen::Vector3d(0, 0, 0.2); });
    EXPECT_TRUE(aiding.GyroRotation(0.5, 0.7).has_value());
    EXPECT_FALSE(aiding.GyroRotation(0.9, 1.6).has_value()) << "0.5 s without samples";
    EXPECT_FALSE(aiding.GyroRotation(1.9, 2.1).has_value()) << "after the last sample";
    EXPECT_FALSE(aiding.GyroRotation(0.0, 0.2).has_value()) << "before the first sample";
    EXPECT_FALSE(aiding.GyroRotation(0.7, 0.5).has_value()) << "backwards";
    // Forgetting keeps what the next scan needs: from the last sample before the stamp on.
    aiding.Forget(1.7);
    EXPECT_TRUE(aiding.GyroRotation(1.7, 1.9).has_value());
    EXPECT_FALSE(aiding.GyroRotation(0.5, 0.7).has_value());
}

TEST(SensorAidingGyroTest, BadSamplesAreRefusedAndNameTheStamp) {
    SensorAiding aiding = Aiding();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Status status = aiding.PushGyro(1.0, Eigen::Vector3d(0, nan, 0));
    EXPECT_EQ(status.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(status.message().find("gyro sample at 1.000000 s: the rate is not finite"),
              std::string::npos)
        << status.message();
    EXPECT_FALSE(aiding.PushGyro(nan, Eigen::Vector3d::Zero()).ok());
    EXPECT_FALSE(
        aiding.PushGyro(1.0, Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0)).ok());
    ASSERT_TRUE(aiding.PushGyro(1.0, Eigen::Vector3d::Zero()).ok());
    status = aiding.PushGyro(1.0, Eigen::Vector3d::Zero());
    EXPECT_NE(status.message().find("not after the previous one"), std::string::npos)
        << status.message();
    EXPECT_FALSE(aiding.PushGyro(0.5, Eigen::Vector3d::Zero()).ok());
}

}  // namespace
}  // namespace sonarmap::engine
