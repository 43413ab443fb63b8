// Keyframe selection: a scan becomes a keyframe when the sonar has travelled distance_m,
// turned rotation_deg or spent interval_s since the last keyframe. The keyframe keeps the
// preprocessed scan (sonar frame) for the back end (loop closure, submaps).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "frontend/config.hpp"

namespace sonarmap::frontend {

struct Keyframe {
    int scan_index = 0;
    double stamp_s = 0.0;
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();
    std::vector<Eigen::Vector3f> points_sonar;  // the preprocessed scan (float: memory)
    // Scans since the previous keyframe (this one included) whose motion no aid measured: the
    // VIO prior was selected but had a gap (constant-velocity fallback), or the registration
    // was skipped. The pose graph can loosen the odometry edge that spans them
    // (engine::LoopGraphConfig::odometry_sigma_*_per_unaided, off by default).
    int unaided_scans = 0;
    // The VIO's rotation from the previous keyframe to this one, R_previous_this (sonar frame),
    // chained from its per-scan increments; none for the first keyframe and when a scan since
    // the previous one had no VIO increment. The pose graph can add it as a factor
    // (engine::LoopGraphConfig::vio_rotation_sigma_deg, off by default).
    std::optional<Eigen::Matrix3d> vio_rotation_from_previous;
};

class KeyframeSelector {
  public:
    explicit KeyframeSelector(const KeyframeConfig& config) : config_(config) {}

    // Whether a scan at this pose and time should become a keyframe (the first always does).
    bool IsKeyframe(const Eigen::Isometry3d& T_world_sonar, double stamp_s) const;
    // Records that a keyframe was taken here.
    void Accept(const Eigen::Isometry3d& T_world_sonar, double stamp_s);
    // The world was moved by T_new_old (a re-levelling, depth_leveling.hpp): the last keyframe's
    // pose follows it, so distance and turn keep being measured in one frame.
    void Transform(const Eigen::Isometry3d& T_new_old);

  private:
    KeyframeConfig config_;
    std::optional<Eigen::Isometry3d> last_pose_;
    double last_stamp_s_ = 0.0;
};

}  // namespace sonarmap::frontend
