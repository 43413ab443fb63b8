// DatasetWriter: the writing half of io/dataset.hpp.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "io/dataset.hpp"
#include "io/dataset_yaml.hpp"
#include "io/ply.hpp"
#include "io/png.hpp"
#include "io/text.hpp"
#include "io/tum.hpp"

namespace sonarmap::io {
namespace {

namespace fs = std::filesystem;

constexpr const char* kScansFolder = "scans";
constexpr const char* kLabelsFolder = "labels";

// "000042": scans and labels are named by their 6-digit index.
std::string ScanName(size_t index) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu", index);
    return name;
}

// Whether `name` is one this writer produces in scans/ or labels/ ("000042.png").
bool IsScanFileName(const std::string& name) {
    const fs::path path(name);
    const std::string stem = path.stem().string();
    const std::string extension = path.extension().string();
    if (stem.size() < 6 || (extension != ".png" && extension != ".ply")) return false;
    for (const char c : stem) {
        if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    }
    return true;
}

// Removes what an earlier run left in `directory`: dataset.yaml first (the folder stops
// looking like a dataset), then the scans, labels, index and optional files by their names.
Status RemoveOldDataset(const std::string& directory) {
    std::error_code ec;
    fs::remove(fs::path(directory) / "dataset.yaml", ec);
    if (ec) return IoError(directory + "/dataset.yaml: cannot remove: " + ec.message());
    for (const char* folder : {kScansFolder, kLabelsFolder}) {
        const fs::path path = fs::path(directory) / folder;
        if (!fs::is_directory(path, ec)) continue;
        for (const fs::directory_entry& entry : fs::directory_iterator(path, ec)) {
            if (entry.is_regular_file(ec) && IsScanFileName(entry.path().filename().string())) {
                fs::remove(entry.path(), ec);
            }
        }
        fs::remove(path / "index.csv", ec);
    }
    for (const char* file : {"prior_odometry.tum", "depth.csv", "gyro.csv", "groundtruth.tum",
                             "groundtruth_mesh.ply"}) {
        fs::remove(fs::path(directory) / file, ec);
    }
    return Status::Ok();
}

Status MakeFolder(const std::string& path) {
    std::error_code ec;
    fs::create_directories(path, ec);
    if (ec || !fs::is_directory(path, ec)) {
        return IoError(path + ": cannot create the folder: " + ec.message());
    }
    return Status::Ok();
}

}  // namespace

std::string DatasetWriter::PathOf(const std::string& relative) const {
    return (fs::path(directory_) / relative).string();
}

Result<DatasetWriter> DatasetWriter::Create(const std::string& directory,
                                            const SensorModel& sensor) {
    std::string why;
    if (!sensor.IsValid(&why)) return InvalidArgument(directory + ": invalid sensor model: " + why);
    SONARMAP_RETURN_IF_ERROR(MakeFolder(directory));
    SONARMAP_RETURN_IF_ERROR(RemoveOldDataset(directory));
    DatasetWriter writer;
    writer.directory_ = directory;
    writer.info_.sensor = sensor;
    writer.info_.scans_index = std::string(kScansFolder) + "/index.csv";
    return writer;
}

Status DatasetWriter::AddScan(const Scan& scan, const ByteImage* labels) {
    const size_t index = scans_.size();
    const std::string what = directory_ + ": scan " + std::to_string(index) + ": ";
    if (!std::isfinite(scan.stamp_s)) return InvalidArgument(what + "stamp is not finite");
    if (!scans_.empty() && !(scan.stamp_s > scans_.back().stamp_s)) {
        return InvalidArgument(what + "stamp " + FormatStamp(scan.stamp_s) + " is not after " +
                               FormatStamp(scans_.back().stamp_s) + " of the previous scan");
    }
    const SensorModel& sensor = info_.sensor;
    const std::string name = ScanName(index);
    SONARMAP_RETURN_IF_ERROR(MakeFolder(PathOf(kScansFolder)));
    std::string file;
    if (!scan.range.empty()) {
        if (scan.range.width != sensor.width || scan.range.height != sensor.height) {
            return InvalidArgument(what + "range image is " + std::to_string(scan.range.width) +
                                   " x " + std::to_string(scan.range.height) + ", the sensor is " +
                                   std::to_string(sensor.width) + " x " +
                                   std::to_string(sensor.height));
        }
        file = std::string(kScansFolder) + "/" + name + ".png";
        SONARMAP_RETURN_IF_ERROR(WriteRangePng(PathOf(file), scan.range, sensor.range_scale_m));
    } else if (!scan.points.empty()) {
        PointCloud cloud;
        cloud.points = scan.points;
        if (!scan.intensity.empty()) {
            if (scan.intensity.size() != scan.points.size()) {
                return InvalidArgument(what + std::to_string(scan.intensity.size()) +
                                       " intensities for " + std::to_string(scan.points.size()) +
                                       " points");
            }
            cloud.attributes["intensity"] = scan.intensity;
        }
        file = std::string(kScansFolder) + "/" + name + ".ply";
        SONARMAP_RETURN_IF_ERROR(WritePlyPoints(PathOf(file), cloud));
    } else {
        return InvalidArgument(what + "has neither a range image nor points");
    }
    if (labels != nullptr) {
        if (labels->width != sensor.width || labels->height != sensor.height) {
            return InvalidArgument(what + "labels are " + std::to_string(labels->width) + " x " +
                                   std::to_string(labels->height) + ", the sensor is " +
                                   std::to_string(sensor.width) + " x " +
                                   std::to_string(sensor.height));
        }
        SONARMAP_RETURN_IF_ERROR(MakeFolder(PathOf(kLabelsFolder)));
        SONARMAP_RETURN_IF_ERROR(
            WriteBytePng(PathOf(std::string(kLabelsFolder) + "/" + name + ".png"), *labels));
        info_.labels = kLabelsFolder;
    }
    scans_.push_back({static_cast<int>(index), scan.stamp_s, file});
    return Status::Ok();
}

