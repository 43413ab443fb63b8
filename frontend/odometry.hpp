// Sonar odometry, one scan at a time: preprocess, predict (VIO increment or constant
// velocity), register against the local map with the adaptive threshold and the optional
// depth residual (VIO runs) or re-level from depth (sonar-only runs, Eq. 3c), update the map
// and the threshold, select keyframes. A thin class composing preprocess, motion_prior,
// registration, depth_leveling, adaptive_threshold, voxel_hash_map and keyframes.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "core/status.hpp"
#include "frontend/adaptive_threshold.hpp"
#include "frontend/config.hpp"
#include "frontend/keyframes.hpp"
#include "frontend/motion_prior.hpp"
#include "frontend/voxel_hash_map.hpp"

namespace sonarmap::frontend {

// The registration settings of a scan: config.registration with the cv_ keys (config.hpp) for
// a constant-velocity guess (sonar-only runs, and a VIO run's gap scans with
// cv_keys_in_vio_gaps).
RegistrationConfig RegistrationFor(const OdometryConfig& config, bool constant_velocity);
// The preprocessing of a run: config.preprocess with the footprint test's cv_column_fit_rows
// when the run is sonar-only (constant-velocity prior).
PreprocessConfig PreprocessFor(const OdometryConfig& config);

struct OdometryStep {
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();
    bool registered = false;  // ICP ran and its result is the pose
    bool skipped = false;     // too few points or correspondences: the pose is the prediction
    bool used_vio = false;    // the prediction came from the VIO increment
    bool fallback = false;    // VIO prior selected but unavailable here: constant velocity used
    bool startup = false;     // one of prior.vio_startup_scans: the pose is the VIO's prediction
    bool used_gyro = false;   // the predicted rotation came from the gyro (prior.gyro_* keys)
    bool keyframe = false;
    bool releveled = false;  // Eq. (3c) moved the local world after this scan's registration
    int points = 0;          // preprocessed source points
    int iterations = 0;
    int correspondences = 0;
    double threshold_m = 0.0;   // sigma of the adaptive threshold used for this scan
    double preprocess_s = 0.0;  // wall time of Preprocess() for this scan (steady clock)
    double vio_scale = 1.0;     // Eq. (10b)'s correction applied to this scan's VIO increment
};

// What the other sensors say about scan n, each optional.
struct ScanAiding {
    // T_sonar(n-1)_sonar(n) from VioPrior::Increment; empty: constant velocity.
    std::optional<Eigen::Isometry3d> vio_increment;
    // R_sonar(n-1)_sonar(n): the rotation the gyro's rates integrate to since the previous
    // scan (SensorAiding); used where the VIO gives no increment (prior.gyro_* keys).
    std::optional<Eigen::Matrix3d> gyro_rotation;
    // The sonar's z from the depth sensor (used when config.depth.enabled).
    std::optional<double> z_world_depth_m;
    // The world's up in the sonar frame from the VIO's gravity-aligned attitude
    // (VioPrior::UpInSonarAt; used when config.prior.gravity_weight > 0).
    std::optional<Eigen::Vector3d> up_sonar;
};

class Odometry {
  public:
    // `T_world_sonar_first` is the pose given to the first scan (the world frame's anchor).
    Odometry(const OdometryConfig& config, const SensorModel& sensor,
             const Eigen::Isometry3d& T_world_sonar_first = Eigen::Isometry3d::Identity());

    // Registers `scan` with what `aiding` holds. A stamp not after the previous scan's, a
    // non-finite increment or a non-unit up vector is an InvalidArgument.
    [[nodiscard]] Result<OdometryStep> Register(const Scan& scan, const ScanAiding& aiding = {});

    const std::vector<Keyframe>& keyframes() const { return keyframes_; }
    const VoxelHashMap& local_map() const { return map_; }
    double ThresholdM() const { return threshold_.ThresholdM(); }
    size_t ScanCount() const { return scans_; }
    // Eq. (10b)'s correction of the VIO's translations, as learnt so far (1: off or unlearnt).
    double VioScale() const { return vio_scale_.scale(); }

  private:
    Eigen::Isometry3d Predict(const std::optional<Eigen::Isometry3d>& vio_increment,
                              const std::optional<Eigen::Matrix3d>& gyro_rotation) const;
    // The gyro's rotation when this run uses it for a scan without a VIO increment.
    std::optional<Eigen::Matrix3d> GyroFor(const ScanAiding& aiding) const;

    OdometryConfig config_;
    RegistrationConfig registration_;      // config_.registration with the cv_ keys when sonar-only
    RegistrationConfig gap_registration_;  // with the cv_ keys, for a VIO run's gap scans
    PreprocessConfig preprocess_;          // config_.preprocess with the cv_ width when sonar-only
    SensorModel sensor_;
    std::vector<Eigen::Vector3d> directions_;  // PixelDirections(sensor_)
    Eigen::Isometry3d T_world_sonar_first_;
    VoxelHashMap map_;
    AdaptiveThreshold threshold_;
    KeyframeSelector keyframe_selector_;
    DepthLeveler leveler_;          // Eq. (3c), sonar-only with depth
    VioScaleCorrection vio_scale_;  // Eq. (10b, 10c)
    std::vector<Keyframe> keyframes_;
    std::vector<Eigen::Isometry3d> poses_;  // the last two, T_world_sonar
    double last_stamp_s_ = 0.0;
    size_t scans_ = 0;
    int unaided_since_keyframe_ = 0;  // Keyframe::unaided_scans of the next keyframe
    // Keyframe::vio_rotation_from_previous of the next keyframe, while every scan had the VIO.
    std::optional<Eigen::Matrix3d> vio_rotation_since_keyframe_;
};

}  // namespace sonarmap::frontend
