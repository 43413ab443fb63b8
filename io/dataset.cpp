#include "io/dataset.hpp"

#include <cmath>
#include <filesystem>

#include "io/csv.hpp"
#include "io/dataset_yaml.hpp"
#include "io/ply.hpp"
#include "io/png.hpp"
#include "io/text.hpp"
#include "io/tum.hpp"

namespace sonarmap::io {
namespace {

namespace fs = std::filesystem;

bool HasExtension(const std::string& file, const std::string& extension) {
    return fs::path(file).extension().string() == extension;
}

// Files a dataset names must lie inside its folder: no absolute paths, no "..". A hostile
// dataset.yaml or index.csv cannot make the readers open files elsewhere.
bool StaysInside(const std::string& relative) {
    const fs::path path(relative);
    if (relative.empty() || path.is_absolute() || path.has_root_name()) return false;
    for (const fs::path& part : path) {
        if (part == "..") return false;
    }
    return true;
}

Status CheckExists(const std::string& yaml_path, const std::string& key,
                   const std::string& relative, const Dataset& dataset) {
    if (!StaysInside(relative)) {
        return ParseError(yaml_path + ": " + key + " '" + relative +
                          "' must be a path inside the dataset folder (relative, without '..')");
    }
    const std::string path = dataset.PathOf(relative);
    std::error_code ec;
    if (!fs::exists(path, ec)) {
        return NotFound(yaml_path + ": " + key + " names " + path + ", which does not exist");
    }
    return Status::Ok();
}

Result<std::vector<ScanEntry>> ReadIndex(const Dataset& dataset, const std::string& path) {
    Result<CsvTable> table = CsvTable::Read(path, {"index", "timestamp_s", "file"});
    if (!table.ok()) return table.status();
    std::vector<ScanEntry> scans;
    scans.reserve(table->RowCount());
    for (size_t row = 0; row < table->RowCount(); ++row) {
        Result<std::int64_t> index = table->GetInt(row, "index");
        if (!index.ok()) return index.status();
        Result<double> stamp = table->GetDouble(row, "timestamp_s");
        if (!stamp.ok()) return stamp.status();
        Result<std::string> file = table->GetString(row, "file");
        if (!file.ok()) return file.status();
        const std::string where = table->Where(row);
        if (*index != static_cast<std::int64_t>(row)) {
            return ParseError(where + "index " + std::to_string(*index) + ", expected " +
                              std::to_string(row) + " (indices run 0..N-1 in order)");
        }
        if (!scans.empty() && !(*stamp > scans.back().stamp_s)) {
            return ParseError(where + "timestamp " + FormatStamp(*stamp) + " is not after " +
                              FormatStamp(scans.back().stamp_s) + " of line " +
                              std::to_string(table->rows()[row - 1].line));
        }
        if (!StaysInside(*file)) {
            return ParseError(
                where + "file '" + *file +
                "' must be a path inside the dataset folder (relative, without '..')");
        }
        if (!HasExtension(*file, ".png") && !HasExtension(*file, ".ply")) {
            return ParseError(where + "file '" + *file + "' must end in .png or .ply");
        }
        std::error_code ec;
        if (!fs::is_regular_file(dataset.PathOf(*file), ec)) {
            return NotFound(where + "scan " + std::to_string(row) + " file " +
                            dataset.PathOf(*file) + " does not exist");
        }
        scans.push_back({static_cast<int>(row), *stamp, *file});
    }
    return scans;
}

}  // namespace

std::string Dataset::PathOf(const std::string& relative) const {
    return (fs::path(directory_) / relative).string();
}

Result<Dataset> Dataset::Open(const std::string& directory) {
    Dataset dataset;
    dataset.directory_ = directory;
    std::error_code ec;
    if (!fs::is_directory(directory, ec)) {
        return NotFound(directory + ": dataset folder does not exist");
    }
    const std::string yaml_path = dataset.PathOf("dataset.yaml");
    std::string text;
    SONARMAP_RETURN_IF_ERROR(ReadFileToString(yaml_path, &text));
    Result<DatasetInfo> info = ParseDatasetYaml(yaml_path, text);
    if (!info.ok()) return info.status();
    dataset.info_ = std::move(info).value();
    const DatasetInfo& i = dataset.info_;
    if (i.prior_odometry) {
        SONARMAP_RETURN_IF_ERROR(
            CheckExists(yaml_path, "prior_odometry.file", i.prior_odometry->file, dataset));
    }
    if (i.depth) {
        SONARMAP_RETURN_IF_ERROR(CheckExists(yaml_path, "depth.file", i.depth->file, dataset));
    }
    if (i.gyro) {
        SONARMAP_RETURN_IF_ERROR(CheckExists(yaml_path, "gyro.file", i.gyro->file, dataset));
    }
    if (i.groundtruth) {
        SONARMAP_RETURN_IF_ERROR(CheckExists(yaml_path, "groundtruth", *i.groundtruth, dataset));
    }
    if (i.groundtruth_mesh) {
        SONARMAP_RETURN_IF_ERROR(
            CheckExists(yaml_path, "groundtruth_mesh", *i.groundtruth_mesh, dataset));
    }
    if (i.labels) {
        SONARMAP_RETURN_IF_ERROR(CheckExists(yaml_path, "labels", *i.labels, dataset));
    }
    if (!StaysInside(i.scans_index)) {
        return ParseError(yaml_path + ": scans '" + i.scans_index +
                          "' must be a path inside the dataset folder (relative, without '..')");
    }
    Result<std::vector<ScanEntry>> scans = ReadIndex(dataset, dataset.PathOf(i.scans_index));
    if (!scans.ok()) return scans.status();
    dataset.scans_ = std::move(scans).value();
    return dataset;
}

Result<Scan> Dataset::LoadScan(size_t i) const {
    if (i >= scans_.size()) {
        return OutOfRange("scan " + std::to_string(i) + " does not exist (the dataset has " +
                          std::to_string(scans_.size()) + " scans)");
    }
    const ScanEntry& entry = scans_[i];
    const std::string path = PathOf(entry.file);
    const std::string prefix = "scan " + std::to_string(i) + " (" + path + "): ";
    // Filled in place: moving a Scan (optional member) into a Result trips a GCC 12 false
    // -Wmaybe-uninitialized.
    Result<Scan> result{Scan{}};
    Scan& scan = result.value();
    scan.index = entry.index;
    scan.stamp_s = entry.stamp_s;
    if (HasExtension(entry.file, ".png")) {
        Result<RangeImage> image =
            ReadRangePng(path, info_.sensor.range_scale_m, info_.sensor.width, info_.sensor.height);
        if (!image.ok()) return Status(image.status().code(), prefix + image.status().message());
        scan.range = std::move(image).value();
        return result;
    }
    Result<PointCloud> cloud = ReadPlyPoints(path);
    if (!cloud.ok()) return Status(cloud.status().code(), prefix + cloud.status().message());
    scan.points = std::move(cloud->points);
    const auto intensity = cloud->attributes.find("intensity");
    if (intensity != cloud->attributes.end()) scan.intensity = std::move(intensity->second);
    return result;
}

Result<ByteImage> Dataset::LoadLabels(size_t i) const {
    if (!info_.labels) return NotFound(directory_ + ": the dataset has no labels");
    if (i >= scans_.size()) {
        return OutOfRange("labels of scan " + std::to_string(i) + ": the dataset has " +
                          std::to_string(scans_.size()) + " scans");
    }
    const std::string stem = fs::path(scans_[i].file).stem().string();
    const std::string path = (fs::path(PathOf(*info_.labels)) / (stem + ".png")).string();
    Result<ByteImage> labels = ReadBytePng(path, info_.sensor.width, info_.sensor.height);
    if (!labels.ok()) {
        return Status(labels.status().code(),
                      "labels of scan " + std::to_string(i) + ": " + labels.status().message());
    }
    return labels;
}

Result<Trajectory> Dataset::LoadPriorOdometry() const {
    if (!info_.prior_odometry) return NotFound(directory_ + ": the dataset has no prior odometry");
    return ReadTum(PathOf(info_.prior_odometry->file));
}

std::string DepthProblem(double depth_m) {
    if (depth_m >= kMinDepthM && depth_m <= kMaxDepthM) return "";
    return FormatDouble(depth_m) + " m is no depth (expected " + FormatDouble(kMinDepthM) + " to " +
           FormatDouble(kMaxDepthM) + " m, positive down)";
}

std::string GyroRateProblem(double rate_rad_s) {
    if (std::abs(rate_rad_s) <= kMaxGyroRateRadS) return "";
    return FormatDouble(rate_rad_s) + " rad/s is beyond any gyro (at most " +
           FormatDouble(kMaxGyroRateRadS) + " rad/s on an axis)";
}

Result<std::vector<DepthSample>> Dataset::LoadDepth() const {
    if (!info_.depth) return NotFound(directory_ + ": the dataset has no depth");
    Result<CsvTable> table = CsvTable::Read(PathOf(info_.depth->file), {"timestamp_s", "depth_m"});
    if (!table.ok()) return table.status();
    std::vector<DepthSample> samples;
    samples.reserve(table->RowCount());
    for (size_t row = 0; row < table->RowCount(); ++row) {
        Result<double> stamp = table->GetDouble(row, "timestamp_s");
        if (!stamp.ok()) return stamp.status();
        Result<double> depth = table->GetDouble(row, "depth_m");
        if (!depth.ok()) return depth.status();
        if (!samples.empty() && !(*stamp > samples.back().stamp_s)) {
            return ParseError(table->Where(row) + "timestamp " + FormatStamp(*stamp) +
                              " is not after " + FormatStamp(samples.back().stamp_s) + " of line " +
                              std::to_string(table->rows()[row - 1].line));
        }
        if (const std::string why = DepthProblem(*depth); !why.empty()) {
            return ParseError(table->Where(row) + "column 'depth_m': " + why);
        }
        samples.push_back({*stamp, *depth});
    }
    return samples;
}

Result<std::vector<GyroSample>> Dataset::LoadGyro() const {
    if (!info_.gyro) return NotFound(directory_ + ": the dataset has no gyro");
    const char* const kColumns[] = {"timestamp_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"};
    Result<CsvTable> table = CsvTable::Read(PathOf(info_.gyro->file),
                                            {kColumns[0], kColumns[1], kColumns[2], kColumns[3]});
    if (!table.ok()) return table.status();
    const Eigen::Matrix3d R_sonar_gyro = info_.gyro->T_sonar_gyro.linear();
    std::vector<GyroSample> samples;
    samples.reserve(table->RowCount());
    for (size_t row = 0; row < table->RowCount(); ++row) {
        double values[4];
        for (int c = 0; c < 4; ++c) {
            Result<double> value = table->GetDouble(row, kColumns[c]);
            if (!value.ok()) return value.status();
            values[c] = *value;
        }
        if (!samples.empty() && !(values[0] > samples.back().stamp_s)) {
            return ParseError(table->Where(row) + "timestamp " + FormatStamp(values[0]) +
                              " is not after " + FormatStamp(samples.back().stamp_s) + " of line " +
                              std::to_string(table->rows()[row - 1].line));
        }
        for (int c = 1; c < 4; ++c) {
            if (const std::string why = GyroRateProblem(values[c]); !why.empty()) {
                return ParseError(table->Where(row) + "column '" + kColumns[c] + "': " + why);
            }
        }
        samples.push_back(
            {values[0], R_sonar_gyro * Eigen::Vector3d(values[1], values[2], values[3])});
    }
    return samples;
}

Result<Trajectory> Dataset::LoadGroundTruth() const {
    if (!info_.groundtruth) return NotFound(directory_ + ": the dataset has no ground truth");
    return ReadTum(PathOf(*info_.groundtruth));
}

Result<TriangleMesh> Dataset::LoadGroundTruthMesh() const {
    if (!info_.groundtruth_mesh) {
        return NotFound(directory_ + ": the dataset has no ground-truth mesh");
    }
    return ReadPlyMesh(PathOf(*info_.groundtruth_mesh));
}

}  // namespace sonarmap::io
