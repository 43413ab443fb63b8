// Internal to io/rosbag_*.cpp (not part of io's interface): the pieces of ReadRosbag shared by
// its translation units. rosbag::Bag is only forward-declared: this header pulls in no ROS.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "core/status.hpp"
#include "io/rosbag_reader.hpp"

namespace rosbag {
class Bag;
}  // namespace rosbag

namespace sonarmap::io::rosbag_internal {

// Walks the records of a bag 2.0 file (io/rosbag_check.cpp): every record inside the file,
// every chunk decompresses to its size and holds whole records, every index entry points at
// a message of its chunk. rosbag trusts its index and reads out of bounds otherwise. Files
// that are not bag 2.0 pass (rosbag's own open says what they are).
[[nodiscard]] Status CheckBagStructure(const std::string& path);

// "/a (sensor_msgs/Imu), /b (nav_msgs/Odometry)": what the bag holds, for error messages.
std::string DescribeTopics(const rosbag::Bag& bag);

// Which accepted type each topic of `options` carries: the cloud topic carries
// sensor_msgs/PointCloud2; `prior` indexes {nav_msgs/Odometry, geometry_msgs/PoseStamped},
// `depth` {sensor_msgs/FluidPressure, std_msgs/Float32, std_msgs/Float64}; nullopt for a topic
// not asked for. Errors: a missing topic (listing the bag's topics), a wrong type (expected and
// found datatype and md5).
struct TopicKinds {
    std::optional<size_t> prior, depth, imu;
};
[[nodiscard]] Result<TopicKinds> CheckTopics(const std::string& path, const rosbag::Bag& bag,
                                             const RosbagReadOptions& options);

// Read the prior / depth topic (of the type `kind` says) into summary->prior / depth, sorted
// by stamp, repeated stamps dropped, warnings into summary->warnings.
[[nodiscard]] Status ReadPrior(const std::string& path, const rosbag::Bag& bag,
                               const std::string& topic, size_t kind, RosbagSummary* summary);
[[nodiscard]] Status ReadDepth(const std::string& path, const rosbag::Bag& bag,
                               const std::string& topic, size_t kind,
                               const PressureToDepth& pressure, RosbagSummary* summary);

// The IMU topic's angular rates into summary->gyro, as ReadDepth.
[[nodiscard]] Status ReadGyro(const std::string& path, const rosbag::Bag& bag,
                              const std::string& topic, RosbagSummary* summary);

}  // namespace sonarmap::io::rosbag_internal
