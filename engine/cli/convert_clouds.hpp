// `sonarmap convert` of point-cloud recordings: a ROS 1 bag or a folder of PCD / PLY / XYZ
// scans (engine/convert_clouds.hpp, docs/converters.md). convert_command.cpp registers these
// options on its subcommand and dispatches here by the input's kind.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace sonarmap::cli {

struct CloudConvertArgs {
    std::string cloud_topic;      // bags: sensor_msgs/PointCloud2 scans (required)
    std::string prior_topic;      // bags: nav_msgs/Odometry or geometry_msgs/PoseStamped
    std::string depth_topic;      // bags: sensor_msgs/FluidPressure or std_msgs/Float32|Float64
    std::string prior_extrinsic;  // "tx,ty,tz,qx,qy,qz,qw": T_sonar_prior (identity if empty)
    std::string imu_topic;        // bags: sensor_msgs/Imu (angular rates: gyro.csv)
    std::string imu_extrinsic;    // "tx,ty,tz,qx,qy,qz,qw": T_sonar_imu (identity if empty)
    double water_density_kg_m3 = 1025.0;
    double surface_pressure_pa = 101325.0;
    double z_surface_m = 0.0;
    std::string sensor_mode = "navigation";  // Sonar 3D-15 mode: navigation | high-frequency
};

void AddCloudConvertOptions(CLI::App* sub, CloudConvertArgs* args);

// Each converts `input` into the dataset folder `out_dir`; warnings and errors go to stderr
// as "sonarmap convert: ...", the summary to stdout unless quiet. Returns the exit code.
int ConvertBagInput(const std::string& input, const std::string& out_dir, bool quiet,
                    const CloudConvertArgs& args);
int ConvertCloudFolderInput(const std::string& input, const std::string& out_dir, bool quiet,
                            const CloudConvertArgs& args);

}  // namespace sonarmap::cli
