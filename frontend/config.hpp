// Configuration of the sonar odometry: plain structs with defaults, units in the comments, and
// the reason for each default (docs/odometry.md has the long form). Each module receives only
// its own part. LoadOdometryConfig reads a YAML file at the edge; IsValid says what is wrong.
#pragma once

#include <string>

#include "core/status.hpp"

namespace sonarmap::frontend {

struct PreprocessConfig {
    double range_min_m = 0.5;   // echoes nearer than this are dropped (ringing, the vehicle)
    double range_max_m = 15.0;  // the sensor's reach; farther returns are not reported anyway
    // Isolated-pixel test: a return is kept when at least `min_neighbours` of its 8 range-image
    // neighbours hold a return within neighbour_tolerance_m + neighbour_tolerance_ratio * r.
    // Speckle (0.2 % of pixels, random range) almost never has such a neighbour; a surface
    // seen by beams 2 x 4 pixels wide always has several.
    int min_neighbours = 2;
    double neighbour_tolerance_m = 0.10;
    double neighbour_tolerance_ratio = 0.02;
};

struct LocalMapConfig {
    // 0.15 m: twice the sonar's range noise at 15 m is ~5 cm, the horizontal footprint at 15 m
    // is 0.16 m; a cave wall's roughness lives at this scale. Points entering the map are
    // downsampled on a voxel_size_m / 2 grid (KISS-ICP's alpha = 0.5).
    double voxel_size_m = 0.15;
    int max_points_per_voxel = 8;  // a surface crossing a voxel holds ~4-8 points at voxel/2
    double max_distance_m = 25.0;  // voxels farther than this from the sonar are removed
};

struct RegistrationConfig {
    int max_iterations = 30;  // Gauss-Newton steps at most
    // Stop when |dx| (metres and radians mixed, as KISS-ICP) falls below this. KISS-ICP's 1e-4
    // takes ~27 iterations on sonar scans (point-to-point slides along smooth walls); 1e-3
    // takes ~9 at the same accuracy (1 mm a step is below the range noise).
    double convergence_step = 1e-3;
    int min_points = 100;          // scans with fewer valid points are skipped and counted
    int min_correspondences = 50;  // fewer associations: the scan is skipped, pose = prior
};

struct AdaptiveThresholdConfig {
    // Sub-metre start: at 5 Hz and ~0.5 m/s the vehicle moves 0.1 m between scans; a 0.5 m
    // first sigma (1.5 m correspondence gate) tolerates a 5 deg heading error at 15 m.
    double initial_threshold_m = 0.5;
    // Deviations below this (a well-predicted step) do not update the estimate: 1 cm is about
    // the sonar's range noise; KISS-ICP uses 0.1 m for LiDAR.
    double min_motion_m = 0.01;
    double min_threshold_m = 0.05;  // floor on sigma: keeps the gate above the range noise
};

enum class PriorKind { kConstantVelocity, kVio };

struct MotionPriorConfig {
    PriorKind kind = PriorKind::kConstantVelocity;
    bool nearest_sample = false;  // VIO prior at the nearest sample instead of interpolated
    double max_gap_s = 0.2;       // VIO samples farther apart than this are a tracking gap
    double max_speed_m_s = 3.0;   // a VIO step faster than this is a jump: fall back to CV
    double max_rate_deg_s = 90.0;
};

struct DepthConfig {
    bool enabled = false;
    // Information of the depth residual, as the weight of this many perfectly-matched points
    // of the ICP normal equations (1 / m^2 each). Strong enough to stop z drift in tunnels,
    // soft enough not to pass the sensor's 2 cm noise into every pose.
    double weight = 20.0;
    // Without sonar registration (use_sonar false) z is pulled towards the depth reading by
    // this share per scan: a low-pass of ~5 scans (1 s) against the sensor's 2 cm noise.
    double prior_only_gain = 0.2;
};

struct KeyframeConfig {
    double distance_m = 1.0;  // a new keyframe after this much travel
    double rotation_deg = 15.0;
    double interval_s = 5.0;  // or after this much time
};

struct OdometryConfig {
    PreprocessConfig preprocess;
    LocalMapConfig map;
    RegistrationConfig registration;
    AdaptiveThresholdConfig threshold;
    MotionPriorConfig prior;
    DepthConfig depth;
    KeyframeConfig keyframes;
    bool use_sonar = true;  // false: poses are the motion prior only (evaluation baseline)

    [[nodiscard]] bool IsValid(std::string* why) const;
};

// Reads an OdometryConfig YAML file: keys as the struct members, grouped by section
// ("map: {voxel_size_m: 0.2}"); missing keys keep their defaults. Unknown keys, wrong types and
// values that IsValid rejects are errors naming the file and the key.
[[nodiscard]] Result<OdometryConfig> LoadOdometryConfig(const std::string& path);

}  // namespace sonarmap::frontend
