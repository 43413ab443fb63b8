#include "frontend/odometry.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "core/trajectory.hpp"
#include "frontend/motion_prior.hpp"
#include "frontend/preprocess.hpp"
#include "frontend/registration.hpp"

namespace sonarmap::frontend {

RegistrationConfig RegistrationFor(const OdometryConfig& config, bool constant_velocity) {
    RegistrationConfig registration = config.registration;
    if (constant_velocity) {
        registration.converge_on_remaining = registration.cv_converge_on_remaining;
        registration.convergence_step = registration.cv_convergence_step;
        registration.max_extrapolation = registration.cv_max_extrapolation;
        registration.max_iterations = registration.cv_max_iterations;
    }
    return registration;
}

PreprocessConfig PreprocessFor(const OdometryConfig& config) {
    PreprocessConfig preprocess = config.preprocess;
    if (config.prior.kind == PriorKind::kConstantVelocity) {
        preprocess.column_fit_rows = preprocess.cv_column_fit_rows;
    }
    return preprocess;
}

namespace {

// Products of poses lose orthonormality slowly; re-project the rotation onto SO(3).
Eigen::Isometry3d Orthonormalized(Eigen::Isometry3d T) {
    T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
    return T;
}

}  // namespace

Odometry::Odometry(const OdometryConfig& config, const SensorModel& sensor,
                   const Eigen::Isometry3d& T_world_sonar_first)
    : config_(config),
      registration_(RegistrationFor(config, config.prior.kind == PriorKind::kConstantVelocity)),
      gap_registration_(RegistrationFor(config, true)),
      preprocess_(PreprocessFor(config)),
      sensor_(sensor),
      directions_(PixelDirections(sensor)),
      T_world_sonar_first_(T_world_sonar_first),
      map_(config.map.voxel_size_m, config.map.max_distance_m, config.map.max_points_per_voxel,
           config.registration.point_to_plane),
      threshold_(config.threshold, config.preprocess.range_max_m),
      keyframe_selector_(config.keyframes),
      leveler_(config.depth.leveling),
      vio_scale_(config.prior) {}

std::optional<Eigen::Matrix3d> Odometry::GyroFor(const ScanAiding& aiding) const {
    if (aiding.vio_increment || !config_.prior.UsesGyro()) return std::nullopt;
    return aiding.gyro_rotation;
}

Eigen::Isometry3d Odometry::Predict(const std::optional<Eigen::Isometry3d>& vio_increment,
                                    const std::optional<Eigen::Matrix3d>& gyro_rotation) const {
    if (poses_.empty()) return T_world_sonar_first_;
    if (vio_increment) return poses_.back() * *vio_increment;  // Eq. (10)
    if (poses_.size() < 2) {
        Eigen::Isometry3d T = poses_.back();
        if (gyro_rotation) T.linear() = T.linear() * *gyro_rotation;
        return T;
    }
    if (gyro_rotation) {  // Eq. (8)'s translation, the gyro's rotation
        Eigen::Isometry3d increment = poses_[poses_.size() - 2].inverse() * poses_.back();
        increment.linear() = *gyro_rotation;
        return poses_.back() * increment;
    }
    return ConstantVelocityPrediction(poses_[poses_.size() - 2], poses_.back(),
                                      config_.prior.cv_tilt_rate_damping,
                                      config_.prior.cv_roll_rate_damping);  // Eqs. (8)-(8c)
}

Result<OdometryStep> Odometry::Register(const Scan& scan, const ScanAiding& aiding) {
    const std::optional<double>& z_world_depth_m = aiding.z_world_depth_m;
    if (!std::isfinite(scan.stamp_s) || (scans_ > 0 && !(scan.stamp_s > last_stamp_s_))) {
        return InvalidArgument("scan " + std::to_string(scan.index) + ": stamp " +
                               std::to_string(scan.stamp_s) + " is not after the previous " +
                               std::to_string(last_stamp_s_));
    }
    if (aiding.vio_increment && !IsValidPose(*aiding.vio_increment)) {
        return InvalidArgument("scan " + std::to_string(scan.index) +
                               ": the VIO increment is not a finite rigid motion");
    }
    if (aiding.gyro_rotation && !IsValidRotation(*aiding.gyro_rotation)) {
        return InvalidArgument("scan " + std::to_string(scan.index) +
                               ": the gyro rotation is not a finite rotation matrix");
    }
    if (aiding.up_sonar &&
        !(aiding.up_sonar->allFinite() && std::abs(aiding.up_sonar->norm() - 1.0) < 1e-3)) {
        return InvalidArgument("scan " + std::to_string(scan.index) +
                               ": the gravity direction is not a finite unit vector");
    }
    std::optional<Eigen::Isometry3d> vio_increment = aiding.vio_increment;
    if (vio_increment) *vio_increment = vio_scale_.Apply(*vio_increment);  // Eq. (10b)
    OdometryStep step;
    step.vio_scale = vio_scale_.scale();
    const auto preprocess_start = std::chrono::steady_clock::now();
    const std::vector<Eigen::Vector3d> points = Preprocess(scan, sensor_, directions_, preprocess_);
    step.preprocess_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - preprocess_start).count();
    step.points = static_cast<int>(points.size());
    const std::optional<Eigen::Matrix3d> gyro_rotation = GyroFor(aiding);
    const Eigen::Isometry3d T_pred = Predict(vio_increment, gyro_rotation);
    step.used_vio = vio_increment.has_value() && !poses_.empty();
    step.used_gyro = gyro_rotation.has_value() && !poses_.empty();
    step.fallback =
        config_.prior.kind == PriorKind::kVio && !vio_increment.has_value() && !poses_.empty();
    step.threshold_m = threshold_.ThresholdM();
    const bool use_depth =
        config_.depth.enabled && z_world_depth_m.has_value() && std::isfinite(*z_world_depth_m);
    const bool enough_points = step.points >= config_.registration.min_points;
    // Sonar-only (no VIO, so no gravity direction) the depth enters through Eq. (3c) alone:
    // Eq. (3)'s residual holds z against a map that keeps the tilt, and the tilt runs away
    // (depth_leveling.hpp). VIO runs, in their gaps too, keep Eq. (3).
    const bool gravity_seen = aiding.up_sonar.has_value() && config_.prior.gravity_weight > 0.0;
    const bool leveling = use_depth && config_.use_sonar && !gravity_seen &&
                          config_.prior.kind == PriorKind::kConstantVelocity &&
                          config_.depth.leveling.gain > 0.0;

