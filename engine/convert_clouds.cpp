#include "engine/convert_clouds.hpp"

#include "io/cloud_folder.hpp"
#include "io/dataset.hpp"

namespace sonarmap::engine {

Result<CloudConvertSummary> ConvertBagToDataset(const std::string& bag_path,
                                                const BagConvertOptions& options,
                                                const std::string& out_dir,
                                                const ConvertProgress& progress) {
    if (!IsValidPose(options.T_sonar_prior)) {
        return InvalidArgument("the prior extrinsic is not a rigid transform");
    }
    // Bad topics fail before the output folder is touched.
    const Result<size_t> clouds = io::CheckRosbagTopics(bag_path, options.read);
    if (!clouds.ok()) return clouds.status();
    Result<io::DatasetWriter> writer = io::DatasetWriter::Create(out_dir, options.read.sensor);
    if (!writer.ok()) return writer.status();
    CloudConvertSummary summary;
    const auto sink = [&](Scan&& scan) -> Status {
        SONARMAP_RETURN_IF_ERROR(writer->AddScan(scan));
        ++summary.scans;
        if (progress) progress(summary.scans, *clouds);
        return Status::Ok();
    };
    Result<io::RosbagSummary> read = io::ReadRosbag(bag_path, options.read, sink);
    if (!read.ok()) return read.status();
    summary.range_image_scans = read->range_image_scans;
    summary.point_scans = read->point_scans;
    summary.nan_points_dropped = read->nan_points_dropped;
    summary.warnings = read->warnings;
    if (!options.read.prior_topic.empty()) {
        if (read->prior.empty()) {
            return InvalidArgument(bag_path + ": prior topic '" + options.read.prior_topic +
                                   "' has no valid pose");
        }
        writer->SetPriorOdometry(read->prior, options.T_sonar_prior);
        summary.prior_samples = read->prior.size();
    }
    if (!options.read.depth_topic.empty()) {
        if (read->depth.empty()) {
            return InvalidArgument(bag_path + ": depth topic '" + options.read.depth_topic +
                                   "' has no valid sample");
        }
        writer->SetDepth(read->depth, options.z_surface_m);
        summary.depth_samples = read->depth.size();
    }
    if (!options.read.imu_topic.empty()) {
        if (read->gyro.empty()) {
            return InvalidArgument(bag_path + ": IMU topic '" + options.read.imu_topic +
                                   "' has no valid angular rate");
        }
        writer->SetGyro(read->gyro, options.T_sonar_imu);
        summary.gyro_samples = read->gyro.size();
    }
    writer->SetMetadata("source", bag_path);
    writer->SetMetadata("converter", "sonarmap convert (ROS bag)");
    writer->SetMetadata("cloud_topic", options.read.cloud_topic);
    SONARMAP_RETURN_IF_ERROR(writer->Finish());
    return summary;
}

Result<CloudConvertSummary> ConvertCloudFolderToDataset(const std::string& folder,
                                                        const SensorModel& sensor,
                                                        const std::string& out_dir,
                                                        const ConvertProgress& progress) {
    Result<io::CloudFolder> input = io::CloudFolder::Open(folder);
    if (!input.ok()) return input.status();
    // A bad scan file fails before the output folder is touched (the scans are read again,
    // one at a time, while writing).
    for (size_t i = 0; i < input->ScanCount(); ++i) {
        Result<Scan> scan = input->LoadScan(i);
        if (!scan.ok()) return scan.status();
    }
    Result<io::DatasetWriter> writer = io::DatasetWriter::Create(out_dir, sensor);
    if (!writer.ok()) return writer.status();
    CloudConvertSummary summary;
    for (size_t i = 0; i < input->ScanCount(); ++i) {
        size_t dropped = 0;
        Result<Scan> scan = input->LoadScan(i, &dropped);
        if (!scan.ok()) return scan.status();
        SONARMAP_RETURN_IF_ERROR(writer->AddScan(*scan));
        summary.nan_points_dropped += dropped;
        ++summary.scans;
        ++summary.point_scans;
        if (progress) progress(summary.scans, input->ScanCount());
    }
    if (summary.nan_points_dropped > 0) {
        summary.warnings.push_back(folder + ": " + std::to_string(summary.nan_points_dropped) +
                                   " NaN points dropped");
    }
    writer->SetMetadata("source", folder);
    writer->SetMetadata("converter", "sonarmap convert (point-cloud folder)");
    SONARMAP_RETURN_IF_ERROR(writer->Finish());
    return summary;
}

}  // namespace sonarmap::engine
