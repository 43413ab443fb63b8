// Timed poses with interpolation. Poses are Eigen::Isometry3d; a Trajectory of T_world_sonar
// maps sonar-frame points to the world frame. Stamps are strictly increasing.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace sonarmap {

struct StampedPose {
    double stamp_s = 0.0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

class Trajectory {
  public:
    Trajectory() = default;

    // Appends a pose; its stamp must be after the last one and the pose finite with an
    // orthonormal rotation, else an error that says which.
    [[nodiscard]] Status Append(double stamp_s, const Eigen::Isometry3d& pose);

    size_t size() const { return poses_.size(); }
    bool empty() const { return poses_.empty(); }
    const StampedPose& operator[](size_t i) const { return poses_[i]; }
    const std::vector<StampedPose>& poses() const { return poses_; }
    double StartS() const { return poses_.front().stamp_s; }
    double EndS() const { return poses_.back().stamp_s; }

    // Pose at `stamp_s`: translation interpolated linearly, rotation by slerp, between the two
    // neighbouring samples. Empty outside [StartS(), EndS()] or when the neighbours are more
    // than `max_gap_s` apart (a gap in the source).
    std::optional<Eigen::Isometry3d> Interpolate(
        double stamp_s, double max_gap_s = std::numeric_limits<double>::infinity()) const;
    // The sample closest in time, within `max_offset_s`.
    std::optional<Eigen::Isometry3d> Nearest(
        double stamp_s, double max_offset_s = std::numeric_limits<double>::infinity()) const;

    // Length of the path through the sample positions, metres.
    double PathLengthM() const;

  private:
    std::vector<StampedPose> poses_;
};

// Interpolates between two poses: t = 0 gives a, t = 1 gives b.
Eigen::Isometry3d InterpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t);

// Whether a pose is finite with a proper rotation (|R^T R - I| and |det R - 1| below 1e-6).
bool IsValidPose(const Eigen::Isometry3d& pose);
// The rotation part of that test: finite, orthonormal, determinant +1.
bool IsValidRotation(const Eigen::Matrix3d& R);

}  // namespace sonarmap
