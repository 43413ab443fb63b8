#include "engine/cli/convert_clouds.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "engine/cli/commands.hpp"
#include "engine/cli/progress.hpp"
#include "engine/convert_clouds.hpp"
#include "io/text.hpp"

namespace sonarmap::cli {
namespace {

int Fail(const std::string& message) {
    std::fprintf(stderr, "sonarmap convert: %s\n", message.c_str());
    return kExitBadInput;
}

// "tx,ty,tz,qx,qy,qz,qw" (metres; quaternion x y z w, normalised) as T_sonar_prior.
bool ParseExtrinsic(const std::string& text, Eigen::Isometry3d* T) {
    std::vector<double> v;
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        double value = 0.0;
        if (!io::ParseDouble(io::Trim(item), &value) || !std::isfinite(value)) return false;
        v.push_back(value);
    }
    if (v.size() != 7) return false;
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (q.norm() < 0.9 || q.norm() > 1.1) return false;
    T->setIdentity();
    T->linear() = q.normalized().toRotationMatrix();
    T->translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    return true;
}

SensorModel SensorOf(const CloudConvertArgs& args) {
    return args.sensor_mode == "high-frequency" ? SensorModel::Sonar3D15HighFrequency()
                                                : SensorModel::Sonar3D15Navigation();
}

int Report(const std::string& input, const std::string& out_dir, bool quiet,
           const engine::CloudConvertSummary& s) {
    for (const std::string& warning : s.warnings) {
        std::fprintf(stderr, "sonarmap convert: warning: %s\n", warning.c_str());
    }
    if (quiet) return kExitOk;
    std::printf(
        "converted %zu scans (%zu range images, %zu point sets) from %s into %s\n"
        "  prior: %zu poses; depth: %zu samples; gyro: %zu samples; %zu NaN points dropped\n",
        s.scans, s.range_image_scans, s.point_scans, input.c_str(), out_dir.c_str(),
        s.prior_samples, s.depth_samples, s.gyro_samples, s.nan_points_dropped);
    return kExitOk;
}

}  // namespace

void AddCloudConvertOptions(CLI::App* sub, CloudConvertArgs* args) {
    sub->add_option("--cloud-topic", args->cloud_topic,
                    "Bags: the sensor_msgs/PointCloud2 topic of the scans (required for a bag)");
    sub->add_option("--prior-topic", args->prior_topic,
                    "Bags: nav_msgs/Odometry or geometry_msgs/PoseStamped topic of the prior");
    sub->add_option("--depth-topic", args->depth_topic,
                    "Bags: sensor_msgs/FluidPressure (Pa) or std_msgs/Float32|Float64 (metres) "
                    "topic of the depth");
    sub->add_option("--imu-topic", args->imu_topic,
                    "Bags: sensor_msgs/Imu topic whose angular rates become gyro.csv");
    sub->add_option("--imu-extrinsic", args->imu_extrinsic,
                    "Bags: T_sonar_imu as tx,ty,tz,qx,qy,qz,qw (default: identity)");
    sub->add_option("--prior-extrinsic", args->prior_extrinsic,
                    "Bags: T_sonar_prior as tx,ty,tz,qx,qy,qz,qw (default: identity)");
    sub->add_option("--water-density", args->water_density_kg_m3,
                    "Bags: kg/m^3 for pressure -> depth (sea 1025, fresh 997)")
        ->capture_default_str();
    sub->add_option("--surface-pressure-pa", args->surface_pressure_pa,
                    "Bags: air pressure at the surface, Pa")
        ->capture_default_str();
    sub->add_option("--z-surface-m", args->z_surface_m, "World z of the water surface, metres")
        ->capture_default_str();
    sub->add_option("--sensor-mode", args->sensor_mode,
                    "Bags and folders: the Sonar 3D-15 geometry of the dataset (clouds do not "
                    "carry it)")
        ->check(CLI::IsMember({"navigation", "high-frequency"}))
        ->capture_default_str();
}

int ConvertBagInput(const std::string& input, const std::string& out_dir, bool quiet,
                    const CloudConvertArgs& args) {
    engine::BagConvertOptions options;
    options.read.cloud_topic = args.cloud_topic;
    options.read.prior_topic = args.prior_topic;
    options.read.depth_topic = args.depth_topic;
    options.read.imu_topic = args.imu_topic;
    options.read.pressure.water_density_kg_m3 = args.water_density_kg_m3;
    options.read.pressure.surface_pressure_pa = args.surface_pressure_pa;
    options.read.sensor = SensorOf(args);
    options.z_surface_m = args.z_surface_m;
    if (!args.prior_extrinsic.empty() &&
        !ParseExtrinsic(args.prior_extrinsic, &options.T_sonar_prior)) {
        return Fail("--prior-extrinsic '" + args.prior_extrinsic +
                    "' is not tx,ty,tz,qx,qy,qz,qw (7 numbers, a unit quaternion)");
    }
    if (!args.imu_extrinsic.empty() && !ParseExtrinsic(args.imu_extrinsic, &options.T_sonar_imu)) {
        return Fail("--imu-extrinsic '" + args.imu_extrinsic +
                    "' is not tx,ty,tz,qx,qy,qz,qw (7 numbers, a unit quaternion)");
    }
    Progress progress("scans", ProgressWanted(quiet));
    const Result<engine::CloudConvertSummary> summary = engine::ConvertBagToDataset(
        input, options, out_dir, [&](size_t done, size_t total) { progress.Update(done, total); });
    progress.Finish();
    if (!summary.ok()) return Fail(summary.status().ToString());
    return Report(input, out_dir, quiet, *summary);
}

int ConvertCloudFolderInput(const std::string& input, const std::string& out_dir, bool quiet,
                            const CloudConvertArgs& args) {
    if (!args.cloud_topic.empty() || !args.prior_topic.empty() || !args.depth_topic.empty() ||
        !args.imu_topic.empty()) {
        return Fail(input +
                    ": --cloud-topic, --prior-topic, --depth-topic and --imu-topic are "
                    "for bags");
    }
    Progress progress("scans", ProgressWanted(quiet));
    const Result<engine::CloudConvertSummary> summary = engine::ConvertCloudFolderToDataset(
        input, SensorOf(args), out_dir,
        [&](size_t done, size_t total) { progress.Update(done, total); });
    progress.Finish();
    if (!summary.ok()) return Fail(summary.status().ToString());
    return Report(input, out_dir, quiet, *summary);
}

}  // namespace sonarmap::cli
