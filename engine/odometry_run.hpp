// Sonar odometry over a dataset folder: the loop behind `sonarmap odometry`. An
// engine::Pipeline without loops or volume fed the dataset (engine/dataset_run.hpp) returns
// the trajectory, the keyframes and a summary.
//
// World frame (docs/odometry.md): gravity-aligned, z up. The first pose takes its rotation
// from the VIO prior, T_odom_sonar(t_0) = T_odom_camera(t_0) T_sonar_camera^-1 (the VIO is
// gravity-aligned), whenever the dataset has a prior, whatever prior drives the motion; without
// one, the sonar is assumed level and upright (x forward, z down: R = diag(1, -1, -1)). Its
// position is (0, 0, z_0) with z_0 = z_surface_m - depth(t_0) when the dataset has depth,
// else 0, so that the depth term constrains world z.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/trajectory.hpp"
#include "frontend/config.hpp"
#include "frontend/keyframes.hpp"
#include "io/dataset.hpp"

namespace sonarmap::engine {

struct OdometryRunSummary {
    size_t scans = 0;
    size_t registered = 0;
    size_t skipped = 0;     // too few points or correspondences: pose from the prediction
    size_t fallbacks = 0;   // VIO selected but gapped or jumping: constant velocity used
    size_t gyro_scans = 0;  // scans whose predicted rotation came from the gyro
    size_t levelings = 0;   // Eq. (3c) corrections of the local world (sonar-only with depth)
    size_t keyframes = 0;
    double mean_iterations = 0.0;  // over registered scans
    double mean_points = 0.0;      // preprocessed points per scan
    double final_threshold_m = 0.0;
    double final_vio_scale = 1.0;  // Eq. (10b)'s learnt correction of the VIO (1: off)
    double odometry_s = 0.0;       // time inside Odometry::Register
    double wall_s = 0.0;           // including reading the dataset (RunOdometry only)
    double scans_per_s = 0.0;      // scans / odometry_s
};

struct OdometryRunResult {
    Trajectory T_world_sonar;  // one pose per scan stamp
    std::vector<frontend::Keyframe> keyframes;
    OdometryRunSummary summary;
};

using OdometryProgress = std::function<void(size_t done, size_t total)>;

// `config.prior.kind == kVio` on a dataset without a prior is an InvalidArgument, as is
// `config.depth.enabled` without depth. Unreadable scans are errors naming the scan.
[[nodiscard]] Result<OdometryRunResult> RunOdometry(const io::Dataset& dataset,
                                                    const frontend::OdometryConfig& config,
                                                    const OdometryProgress& progress = {});

}  // namespace sonarmap::engine
