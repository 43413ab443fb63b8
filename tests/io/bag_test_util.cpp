#include "tests/io/bag_test_util.hpp"

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "sim/simulate.hpp"
#include "tests/io/test_util.hpp"

namespace sonarmap::io::testing {
namespace {

SimulatedRun Simulate() {
    TempDir dir;
    sim::SimulateOptions options;
    options.scene = "container";
    options.seed = 3;
    options.duration_s = 1.2;  // 5 scans at 5 Hz
    const auto summary = sim::Simulate(options, dir.File("sim"));
    EXPECT_TRUE(summary.ok()) << summary.status().ToString();
    SimulatedRun run;
    const auto dataset = Dataset::Open(dir.File("sim"));
    if (!dataset.ok()) {
        ADD_FAILURE() << dataset.status().ToString();
        return run;
    }
    run.sensor = dataset->info().sensor;
    for (size_t i = 0; i < dataset->ScanCount(); ++i) {
        auto scan = dataset->LoadScan(i);
        EXPECT_TRUE(scan.ok()) << scan.status().ToString();
        if (scan.ok()) run.scans.push_back(std::move(scan).value());
    }
    auto prior = dataset->LoadPriorOdometry();
    EXPECT_TRUE(prior.ok()) << prior.status().ToString();
    if (prior.ok()) run.prior = *prior;
    run.T_sonar_camera = dataset->info().prior_odometry->T_sonar_camera;
    auto depth = dataset->LoadDepth();
    EXPECT_TRUE(depth.ok()) << depth.status().ToString();
    if (depth.ok()) run.depth = *depth;
    auto gyro = dataset->LoadGyro();
    EXPECT_TRUE(gyro.ok()) << gyro.status().ToString();
    if (gyro.ok()) run.gyro = *gyro;
    return run;
}

void AddField(sensor_msgs::PointCloud2* cloud, const char* name, std::uint32_t offset) {
    sensor_msgs::PointField field;
    field.name = name;
    field.offset = offset;
    field.datatype = sensor_msgs::PointField::FLOAT32;
    field.count = 1;
    cloud->fields.push_back(field);
}

sensor_msgs::PointCloud2 MakeCloud(const Scan& scan, const SensorModel& sensor, double stamp_s,
                                   const BagContent& content) {
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = ros::Time(kBagEpochS + stamp_s);
    cloud.header.frame_id = "sonar";
    for (const char* name : {"x", "y", "z", "intensity"}) {
        AddField(&cloud, name, static_cast<std::uint32_t>(4 * cloud.fields.size()));
    }
    if (content.yaw_pitch) {
        AddField(&cloud, "yaw", 16);
        AddField(&cloud, "pitch", 20);
    }
    std::vector<int> pixels;
    const std::vector<Eigen::Vector3f> points = RangeImageToPoints(scan.range, sensor, &pixels);
    const double angle_scale = content.degrees ? 180.0 / M_PI : 1.0;
    std::vector<std::vector<float>> records;
    for (size_t i = 0; i < points.size(); ++i) {
        const int px = pixels[i] % sensor.width;
        const int py = pixels[i] / sensor.width;
        const double yaw = sensor.YawRad(px + content.yaw_offset_px) * angle_scale;
        records.push_back({points[i].x(), points[i].y(), points[i].z(), TestIntensity(px, py),
                           static_cast<float>(yaw),
                           static_cast<float>(sensor.PitchRad(py) * angle_scale)});
    }
    for (int k = 0; k < content.nan_points_per_scan; ++k) {
        const float nan = std::numeric_limits<float>::quiet_NaN();
        records.insert(records.begin() + k * 7 % (records.size() + 1), {nan, 1, 1, 0, 0, 0});
    }
    const size_t values = content.yaw_pitch ? 6 : 4;
    cloud.height = 1;
    cloud.width = static_cast<std::uint32_t>(records.size());
    cloud.point_step = static_cast<std::uint32_t>(4 * values);
    cloud.row_step = cloud.point_step * cloud.width;
    cloud.is_dense = content.nan_points_per_scan == 0;
    cloud.data.resize(cloud.row_step);
    for (size_t i = 0; i < records.size(); ++i) {
        std::memcpy(cloud.data.data() + i * cloud.point_step, records[i].data(), 4 * values);
    }
    return cloud;
}

}  // namespace

const SimulatedRun& SimulatedContainer() {
    static const SimulatedRun run = Simulate();
    return run;
}

void WriteBag(const std::string& path, const SimulatedRun& run, const BagContent& content,
              const PressureToDepth& pressure) {
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Write);
    if (content.lz4) bag.setCompression(rosbag::compression::LZ4);
    bag.setChunkThreshold(256 * 1024);  // several chunks, several index records
    for (size_t i = 0; i < run.scans.size(); ++i) {
        const size_t k = content.reverse_scan_stamps ? run.scans.size() - 1 - i : i;
        const double stamp_s = run.scans[k].stamp_s;
        // Recorded 0.05 s after the ping; the reader uses the header stamp.
        bag.write(kCloudTopic, ros::Time(kBagEpochS + run.scans[i].stamp_s + 0.05),
                  MakeCloud(run.scans[i], run.sensor, stamp_s, content));
    }
    if (content.prior) {
        for (const StampedPose& sample : run.prior.poses()) {
            nav_msgs::Odometry odom;
            odom.header.stamp = ros::Time(kBagEpochS + sample.stamp_s);
            odom.header.frame_id = "odom";
            odom.child_frame_id = "camera";
            const Eigen::Quaterniond q(sample.pose.linear());
            odom.pose.pose.position.x = sample.pose.translation().x();
            odom.pose.pose.position.y = sample.pose.translation().y();
            odom.pose.pose.position.z = sample.pose.translation().z();
            odom.pose.pose.orientation.x = q.x();
            odom.pose.pose.orientation.y = q.y();
            odom.pose.pose.orientation.z = q.z();
            odom.pose.pose.orientation.w = q.w();
            bag.write(kPriorTopic, odom.header.stamp, odom);
        }
    }
    if (content.depth) {
        for (const DepthSample& sample : run.depth) {
            sensor_msgs::FluidPressure msg;
            msg.header.stamp = ros::Time(kBagEpochS + sample.stamp_s);
            msg.fluid_pressure = pressure.surface_pressure_pa + sample.depth_m *
                                                                    pressure.water_density_kg_m3 *
                                                                    pressure.gravity_m_s2;
            bag.write(kDepthTopic, msg.header.stamp, msg);
        }
    }
    if (content.imu && !run.gyro.empty()) {
        const Eigen::Matrix3d R_imu_sonar = content.T_sonar_imu.linear().transpose();
        const auto write = [&](double stamp_s, const Eigen::Vector3d& rate_sonar) {
            sensor_msgs::Imu msg;
            msg.header.stamp = ros::Time(kBagEpochS + stamp_s);
            msg.header.frame_id = "imu";
            const Eigen::Vector3d rate = R_imu_sonar * rate_sonar;
            msg.angular_velocity.x = rate.x();
            msg.angular_velocity.y = rate.y();
            msg.angular_velocity.z = rate.z();
            bag.write(kImuTopic, msg.header.stamp, msg);
        };
        for (const GyroSample& sample : run.gyro) write(sample.stamp_s, sample.rate_rad_s);
        write(run.gyro.back().stamp_s + 0.01, Eigen::Vector3d(0.0, std::nan(""), 0.0));
    }
    bag.close();
}

}  // namespace sonarmap::io::testing