void DatasetWriter::SetPriorOdometry(const Trajectory& T_odom_camera,
                                     const Eigen::Isometry3d& T_sonar_camera) {
    prior_odometry_ = T_odom_camera;
    info_.prior_odometry = PriorOdometryInfo{};
    info_.prior_odometry->T_sonar_camera = T_sonar_camera;
}

void DatasetWriter::SetDepth(const std::vector<DepthSample>& samples, double z_surface_m) {
    depth_ = samples;
    info_.depth = DepthInfo{};
    info_.depth->z_surface_m = z_surface_m;
}

void DatasetWriter::SetGyro(const std::vector<GyroSample>& samples,
                            const Eigen::Isometry3d& T_sonar_gyro) {
    gyro_ = samples;
    info_.gyro = GyroInfo{};
    info_.gyro->T_sonar_gyro = T_sonar_gyro;
}

void DatasetWriter::SetGroundTruth(const Trajectory& T_world_sonar) {
    groundtruth_ = T_world_sonar;
    info_.groundtruth = "groundtruth.tum";
}

void DatasetWriter::SetGroundTruthMesh(const TriangleMesh& mesh) {
    groundtruth_mesh_ = mesh;
    info_.groundtruth_mesh = "groundtruth_mesh.ply";
}

void DatasetWriter::SetMetadata(const std::string& key, const std::string& value) {
    info_.metadata[key] = value;
}

Status DatasetWriter::Finish() {
    if (prior_odometry_) {
        if (!IsValidPose(info_.prior_odometry->T_sonar_camera)) {
            return InvalidArgument(directory_ + ": T_sonar_camera is not a valid rigid transform");
        }
        SONARMAP_RETURN_IF_ERROR(WriteTum(PathOf(info_.prior_odometry->file), *prior_odometry_));
    }
    if (depth_) {
        if (!std::isfinite(info_.depth->z_surface_m)) {
            return InvalidArgument(directory_ + ": z_surface_m is not finite");
        }
        std::vector<std::vector<std::string>> rows;
        rows.reserve(depth_->size());
        for (size_t i = 0; i < depth_->size(); ++i) {
            const DepthSample& s = (*depth_)[i];
            if (!std::isfinite(s.stamp_s) || !std::isfinite(s.depth_m) ||
                (i > 0 && !(s.stamp_s > (*depth_)[i - 1].stamp_s))) {
                return InvalidArgument(directory_ + ": depth sample " + std::to_string(i) +
                                       " is not finite or not after the previous one");
            }
            rows.push_back({FormatStamp(s.stamp_s), FormatDouble(s.depth_m)});
        }
        SONARMAP_RETURN_IF_ERROR(
            WriteCsv(PathOf(info_.depth->file), {"timestamp_s", "depth_m"}, rows));
    }
    if (gyro_) {
        if (!IsValidPose(info_.gyro->T_sonar_gyro)) {
            return InvalidArgument(directory_ + ": T_sonar_gyro is not a valid rigid transform");
        }
        std::vector<std::vector<std::string>> rows;
        rows.reserve(gyro_->size());
        for (size_t i = 0; i < gyro_->size(); ++i) {
            const GyroSample& s = (*gyro_)[i];
            if (!std::isfinite(s.stamp_s) || !s.rate_rad_s.allFinite() ||
                (i > 0 && !(s.stamp_s > (*gyro_)[i - 1].stamp_s))) {
                return InvalidArgument(directory_ + ": gyro sample " + std::to_string(i) +
                                       " is not finite or not after the previous one");
            }
            rows.push_back({FormatStamp(s.stamp_s), FormatDouble(s.rate_rad_s.x()),
                            FormatDouble(s.rate_rad_s.y()), FormatDouble(s.rate_rad_s.z())});
        }
        SONARMAP_RETURN_IF_ERROR(WriteCsv(
            PathOf(info_.gyro->file), {"timestamp_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"}, rows));
    }
    if (groundtruth_) SONARMAP_RETURN_IF_ERROR(WriteTum(PathOf(*info_.groundtruth), *groundtruth_));
    if (groundtruth_mesh_) {
        SONARMAP_RETURN_IF_ERROR(WritePlyMesh(PathOf(*info_.groundtruth_mesh), *groundtruth_mesh_));
    }
    SONARMAP_RETURN_IF_ERROR(MakeFolder(PathOf(kScansFolder)));
    std::vector<std::vector<std::string>> rows;
    rows.reserve(scans_.size());
    for (const ScanEntry& entry : scans_) {
        rows.push_back({std::to_string(entry.index), FormatStamp(entry.stamp_s), entry.file});
    }
    SONARMAP_RETURN_IF_ERROR(
        WriteCsv(PathOf(info_.scans_index), {"index", "timestamp_s", "file"}, rows));
    return WriteFileAtomically(PathOf("dataset.yaml"), FormatDatasetYaml(info_));
}

}  // namespace sonarmap::io
