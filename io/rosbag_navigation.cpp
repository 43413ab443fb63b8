// The prior, depth and IMU topics of ReadRosbag (io/rosbag_internal.hpp).
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Imu.h>
#include <std_msgs/Float32.h>
#include <std_msgs/Float64.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "io/rosbag_internal.hpp"

namespace sonarmap::io::rosbag_internal {
namespace {

double StampOf(const std_msgs::Header& header) { return header.stamp.toSec(); }

// A sample of the prior, depth or IMU topic before sorting.
template <typename T>
struct Timed {
    double stamp_s;
    T value;
};

// The valid samples of a topic (`what`) sorted by stamp, repeated stamps dropped; warns about
// both, and about the `invalid` messages the caller skipped (`skipped_why`: what was wrong).
template <typename T>
std::vector<Timed<T>> SortSamples(std::vector<Timed<T>> samples, size_t invalid,
                                  const char* skipped_why, const std::string& what,
                                  std::vector<std::string>* warnings) {
    if (invalid > 0) {
        warnings->push_back(what + ": " + std::to_string(invalid) + " " + skipped_why +
                            "; skipped");
    }
    size_t out_of_order = 0;
    for (size_t i = 1; i < samples.size(); ++i) {
        if (samples[i].stamp_s < samples[i - 1].stamp_s) ++out_of_order;
    }
    if (out_of_order > 0) {
        std::stable_sort(samples.begin(), samples.end(), [](const Timed<T>& a, const Timed<T>& b) {
            return a.stamp_s < b.stamp_s;
        });
        warnings->push_back(what + ": " + std::to_string(out_of_order) +
                            " messages were out of stamp order; sorted by stamp");
    }
    std::vector<Timed<T>> unique;
    unique.reserve(samples.size());
    for (Timed<T>& s : samples) {
        if (!unique.empty() && !(s.stamp_s > unique.back().stamp_s)) continue;
        unique.push_back(std::move(s));
    }
    if (unique.size() < samples.size()) {
        warnings->push_back(what + ": " + std::to_string(samples.size() - unique.size()) +
                            " messages repeated an earlier stamp and were dropped");
    }
    return unique;
}

// T_odom_body from a position and an x y z w quaternion; nullopt when not finite or the
// quaternion's norm is outside [0.9, 1.1] (as io/tum.cpp).
std::optional<Eigen::Isometry3d> PoseOf(const geometry_msgs::Pose& pose) {
    Eigen::Quaterniond q(pose.orientation.w, pose.orientation.x, pose.orientation.y,
                         pose.orientation.z);
    const Eigen::Vector3d t(pose.position.x, pose.position.y, pose.position.z);
    if (!t.allFinite() || !q.coeffs().allFinite()) return std::nullopt;
    const double norm = q.norm();
    if (norm < 0.9 || norm > 1.1) return std::nullopt;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = t;
    return T;
}

}  // namespace

// `kind` indexes PriorTypes().
Status ReadPrior(const std::string& path, const rosbag::Bag& bag, const std::string& topic,
                 size_t kind, RosbagSummary* summary) {
    std::vector<Timed<Eigen::Isometry3d>> samples;
    size_t invalid = 0;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
        std::optional<Eigen::Isometry3d> pose;
        double stamp_s = 0.0;
        if (kind == 0) {
            const nav_msgs::Odometry::ConstPtr msg = m.instantiate<nav_msgs::Odometry>();
            if (msg) pose = PoseOf(msg->pose.pose), stamp_s = StampOf(msg->header);
        } else {
            const geometry_msgs::PoseStamped::ConstPtr msg =
                m.instantiate<geometry_msgs::PoseStamped>();
            if (msg) pose = PoseOf(msg->pose), stamp_s = StampOf(msg->header);
        }
        if (!pose) {
            ++invalid;
            continue;
        }
        samples.push_back({stamp_s, *pose});
    }
    const std::string what = path + ": prior topic '" + topic + "'";
    for (const auto& s :
         SortSamples(std::move(samples), invalid, "poses were not finite or had a bad quaternion",
                     what, &summary->warnings)) {
        SONARMAP_RETURN_IF_ERROR(summary->prior.Append(s.stamp_s, s.value));
    }
    return Status::Ok();
}

// `kind` indexes DepthTypes().
Status ReadDepth(const std::string& path, const rosbag::Bag& bag, const std::string& topic,
                 size_t kind, const PressureToDepth& pressure, RosbagSummary* summary) {
    std::vector<Timed<double>> samples;
    size_t invalid = 0;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
        double depth_m = std::nan("");
        double stamp_s = m.getTime().toSec();  // std_msgs/Float* have no header
        if (kind == 0) {
            const sensor_msgs::FluidPressure::ConstPtr msg =
                m.instantiate<sensor_msgs::FluidPressure>();
            if (msg) depth_m = pressure.DepthM(msg->fluid_pressure), stamp_s = StampOf(msg->header);
        } else if (kind == 1) {
            const std_msgs::Float32::ConstPtr msg = m.instantiate<std_msgs::Float32>();
            if (msg) depth_m = msg->data;
        } else {
            const std_msgs::Float64::ConstPtr msg = m.instantiate<std_msgs::Float64>();
            if (msg) depth_m = msg->data;
        }
        if (!std::isfinite(depth_m) || !std::isfinite(stamp_s)) {
            ++invalid;
            continue;
        }
        samples.push_back({stamp_s, depth_m});
    }
    const std::string what = path + ": depth topic '" + topic + "'";
    for (const auto& s : SortSamples(std::move(samples), invalid, "samples were not finite", what,
                                     &summary->warnings)) {
        summary->depth.push_back({s.stamp_s, s.value});
    }
    return Status::Ok();
}

Status ReadGyro(const std::string& path, const rosbag::Bag& bag, const std::string& topic,
                RosbagSummary* summary) {
    std::vector<Timed<Eigen::Vector3d>> samples;
    size_t invalid = 0;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
        const sensor_msgs::Imu::ConstPtr msg = m.instantiate<sensor_msgs::Imu>();
        const double stamp_s = msg ? StampOf(msg->header) : std::nan("");
        const Eigen::Vector3d rate =
            msg ? Eigen::Vector3d(msg->angular_velocity.x, msg->angular_velocity.y,
                                  msg->angular_velocity.z)
                : Eigen::Vector3d::Constant(std::nan(""));
        if (!rate.allFinite() || !std::isfinite(stamp_s)) {
            ++invalid;
            continue;
        }
        samples.push_back({stamp_s, rate});
    }
    const std::string what = path + ": IMU topic '" + topic + "'";
    for (const auto& s : SortSamples(std::move(samples), invalid, "angular rates were not finite",
                                     what, &summary->warnings)) {
        summary->gyro.push_back({s.stamp_s, s.value});
    }
    return Status::Ok();
}

}  // namespace sonarmap::io::rosbag_internal
