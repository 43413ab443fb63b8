#include "io/tum.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/io/test_util.hpp"

namespace sonarmap::io {
namespace {

using testing::HasText;
using testing::TempDir;
using testing::WriteBytes;

Trajectory MakeTrajectory() {
    Trajectory trajectory;
    for (int i = 0; i < 50; ++i) {
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.linear() = (Eigen::AngleAxisd(0.1 * i + 0.3, Eigen::Vector3d(1, 2, 3).normalized()) *
                         Eigen::AngleAxisd(3.0 - 0.13 * i, Eigen::Vector3d::UnitZ()))
                            .toRotationMatrix();
        pose.translation() = Eigen::Vector3d(123.456789012345 + i, -0.000123456789 * i, 1e-7 * i);
        EXPECT_TRUE(trajectory.Append(1.7e9 + 0.2 * i + 1e-9 * i, pose).ok());
    }
    return trajectory;
}

TEST(TumTest, RoundTripTo1e9) {
    TempDir dir;
    const Trajectory trajectory = MakeTrajectory();
    ASSERT_TRUE(WriteTum(dir.File("t.tum"), trajectory).ok());
    Result<Trajectory> read = ReadTum(dir.File("t.tum"));
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    ASSERT_EQ(read->size(), trajectory.size());
    for (size_t i = 0; i < trajectory.size(); ++i) {
        EXPECT_NEAR((*read)[i].stamp_s, trajectory[i].stamp_s, 1e-6);  // 1.7e9 s: ulp ~2e-7
        EXPECT_LT(((*read)[i].pose.matrix() - trajectory[i].pose.matrix()).cwiseAbs().maxCoeff(),
                  1e-9);
    }
}

TEST(TumTest, SmallStampsRoundTripTo1e9) {
    TempDir dir;
    Trajectory trajectory;
    ASSERT_TRUE(trajectory.Append(0.123456789, Eigen::Isometry3d::Identity()).ok());
    ASSERT_TRUE(trajectory.Append(12.000000001, Eigen::Isometry3d::Identity()).ok());
    ASSERT_TRUE(WriteTum(dir.File("t.tum"), trajectory).ok());
    Result<Trajectory> read = ReadTum(dir.File("t.tum"));
    ASSERT_TRUE(read.ok());
    EXPECT_NEAR((*read)[0].stamp_s, 0.123456789, 1e-12);
    EXPECT_NEAR((*read)[1].stamp_s, 12.000000001, 1e-12);
}

TEST(TumTest, SkipsCommentsAndBlankLinesAndNormalisesQuaternions) {
    TempDir dir;
    const std::string path = dir.File("t.tum");
    WriteBytes(path, "# header\n\n1.0 1 2 3 0 0 0 1.05\n  \n2.0 1 2 3 0 0 0.7071068 0.7071068\n");
    Result<Trajectory> read = ReadTum(path);
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    ASSERT_EQ(read->size(), 2u);
    EXPECT_TRUE((*read)[0].pose.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    EXPECT_NEAR((*read)[1].pose.linear()(1, 0), 1.0, 1e-6);  // 90 deg about z
    EXPECT_EQ((*read)[1].pose.translation(), Eigen::Vector3d(1, 2, 3));
}

struct BadCase {
    const char* content;
    const char* message;  // expected after "path:"
};

TEST(TumTest, BadLinesAreErrorsNamingFileAndLine) {
    TempDir dir;
    const std::string path = dir.File("bad.tum");
    const BadCase cases[] = {
        {"1 0 0 0 0 0 0 1\n2 nan 0 0 0 0 0 1\n", ":2: tx: 'nan' is not a finite number"},
        {"# c\n1 0 0 0 0 0 0 1\n2.2 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n",
         ":4: timestamp 2.000000000 is not after 2.200000000 of line 3"},
        {"1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", ":2: timestamp"},
        {"1 0 0 0 0 0 1\n", ":1: expected 8 columns"},
        {"1 0 0 0 0 0 0 1 5\n", ":1: expected 8 columns"},
        {"1 0 0 0 0 0 0 2\n", ":1: quaternion norm 2"},
        {"1 0 0 0 0 0 0 0\n", ":1: quaternion norm 0"},
        {"1 0 0 0 0 0 0 abc\n", ":1: qw: 'abc'"},
    };
    for (const BadCase& c : cases) {
        WriteBytes(path, c.content);
        Result<Trajectory> read = ReadTum(path);
        ASSERT_FALSE(read.ok()) << c.content;
        EXPECT_EQ(read.status().code(), ErrorCode::kParseError);
        EXPECT_TRUE(HasText(read.status().message(), path + c.message));
    }
    EXPECT_EQ(ReadTum(dir.File("none.tum")).status().code(), ErrorCode::kNotFound);
}

}  // namespace
}  // namespace sonarmap::io