    step.T_world_sonar = T_pred;
    step.startup = step.used_vio && scans_ < static_cast<size_t>(config_.prior.vio_startup_scans);
    if (config_.use_sonar && enough_points && !map_.empty() && !step.startup) {
        RegistrationAiding residuals;
        if (use_depth && !leveling) {
            residuals.depth = DepthObservation{*z_world_depth_m, config_.depth.weight};
        }
        const MotionPriorConfig& prior = config_.prior;
        const bool from_vio = step.used_vio;
        const bool have_velocity = poses_.size() >= 2;
        if (from_vio || have_velocity) {
            MotionPriorObservation motion;
            motion.T_world_sonar = T_pred;
            motion.translation_weight =
                from_vio ? prior.vio_translation_weight : prior.cv_translation_weight;
            const bool vio_startup =
                scans_ < static_cast<size_t>(std::max(0, prior.vio_startup_rotation_scans));
            motion.rotation_weight =
                from_vio && vio_startup
                    ? std::max(prior.vio_startup_rotation_weight, prior.vio_rotation_weight)
                : from_vio       ? prior.vio_rotation_weight
                : step.used_gyro ? prior.gyro_rotation_weight
                                 : prior.cv_rotation_weight;
            if (motion.translation_weight > 0.0 || motion.rotation_weight > 0.0) {
                residuals.motion = motion;
            }
        }
        if (aiding.up_sonar && config_.prior.gravity_weight > 0.0) {
            residuals.gravity = GravityObservation{*aiding.up_sonar, config_.prior.gravity_weight};
        }
        const RegistrationResult reg = RegisterScan(
            points, map_, T_pred, threshold_.MaxCorrespondenceM(), threshold_.KernelM(),
            step.fallback && config_.registration.cv_keys_in_vio_gaps ? gap_registration_
                                                                      : registration_,
            residuals);
        step.iterations = reg.iterations;
        step.correspondences = reg.correspondences;
        if (reg.correspondences >= config_.registration.min_correspondences &&
            IsValidPose(reg.T_world_sonar)) {
            step.T_world_sonar = reg.T_world_sonar;
            step.registered = true;
            threshold_.UpdateModelDeviation(T_pred.inverse() * reg.T_world_sonar);
            if (from_vio) {  // Eq. (10c)
                const Eigen::Isometry3d T_previous_inverse = poses_.back().inverse();
                vio_scale_.Learn((T_previous_inverse * T_pred).translation(),
                                 (T_previous_inverse * reg.T_world_sonar).translation());
            }
        }
    }
    const bool first = poses_.empty();
    if (use_depth && !leveling && !first && (!step.registered || config_.depth.weight <= 0.0)) {
        // No depth residual in the registration: low-pass z towards the depth reading.
        double& z = step.T_world_sonar.translation().z();
        z += config_.depth.prior_only_gain * (*z_world_depth_m - z);
    }
    step.skipped = config_.use_sonar && !first && !step.registered && !step.startup;
    step.T_world_sonar = Orthonormalized(step.T_world_sonar);
    if (leveling) {
        // Eq. (3c): re-level the local world (map, the poses Eq. (8) extrapolates, this pose).
        leveler_.Add(step.T_world_sonar.translation(), *z_world_depth_m);
        if (const std::optional<Eigen::Isometry3d> C = leveler_.Correction()) {
            step.T_world_sonar = Orthonormalized(*C * step.T_world_sonar);
            for (Eigen::Isometry3d& T : poses_) T = *C * T;
            map_.Transform(*C);
            keyframe_selector_.Transform(*C);
            step.releveled = true;
        }
    }
    if (step.fallback || step.skipped) ++unaided_since_keyframe_;
    if (vio_rotation_since_keyframe_) {
        if (step.used_vio) {
            // Re-normalised so that a long chain stays a rotation (core IsValidRotation).
            *vio_rotation_since_keyframe_ =
                Eigen::Quaterniond(*vio_rotation_since_keyframe_ * vio_increment->linear())
                    .normalized()
                    .toRotationMatrix();
        } else {
            vio_rotation_since_keyframe_.reset();
        }
    }

