// Topic checks of ReadRosbag (io/rosbag_internal.hpp).
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Float32.h>
#include <std_msgs/Float64.h>

#include <map>
#include <vector>

#include "io/rosbag_internal.hpp"

namespace sonarmap::io::rosbag_internal {
namespace {

// A message type a topic may carry: its ROS datatype and md5 sum.
struct MessageType {
    std::string datatype;
    std::string md5;
};

template <typename M>
MessageType TypeOf() {
    return {ros::message_traits::DataType<M>::value(), ros::message_traits::MD5Sum<M>::value()};
}

const std::vector<MessageType>& CloudTypes() {
    static const std::vector<MessageType> types = {TypeOf<sensor_msgs::PointCloud2>()};
    return types;
}
const std::vector<MessageType>& PriorTypes() {
    static const std::vector<MessageType> types = {TypeOf<nav_msgs::Odometry>(),
                                                   TypeOf<geometry_msgs::PoseStamped>()};
    return types;
}
const std::vector<MessageType>& DepthTypes() {
    static const std::vector<MessageType> types = {TypeOf<sensor_msgs::FluidPressure>(),
                                                   TypeOf<std_msgs::Float32>(),
                                                   TypeOf<std_msgs::Float64>()};
    return types;
}

const std::vector<MessageType>& ImuTypes() {
    static const std::vector<MessageType> types = {TypeOf<sensor_msgs::Imu>()};
    return types;
}

// Which of `accepted` the topic carries (its index), or an error naming what it carries.
Result<size_t> CheckTopic(const std::string& path, const rosbag::Bag& bag, const std::string& topic,
                          const char* role, const std::vector<MessageType>& accepted) {
    rosbag::View view(bag, rosbag::TopicQuery(topic));
    const std::vector<const rosbag::ConnectionInfo*> connections = view.getConnections();
    if (connections.empty()) {
        return NotFound(path + ": no " + role + " topic '" + topic +
                        "' in the bag; it has: " + DescribeTopics(bag));
    }
    std::string expected;
    for (const MessageType& type : accepted) {
        expected += (expected.empty() ? "" : " or ") + type.datatype + " (md5 " + type.md5 + ")";
    }
    std::optional<size_t> found;
    for (const rosbag::ConnectionInfo* c : connections) {
        std::optional<size_t> match;
        for (size_t i = 0; i < accepted.size(); ++i) {
            if (c->datatype == accepted[i].datatype && c->md5sum == accepted[i].md5) match = i;
        }
        if (!match || (found && *found != *match)) {
            return InvalidArgument(path + ": " + role + " topic '" + topic + "' carries " +
                                   c->datatype + " (md5 " + c->md5sum + "), expected " + expected);
        }
        found = match;
    }
    return *found;
}

}  // namespace

// "/a (sensor_msgs/Imu), /b (nav_msgs/Odometry)": what the bag holds, for error messages.
std::string DescribeTopics(const rosbag::Bag& bag) {
    rosbag::View all(bag);
    std::map<std::string, std::string> topics;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) topics[c->topic] = c->datatype;
    std::string text;
    for (const auto& [topic, datatype] : topics) {
        text += (text.empty() ? "" : ", ") + topic + " (" + datatype + ")";
    }
    return text.empty() ? "no topics" : text;
}

// Which of `accepted` the topic carries (its index), or an error naming what it carries.
Result<TopicKinds> CheckTopics(const std::string& path, const rosbag::Bag& bag,
                               const RosbagReadOptions& options) {
    if (options.cloud_topic.empty()) {
        return InvalidArgument(path +
                               ": no cloud topic given; the bag has: " + DescribeTopics(bag));
    }
    Result<size_t> cloud = CheckTopic(path, bag, options.cloud_topic, "cloud", CloudTypes());
    if (!cloud.ok()) return cloud.status();
    TopicKinds kinds;
    if (!options.prior_topic.empty()) {
        Result<size_t> kind = CheckTopic(path, bag, options.prior_topic, "prior", PriorTypes());
        if (!kind.ok()) return kind.status();
        kinds.prior = *kind;
    }
    if (!options.depth_topic.empty()) {
        Result<size_t> kind = CheckTopic(path, bag, options.depth_topic, "depth", DepthTypes());
        if (!kind.ok()) return kind.status();
        kinds.depth = *kind;
    }
    if (!options.imu_topic.empty()) {
        Result<size_t> kind = CheckTopic(path, bag, options.imu_topic, "IMU", ImuTypes());
        if (!kind.ok()) return kind.status();
        kinds.imu = *kind;
    }
    return kinds;
}

}  // namespace sonarmap::io::rosbag_internal
