// The dataset folder (docs/dataset.md): dataset.yaml, scans/index.csv, scans/NNNNNN.png|ply and
// the optional prior odometry, depth, ground truth, ground-truth mesh and labels.
// Dataset reads and validates one; DatasetWriter writes one, dataset.yaml last.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "core/status.hpp"
#include "core/trajectory.hpp"
#include "core/triangle_mesh.hpp"

namespace sonarmap::io {

struct PriorOdometryInfo {
    std::string file = "prior_odometry.tum";  // T_odom_camera (TUM), relative to the dataset
    Eigen::Isometry3d T_sonar_camera = Eigen::Isometry3d::Identity();  // camera -> sonar
};

struct DepthInfo {
    std::string file = "depth.csv";  // timestamp_s,depth_m (depth positive down)
    double z_surface_m = 0.0;        // z_world = z_surface_m - depth_m
};

// A gyroscope rigidly mounted on the sonar (an IMU's rate channels; the Sonar 3D-15 carries
// one). Only its rotation to the sonar matters: a rigid body turns at one rate everywhere.
struct GyroInfo {
    std::string file = "gyro.csv";  // timestamp_s,wx_rad_s,wy_rad_s,wz_rad_s (gyro frame)
    Eigen::Isometry3d T_sonar_gyro = Eigen::Isometry3d::Identity();  // gyro -> sonar
};

struct DatasetInfo {
    int version = 1;
    SensorModel sensor;
    std::string scans_index = "scans/index.csv";
    std::optional<PriorOdometryInfo> prior_odometry;
    std::optional<DepthInfo> depth;
    std::optional<GyroInfo> gyro;
    std::optional<std::string> groundtruth;       // e.g. "groundtruth.tum" (T_world_sonar)
    std::optional<std::string> groundtruth_mesh;  // e.g. "groundtruth_mesh.ply"
    std::optional<std::string> labels;            // folder, e.g. "labels"
    std::map<std::string, std::string> metadata;  // free-form (scene, seed, generator)
};

struct ScanEntry {
    int index = 0;
    double stamp_s = 0.0;
    std::string file;  // relative to the dataset directory
};

// Physical bounds on the aiding sensors' samples, for the readers and the pipeline's push
// calls alike: a value outside them is a corrupt sample, never a measurement.
inline constexpr double kMinDepthM = -100.0;   // a gauge at the surface reads about 0
inline constexpr double kMaxDepthM = 12000.0;  // the deepest sea is 10.9 km
// Per axis, ~5700 deg/s: MEMS gyros saturate at 2000-4000 deg/s (35-70 rad/s).
inline constexpr double kMaxGyroRateRadS = 100.0;
// Empty when a gauge could read `depth_m` (finite), else why not: "1e+308 m is no depth
// (expected -100 to 12000 m, positive down)".
std::string DepthProblem(double depth_m);
// The same for one axis of a gyro rate (finite): "150 rad/s is beyond any gyro (...)".
std::string GyroRateProblem(double rate_rad_s);

struct DepthSample {
    double stamp_s = 0.0;
    double depth_m = 0.0;  // positive down
};

struct GyroSample {
    double stamp_s = 0.0;
    Eigen::Vector3d rate_rad_s = Eigen::Vector3d::Zero();  // angular rate, gyro frame
};

class Dataset {
  public:
    // Parses and validates dataset.yaml and the scan index (indices 0..N-1 in order, stamps
    // strictly increasing, every scan file exists). Optional files are only checked to exist.
    [[nodiscard]] static Result<Dataset> Open(const std::string& directory);

    const DatasetInfo& info() const { return info_; }
    const std::string& directory() const { return directory_; }
    size_t ScanCount() const { return scans_.size(); }
    const std::vector<ScanEntry>& scans() const { return scans_; }

    // Scan i: a .png gives the range image (sensor width x height), a .ply the points (and the
    // "intensity" attribute). Errors name the scan index and the file.
    [[nodiscard]] Result<Scan> LoadScan(size_t i) const;
    // labels/<scan base name>.png (8-bit, sensor size). NotFound when the dataset has none.
    [[nodiscard]] Result<ByteImage> LoadLabels(size_t i) const;
    // T_odom_camera of the prior; NotFound when the dataset has none.
    [[nodiscard]] Result<Trajectory> LoadPriorOdometry() const;
    // Depth samples, increasing stamps, finite values; NotFound when absent.
    [[nodiscard]] Result<std::vector<DepthSample>> LoadDepth() const;
    // Gyro samples, increasing stamps, finite rates, rotated into the sonar frame
    // (T_sonar_gyro); NotFound when absent.
    [[nodiscard]] Result<std::vector<GyroSample>> LoadGyro() const;
    // T_world_sonar; NotFound when absent.
    [[nodiscard]] Result<Trajectory> LoadGroundTruth() const;
    [[nodiscard]] Result<TriangleMesh> LoadGroundTruthMesh() const;

    // `relative` resolved against the dataset directory.
    std::string PathOf(const std::string& relative) const;

  private:
    std::string directory_;
    DatasetInfo info_;
    std::vector<ScanEntry> scans_;
};

class DatasetWriter {
  public:
    // Creates `directory` (scans/ and labels/ when first needed). An existing dataset there is
    // replaced: its dataset.yaml is removed first, then its scans, labels and optional files.
    [[nodiscard]] static Result<DatasetWriter> Create(const std::string& directory,
                                                      const SensorModel& sensor);

    // Writes scans/NNNNNN.png (NNNNNN = ScanCount() so far), or scans/NNNNNN.ply when the scan
    // has points and no range image; `labels` (borrowed, may be null) to labels/NNNNNN.png.
    // Stamps must strictly increase; the range image and labels must have the sensor size.
    [[nodiscard]] Status AddScan(const Scan& scan, const ByteImage* labels = nullptr);
    void SetPriorOdometry(const Trajectory& T_odom_camera, const Eigen::Isometry3d& T_sonar_camera);
    void SetDepth(const std::vector<DepthSample>& samples, double z_surface_m);
    // Rates in the gyro frame, T_sonar_gyro its mounting.
    void SetGyro(const std::vector<GyroSample>& samples, const Eigen::Isometry3d& T_sonar_gyro);
    void SetGroundTruth(const Trajectory& T_world_sonar);
    void SetGroundTruthMesh(const TriangleMesh& mesh);
    void SetMetadata(const std::string& key, const std::string& value);
    // Writes the optional files, scans/index.csv, then dataset.yaml last.
    [[nodiscard]] Status Finish();

    size_t ScanCount() const { return scans_.size(); }
    const std::string& directory() const { return directory_; }

  private:
    std::string PathOf(const std::string& relative) const;

    std::string directory_;
    DatasetInfo info_;
    std::vector<ScanEntry> scans_;
    std::optional<Trajectory> prior_odometry_;
    std::optional<std::vector<DepthSample>> depth_;
    std::optional<std::vector<GyroSample>> gyro_;
    std::optional<Trajectory> groundtruth_;
    std::optional<TriangleMesh> groundtruth_mesh_;
};

}  // namespace sonarmap::io
