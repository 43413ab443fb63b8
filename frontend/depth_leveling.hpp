// Levelling from depth: the tilt error of a sonar-only trajectory, measured by the pressure
// sensor's depth along the recent path.
//
// Without an attitude reference ICP's roll and pitch drift where the 40 deg vertical field sees
// little floor or roof. A depth residual on each pose's z (Eq. 3) holds z but not the tilt: the
// local map carries the tilt, and ICP then fights the depth term instead of re-levelling. But
// depth along a path does measure the tilt. If the truth is the estimate turned by a small
// rotation theta = (theta_x, theta_y, 0) (world x, y) about the current position p_n, the true
// height of an earlier position p_i is, with v_i = p_i - p_n,
//   z_i = p_n,z + dz + v_i,z + (theta x v_i)_z = p_n,z + dz + v_i,z + theta_x v_i,y - theta_y v_i,x
// with dz the current pose's own z error. z_i is the depth sensor's reading at scan i, so each
// scan of the window gives one linear equation in x = (theta_x, theta_y, dz):
//   r_i = (z_i - p_n,z - v_i,z) - a_i^T x,   a_i = (v_i,y, -v_i,x, 1)                    (3c)
// solved by least squares with residual sigma sigma_m and a prior sigma on each tilt angle.
// A straight path fixes only the tilt across it, so the tilt about an axis is kept only where
// the window's rms horizontal spread across that axis is at least min_lever_m; else a roll
// about the run's own axis would follow centimetre wiggles of the path. dz stays the joint
// solve's, the z error at p_n given the tilt, also when a tilt is then dropped: re-solving dz
// with the kept tilt (the window's mean height error, which lags p_n) was measured and lost
// (sonar-only with depth, seed 1: RTE 700 m cave 1.27 -> 1.55 %, z RMSE 0.043 -> 0.100 m;
// cavern 5.33 -> 5.98 %; pier 12.76 -> 19.98 %). The window is the last window_m of path.
// The correction C, a share `gain` of the solution (rotation about p_n, then dz along z), is
// applied to the whole local world: map, poses, the last keyframe's pose and the window
// itself, so the next solve sees only what is left.
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <optional>
#include <string>

namespace sonarmap::frontend {

struct DepthLevelingConfig {
    // Share of the estimated tilt removed each time; 0 turns Eq. (3c) off and sonar-only runs
    // use Eq. (3)'s residual instead. Sonar-only with depth, seed 1, Eq. (3) -> Eq. (3c) at
    // 0.5: RTE 700 m cave 79.5 -> 1.27 %, cavern 34 -> 5.3 %, pier 48 -> 12.8 %; z RMSE
    // 0.44 -> 0.043 m on the cave (docs/benchmarks.md, "Session 14").
    double gain = 0.5;
    double window_m = 30.0;  // of path behind the current pose
    int every_scans = 10;    // a solve after this many scans (each correction moves the map)
    // Residual sigma: the sensor's 2 cm noise plus z errors that are not tilt (a slide of ICP
    // along z looks the same over a straight run). 0.05 without the lever-arm test: pier 15 %.
    double sigma_m = 0.1;
    double prior_deg = 2.0;     // prior sigma on each tilt angle per solve
    double max_step_deg = 1.0;  // cap on one correction's rotation
    double min_span_m = 3.0;    // no solve while the window's path is shorter than this
    double min_lever_m = 2.0;   // rms horizontal spread needed across a tilt axis (below)

    [[nodiscard]] bool IsValid(std::string* why) const;
};

// The window of (estimated position, depth height) pairs and the Eq. (3c) solve.
class DepthLeveler {
  public:
    explicit DepthLeveler(const DepthLevelingConfig& config) : config_(config) {}

    // Scan n's estimated sonar position (world) and its height from the depth sensor.
    void Add(const Eigen::Vector3d& p_world, double z_world_depth_m);

    // Eq. (3c)'s correction when one is due (every `every_scans` Add()s, the window long
    // enough, gain > 0), already scaled by gain and capped; else empty. The window is
    // transformed by it: the caller must apply the same correction to everything it keeps
    // in the world frame.
    [[nodiscard]] std::optional<Eigen::Isometry3d> Correction();

    // The last solve's full tilt estimate (rad, world x and y) before gain and cap.
    Eigen::Vector2d LastTiltRad() const { return last_tilt_rad_; }
    int Corrections() const { return corrections_; }

  private:
    struct Sample {
        Eigen::Vector3d p_world;
        double z_depth_m;
        double path_m;  // path length at this sample
    };

    DepthLevelingConfig config_;
    std::deque<Sample> window_;
    double path_m_ = 0.0;
    int since_solve_ = 0;
    int corrections_ = 0;
    Eigen::Vector2d last_tilt_rad_ = Eigen::Vector2d::Zero();
};

}  // namespace sonarmap::frontend
