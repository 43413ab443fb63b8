#include "core/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace sonarmap {
namespace {

Eigen::Isometry3d Pose(double x, double y, double z, double yaw_rad) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(x, y, z);
    return pose;
}

TEST(TrajectoryTest, InterpolatesTranslationLinearlyAndRotationBySlerp) {
    Trajectory trajectory;
    ASSERT_TRUE(trajectory.Append(1.0, Pose(0, 0, 0, 0.0)).ok());
    ASSERT_TRUE(trajectory.Append(3.0, Pose(2, 4, -2, M_PI / 2)).ok());
    const auto mid = trajectory.Interpolate(1.5);
    ASSERT_TRUE(mid.has_value());
    EXPECT_NEAR((mid->translation() - Eigen::Vector3d(0.5, 1.0, -0.5)).norm(), 0.0, 1e-12);
    const Eigen::AngleAxisd rotation(mid->linear());
    EXPECT_NEAR(rotation.angle(), M_PI / 8, 1e-12);
    EXPECT_NEAR(rotation.axis().z(), 1.0, 1e-12);
    // Exact samples come back exactly; outside the span there is nothing.
    EXPECT_TRUE(trajectory.Interpolate(3.0)->isApprox(Pose(2, 4, -2, M_PI / 2)));
    EXPECT_FALSE(trajectory.Interpolate(0.999).has_value());
    EXPECT_FALSE(trajectory.Interpolate(3.001).has_value());
    EXPECT_FALSE(trajectory.Interpolate(std::nan("")).has_value());
    // A gap wider than allowed gives nothing.
    EXPECT_FALSE(trajectory.Interpolate(2.0, 1.0).has_value());
}

TEST(TrajectoryTest, NearestPicksTheClosestSample) {
    Trajectory trajectory;
    ASSERT_TRUE(trajectory.Append(0.0, Pose(0, 0, 0, 0)).ok());
    ASSERT_TRUE(trajectory.Append(1.0, Pose(1, 0, 0, 0)).ok());
    EXPECT_NEAR(trajectory.Nearest(0.4)->translation().x(), 0.0, 1e-12);
    EXPECT_NEAR(trajectory.Nearest(0.6)->translation().x(), 1.0, 1e-12);
    EXPECT_NEAR(trajectory.Nearest(5.0)->translation().x(), 1.0, 1e-12);
    EXPECT_FALSE(trajectory.Nearest(5.0, 0.5).has_value());
}

TEST(TrajectoryTest, RejectsOutOfOrderStampsAndBadPoses) {
    Trajectory trajectory;
    ASSERT_TRUE(trajectory.Append(1.0, Pose(0, 0, 0, 0)).ok());
    const Status same = trajectory.Append(1.0, Pose(0, 0, 0, 0));
    EXPECT_FALSE(same.ok());
    EXPECT_NE(same.message().find("not after"), std::string::npos);
    EXPECT_FALSE(trajectory.Append(0.5, Pose(0, 0, 0, 0)).ok());
    Eigen::Isometry3d nan_pose = Pose(0, 0, 0, 0);
    nan_pose.translation().x() = std::nan("");
    EXPECT_FALSE(trajectory.Append(2.0, nan_pose).ok());
    Eigen::Isometry3d scaled = Pose(0, 0, 0, 0);
    scaled.linear() *= 2.0;
    EXPECT_FALSE(trajectory.Append(2.0, scaled).ok());
    EXPECT_EQ(trajectory.size(), 1u);
}

TEST(TrajectoryTest, PathLengthSumsTheSegments) {
    Trajectory trajectory;
    ASSERT_TRUE(trajectory.Append(0.0, Pose(0, 0, 0, 0)).ok());
    ASSERT_TRUE(trajectory.Append(1.0, Pose(3, 4, 0, 0)).ok());
    ASSERT_TRUE(trajectory.Append(2.0, Pose(3, 4, 2, 0)).ok());
    EXPECT_NEAR(trajectory.PathLengthM(), 7.0, 1e-12);
}

}  // namespace
}  // namespace sonarmap
