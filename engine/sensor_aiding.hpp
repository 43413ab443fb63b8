// The other sensors of a dive as they arrive: VIO poses of the camera (T_odom_camera) and
// pressure depth, pushed in time order, turned into what the odometry needs for each scan
// (frontend::ScanAiding) and into the first pose's attitude and height.
//
// Samples are interpolated at the scan stamp, so a scan is best pushed after the first VIO and
// depth sample at or after its stamp (the offline loop does exactly that); without one the
// scan gets no VIO increment (constant velocity) or no depth. Only the samples a later scan
// can still use are kept: from the last one before the previous scan on.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "core/trajectory.hpp"
#include "frontend/config.hpp"
#include "frontend/odometry.hpp"
#include "io/dataset.hpp"

namespace sonarmap::engine {

// World z of the sonar from depth samples (increasing stamps): z = z_surface_m - depth(t),
// depth linear between the neighbours of `stamp_s` when they are at most 1 s apart (a sample
// at exactly `stamp_s` is used as is); empty outside the samples or across a gap.
std::optional<double> DepthZ(const std::vector<io::DepthSample>& samples, double z_surface_m,
                             double stamp_s);

class SensorAiding {
  public:
    // `T_sonar_camera` maps camera-frame points to the sonar frame (the VIO's extrinsic).
    SensorAiding(const frontend::MotionPriorConfig& prior, const Eigen::Isometry3d& T_sonar_camera,
                 double z_surface_m);

    // Errors (InvalidArgument, naming the stamp): a non-finite stamp, a stamp not after the
    // previous sample's, a pose that is not a finite rigid motion, a non-finite depth.
    [[nodiscard]] Status PushPrior(double stamp_s, const Eigen::Isometry3d& T_odom_camera);
    [[nodiscard]] Status PushDepth(double stamp_s, double depth_m);
    // Angular rate of the sonar (rad/s, sonar frame); also refused: a non-finite rate.
    [[nodiscard]] Status PushGyro(double stamp_s, const Eigen::Vector3d& rate_rad_s);

    bool HasPriors() const { return !priors_.empty(); }

    // T_odom_sonar(t) = T_odom_camera(t) T_sonar_camera^-1 (gravity-aligned), if known at t.
    std::optional<Eigen::Isometry3d> OdomSonarAt(double stamp_s) const;
    // The sonar's world z from depth at t, if known.
    std::optional<double> DepthZAt(double stamp_s) const;

    // R_sonar(from)_sonar(to): the gyro's rates integrated over [from_s, to_s] (linear between
    // samples); empty unless samples cover the interval with no two more than
    // prior.max_gap_s apart.
    std::optional<Eigen::Matrix3d> GyroRotation(double from_s, double to_s) const;

    // What the odometry gets for a scan at `stamp_s` after one at `previous_stamp_s` (none for
    // the first scan): the VIO increment and the up direction when `use_vio`, the depth z when
    // `use_depth`, the gyro's rotation since the previous scan when there are gyro samples.
    frontend::ScanAiding ForScan(double stamp_s, const std::optional<double>& previous_stamp_s,
                                 bool use_vio, bool use_depth) const;

    // Forgets the samples no scan after `stamp_s` can use.
    void Forget(double stamp_s);

  private:
    frontend::MotionPriorConfig prior_config_;
    Eigen::Isometry3d T_sonar_camera_;
    double z_surface_m_;
    std::vector<StampedPose> priors_;  // T_odom_camera, increasing stamps
    std::vector<io::DepthSample> depth_;
    std::vector<io::GyroSample> gyro_;
};

}  // namespace sonarmap::engine
