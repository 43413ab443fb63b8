// ROS 1 bags (docs/converters.md): sonar scans from a sensor_msgs/PointCloud2 topic, the prior
// odometry from nav_msgs/Odometry or geometry_msgs/PoseStamped, depth from
// sensor_msgs/FluidPressure or std_msgs/Float32 / Float64, the gyro from sensor_msgs/Imu's
// angular_velocity (in the IMU message's frame). ROS itself stays inside
// io/rosbag_reader.cpp: this header and its callers never see a ROS type.
//
// Stamps come from the message headers (std_msgs/Float* have none: their bag receive time is
// used). Scans are streamed in bag order and their header stamps must strictly increase (the
// dataset needs it, and reordering a sensor's own output would hide a clock fault): a scan
// that is not after the previous one is an error naming the topic, message and both stamps.
// Prior and depth samples are few and come from other clocks: they are sorted by stamp, with
// a warning saying how many were out of order; a sample repeating a stamp is dropped (warned).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "core/status.hpp"
#include "core/trajectory.hpp"
#include "io/dataset.hpp"

namespace sonarmap::io {

// Depth from absolute pressure (hydrostatics): depth_m = (p - surface_pressure) / (rho g).
struct PressureToDepth {
    double water_density_kg_m3 = 1025.0;    // sea water (fresh water: 997)
    double gravity_m_s2 = 9.80665;          // standard gravity
    double surface_pressure_pa = 101325.0;  // air pressure at the surface (standard atmosphere)

    double DepthM(double pressure_pa) const {
        return (pressure_pa - surface_pressure_pa) / (water_density_kg_m3 * gravity_m_s2);
    }
    [[nodiscard]] bool IsValid(std::string* why) const;
};

struct RosbagReadOptions {
    std::string cloud_topic;  // required: sensor_msgs/PointCloud2
    std::string prior_topic;  // optional: nav_msgs/Odometry or geometry_msgs/PoseStamped
    std::string depth_topic;  // optional: sensor_msgs/FluidPressure or std_msgs/Float32|Float64
    std::string imu_topic;    // optional: sensor_msgs/Imu (its angular_velocity: gyro.csv)
    PressureToDepth pressure;
    // The grid that clouds with yaw/pitch fields are mapped back onto (Sonar 3D-15 default).
    SensorModel sensor;
    // A point keeps its beam when its yaw/pitch land within this many pixels of a pixel centre
    // and its x y z lie on that pixel's ray (within grid_tolerance_m + 1e-5 x range).
    double grid_tolerance_px = 0.01;
    double grid_tolerance_m = 1e-4;
};

// What a read found besides the scans.
struct RosbagSummary {
    size_t cloud_messages = 0;
    size_t range_image_scans = 0;       // clouds whose yaw/pitch fit the grid: range images
    size_t point_scans = 0;             // the others: point sets
    size_t empty_clouds_skipped = 0;    // point clouds without a single valid point
    size_t nan_points_dropped = 0;      // points with a NaN or infinite x, y or z
    Trajectory prior;                   // T_odom_body of the prior topic, sorted by stamp
    std::vector<DepthSample> depth;     // sorted by stamp
    std::vector<GyroSample> gyro;       // the IMU topic's rates, sorted by stamp
    std::vector<std::string> warnings;  // one line each, naming the bag and topic
};

// Receives each scan (index = 0, 1, ... in bag order); an error stops the read and is returned.
using ScanSink = std::function<Status(Scan&& scan)>;

// The checks ReadRosbag makes before it reads anything: the bag opens, and each topic of
// `options` exists with an accepted type. Lets a converter fail before it touches its output.
// Returns the number of messages on the cloud topic.
[[nodiscard]] Result<size_t> CheckRosbagTopics(const std::string& path,
                                               const RosbagReadOptions& options);

// Reads the topics of `options` from the bag at `path`. Errors name the bag and say what is
// wrong: a missing topic (listing the topics the bag has, with their types), a topic of
// another message type (expected and found datatype and md5), a truncated or corrupt bag, a
// malformed cloud (the message index), stamps out of order (see above). The file's records are
// checked before rosbag reads it (io/rosbag_check.cpp: rosbag trusts a bag's index and would
// read out of bounds on a damaged one). Never throws.
[[nodiscard]] Result<RosbagSummary> ReadRosbag(const std::string& path,
                                               const RosbagReadOptions& options,
                                               const ScanSink& sink);

}  // namespace sonarmap::io
