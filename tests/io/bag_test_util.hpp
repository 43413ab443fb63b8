// Helpers of the ROS bag tests: a small simulated dive, and rosbag's own C++ writer turning it
// into a bag (PointCloud2 scans, Odometry prior, FluidPressure depth, Imu rates).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "core/trajectory.hpp"
#include "io/dataset.hpp"
#include "io/rosbag_reader.hpp"

namespace sonarmap::io::testing {

// A few scans of the container scene (sonarmap::sim, fixed seed), simulated once a process.
struct SimulatedRun {
    SensorModel sensor;
    std::vector<Scan> scans;  // range images
    Trajectory prior;         // T_odom_camera
    Eigen::Isometry3d T_sonar_camera = Eigen::Isometry3d::Identity();
    std::vector<DepthSample> depth;
    std::vector<GyroSample> gyro;  // sonar frame
};
const SimulatedRun& SimulatedContainer();

struct BagContent {
    bool yaw_pitch = false;      // add yaw and pitch fields
    bool degrees = false;        // ... in degrees instead of radians
    double yaw_offset_px = 0.0;  // shift yaw off the pixel centres
    bool prior = true;           // /odom (nav_msgs/Odometry)
    bool depth = true;           // /pressure (sensor_msgs/FluidPressure)
    // /imu (sensor_msgs/Imu): the gyro's rates in an IMU frame T_sonar_imu, then one message
    // with a NaN rate after the last.
    bool imu = true;
    Eigen::Isometry3d T_sonar_imu = Eigen::Isometry3d::Identity();
    int nan_points_per_scan = 0;  // extra points with NaN x
    bool reverse_scan_stamps = false;
    bool lz4 = false;  // LZ4-compressed chunks
};

// Added to every stamp written: a bag refuses ROS time 0 (the simulated depth starts there).
constexpr double kBagEpochS = 1000.0;

constexpr const char* kCloudTopic = "/sonar/points";
constexpr const char* kPriorTopic = "/odom";
constexpr const char* kDepthTopic = "/pressure";
constexpr const char* kImuTopic = "/imu";

// The intensity written for pixel (px, py): an integer 0..255, so it maps to a strength image.
inline float TestIntensity(int px, int py) { return static_cast<float>((px + 3 * py) % 256); }

// Writes `run` as a bag at `path` with rosbag::Bag::write.
void WriteBag(const std::string& path, const SimulatedRun& run, const BagContent& content,
              const PressureToDepth& pressure = {});

}  // namespace sonarmap::io::testing
