// `sonarmap convert run.bag ...` end to end: the command line (SONARMAP_CLI) turns a bag written
// by rosbag's C++ writer into a dataset folder that io::Dataset::Open accepts and that holds the
// simulated scans, prior and depth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/dataset.hpp"
#include "tests/io/bag_test_util.hpp"
#include "tests/io/test_util.hpp"

namespace sonarmap::io::testing {
namespace {

// Runs the CLI with `arguments`; its stdout and stderr go to `log`. Returns the exit code.
int RunCli(const std::string& arguments, const std::string& log) {
    const std::string command = std::string(SONARMAP_CLI) + " " + arguments + " >" + log + " 2>&1";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// An IMU mounted turned 90 deg about the sonar's z and tilted 20 deg, 0.1 m behind it.
Eigen::Isometry3d ImuExtrinsic() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(-0.1, 0.0, 0.0);
    return T;
}

// ImuExtrinsic() as --imu-extrinsic takes it: tx,ty,tz,qx,qy,qz,qw.
std::string ImuExtrinsicText() {
    const Eigen::Isometry3d T = ImuExtrinsic();
    const Eigen::Quaterniond q(T.linear());
    char text[256];
    std::snprintf(text, sizeof(text), "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g",
                  T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(),
                  q.z(), q.w());
    return text;
}

TEST(ConvertBagCliTest, WritesADatasetWithTheScansPriorAndDepth) {
    const SimulatedRun& run = SimulatedContainer();
    TempDir dir;
    BagContent content;
    content.yaw_pitch = true;
    content.T_sonar_imu = ImuExtrinsic();
    WriteBag(dir.File("run.bag"), run, content);
    // The simulated prior is of a camera: its extrinsic goes into dataset.yaml.
    const Eigen::Quaterniond q(run.T_sonar_camera.linear());
    const Eigen::Vector3d t = run.T_sonar_camera.translation();
    const std::string extrinsic = std::to_string(t.x()) + "," + std::to_string(t.y()) + "," +
                                  std::to_string(t.z()) + "," + std::to_string(q.x()) + "," +
                                  std::to_string(q.y()) + "," + std::to_string(q.z()) + "," +
                                  std::to_string(q.w());
    ASSERT_EQ(RunCli("convert " + dir.File("run.bag") + " --cloud-topic " + kCloudTopic +
                         " --prior-topic " + kPriorTopic + " --depth-topic " + kDepthTopic +
                         " --prior-extrinsic " + extrinsic + " --imu-topic " + kImuTopic +
                         " --imu-extrinsic " + ImuExtrinsicText() + " --out " + dir.File("dataset"),
                     dir.File("log")),
              0)
        << ReadBytes(dir.File("log"));
    EXPECT_TRUE(HasText(ReadBytes(dir.File("log")), "converted 5 scans (5 range images"));

    const auto dataset = Dataset::Open(dir.File("dataset"));
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    ASSERT_EQ(dataset->ScanCount(), run.scans.size());
    const double half_step_m = 0.5 * dataset->info().sensor.range_scale_m;
    for (size_t i = 0; i < run.scans.size(); ++i) {
        EXPECT_NEAR(dataset->scans()[i].stamp_s, kBagEpochS + run.scans[i].stamp_s, 1e-9);
        const auto scan = dataset->LoadScan(i);
        ASSERT_TRUE(scan.ok()) << scan.status().ToString();
        ASSERT_EQ(scan->range.range_m.size(), run.scans[i].range.range_m.size());
        for (size_t p = 0; p < scan->range.range_m.size(); ++p) {
            // Both went through the same 16-bit PNG quantisation.
            ASSERT_NEAR(scan->range.range_m[p], run.scans[i].range.range_m[p], half_step_m);
        }
    }
    const auto prior = dataset->LoadPriorOdometry();
    ASSERT_TRUE(prior.ok()) << prior.status().ToString();
    EXPECT_EQ(prior->size(), run.prior.size());
    EXPECT_TRUE(dataset->info().prior_odometry->T_sonar_camera.isApprox(run.T_sonar_camera, 1e-5));
    const auto depth = dataset->LoadDepth();
    ASSERT_TRUE(depth.ok()) << depth.status().ToString();
    ASSERT_EQ(depth->size(), run.depth.size());
    EXPECT_NEAR((*depth)[3].depth_m, run.depth[3].depth_m, 1e-6);
    // The IMU's rates, written in a turned frame, come back in the sonar frame; the NaN one
    // is skipped with a warning.
    const auto gyro = dataset->LoadGyro();
    ASSERT_TRUE(gyro.ok()) << gyro.status().ToString();
    ASSERT_EQ(gyro->size(), run.gyro.size());
    for (size_t i = 0; i < gyro->size(); i += 97) {
        EXPECT_NEAR((*gyro)[i].stamp_s, kBagEpochS + run.gyro[i].stamp_s, 1e-6) << i;
        EXPECT_LT(((*gyro)[i].rate_rad_s - run.gyro[i].rate_rad_s).norm(), 1e-6) << i;
    }
    EXPECT_TRUE(HasText(ReadBytes(dir.File("log")),
                        "IMU topic '/imu': 1 angular rates were not finite; skipped"))
        << ReadBytes(dir.File("log"));
}

TEST(ConvertBagCliTest, BadTopicIsOneLineAndExitCodeOne) {
    TempDir dir;
    WriteBag(dir.File("run.bag"), SimulatedContainer(), BagContent{});
    EXPECT_EQ(RunCli("convert " + dir.File("run.bag") + " --cloud-topic /nope --out " +
                         dir.File("dataset"),
                     dir.File("log")),
              1);
    const std::string log = ReadBytes(dir.File("log"));
    EXPECT_TRUE(HasText(log, "sonarmap convert: not found: "));
    EXPECT_TRUE(
        HasText(log, "no cloud topic '/nope' in the bag; it has: /imu (sensor_msgs/Imu), /odom"));
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1);
    EXPECT_FALSE(Dataset::Open(dir.File("dataset")).ok());  // no dataset.yaml written

    // Without --cloud-topic the message lists the topics to choose from.
    EXPECT_EQ(
        RunCli("convert " + dir.File("run.bag") + " --out " + dir.File("dataset"), dir.File("log")),
        1);
    EXPECT_TRUE(HasText(ReadBytes(dir.File("log")),
                        "no cloud topic given; the bag has: /imu (sensor_msgs/Imu), "
                        "/odom (nav_msgs/Odometry)"));
}

}  // namespace
}  // namespace sonarmap::io::testing
