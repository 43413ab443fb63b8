// `sonarmap convert` for point-cloud recordings (docs/converters.md): a ROS 1 bag
// (io/rosbag_reader.hpp) or a folder of PCD / PLY / XYZ scans with a stamps file
// (io/cloud_folder.hpp), written as a dataset folder with io::DatasetWriter.
//
// A point cloud does not carry the sonar's geometry, so the dataset's sensor model is the
// caller's (the Sonar 3D-15 navigation-mode defaults of core::SensorModel unless told).
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <vector>

#include "core/sensor_model.hpp"
#include "core/status.hpp"
#include "io/rosbag_reader.hpp"

namespace sonarmap::engine {

struct BagConvertOptions {
    io::RosbagReadOptions read;  // topics, pressure -> depth, sensor grid
    // Maps the prior topic's body frame into the sonar frame (dataset.yaml T_sonar_camera);
    // identity: the prior tracks the sonar itself.
    Eigen::Isometry3d T_sonar_prior = Eigen::Isometry3d::Identity();
    // Maps the IMU topic's frame into the sonar frame (dataset.yaml gyro.T_sonar_gyro; only
    // its rotation matters); identity: the sonar's own IMU.
    Eigen::Isometry3d T_sonar_imu = Eigen::Isometry3d::Identity();
    double z_surface_m = 0.0;  // world z of the water surface (dataset.yaml depth.z_surface_m)
};

struct CloudConvertSummary {
    size_t scans = 0;
    size_t range_image_scans = 0;  // written as scans/NNNNNN.png
    size_t point_scans = 0;        // written as scans/NNNNNN.ply
    size_t nan_points_dropped = 0;
    size_t prior_samples = 0;
    size_t depth_samples = 0;
    size_t gyro_samples = 0;
    std::vector<std::string> warnings;  // one line each
};

// Called after each scan is written with the number written so far and the total expected
// (for a bag: the messages on the cloud topic).
using ConvertProgress = std::function<void(size_t done, size_t total)>;

[[nodiscard]] Result<CloudConvertSummary> ConvertBagToDataset(const std::string& bag_path,
                                                              const BagConvertOptions& options,
                                                              const std::string& out_dir,
                                                              const ConvertProgress& progress = {});

[[nodiscard]] Result<CloudConvertSummary> ConvertCloudFolderToDataset(
    const std::string& folder, const SensorModel& sensor, const std::string& out_dir,
    const ConvertProgress& progress = {});

}  // namespace sonarmap::engine