    if (config_.use_sonar && enough_points) {
        std::vector<Eigen::Vector3d> map_points =
            VoxelDownsample(points, 0.5 * config_.map.voxel_size_m);
        for (Eigen::Vector3d& p : map_points) p = step.T_world_sonar * p;
        map_.Update(map_points, step.T_world_sonar.translation());
    }
    if (keyframe_selector_.IsKeyframe(step.T_world_sonar, scan.stamp_s)) {
        keyframe_selector_.Accept(step.T_world_sonar, scan.stamp_s);
        Keyframe keyframe;
        keyframe.scan_index = scan.index;
        keyframe.stamp_s = scan.stamp_s;
        keyframe.T_world_sonar = step.T_world_sonar;
        keyframe.points_sonar.reserve(points.size());
        for (const Eigen::Vector3d& p : points) keyframe.points_sonar.push_back(p.cast<float>());
        keyframe.unaided_scans = unaided_since_keyframe_;
        unaided_since_keyframe_ = 0;
        keyframe.vio_rotation_from_previous = vio_rotation_since_keyframe_;
        vio_rotation_since_keyframe_ = Eigen::Matrix3d::Identity();
        keyframes_.push_back(std::move(keyframe));
        step.keyframe = true;
    }
    poses_.push_back(step.T_world_sonar);
    if (poses_.size() > 2) poses_.erase(poses_.begin());
    last_stamp_s_ = scan.stamp_s;
    ++scans_;
    return step;
}

}  // namespace sonarmap::frontend
