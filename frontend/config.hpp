// Configuration of the sonar odometry: plain structs with defaults, units in the comments, and
// the reason for each default (docs/odometry.md has the long form). Each module receives only
// its own part. LoadOdometryConfig reads a YAML file at the edge; IsValid says what is wrong.
#pragma once

#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/status.hpp"
#include "frontend/depth_leveling.hpp"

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
    // Footprint test (preprocess.hpp): a return is dropped when its range misses the
    // line fitted through the ranges of the `column_fit_rows` pixels above and below it on the
    // same surface (within neighbour_tolerance_m + column_fit_tolerance_ratio x r x rows apart)
    // by more than column_fit_tolerance_rows x the fit's range change per row +
    // column_fit_noise_m: its echo came from off the beam's axis. 0 rows: no test. VIO runs use
    // column_fit_rows, sonar-only runs (constant-velocity prior) cv_column_fit_rows. Seed 1
    // sonar-only RTE, off -> 2 rows: cavern 4.64 -> 2.44 %, pier 11.69 -> 4.25 %, container
    // 9.16 -> 6.78 %, 700 m cave 0.985 -> 0.846 %; with the VIO prior it lost (pier 0.297 ->
    // 0.401 %, cavern 0.085 -> 0.125 %): the gravity direction holds the tilt there, and the
    // dropped grazing returns are most of the seabed (docs/benchmarks.md, "Session 30").
    int column_fit_rows = 0;
    int cv_column_fit_rows = 2;
    double column_fit_tolerance_rows = 0.6;
    double column_fit_noise_m = 0.02;
    // 0.05: a grazing floor's range changes by ~0.1-0.5 m a row; the isolated-pixel test's 0.02
    // would leave an off-axis echo's neighbours on one side only, and so untested.
    double column_fit_tolerance_ratio = 0.05;
    // Re-angling (preprocess.hpp): a return the footprint test keeps is placed at the pitch
    // where its column's fit meets its range, at most column_fit_reangle_rows off its axis,
    // where the fit's range changes by at most column_fit_reangle_max_m_per_row a row (0 rows:
    // on the axis). Sonar-only RTE, seeds 1 / 2 / 3: cavern 2.44 / 1.41 / 0.54 -> 0.47 / 0.39 /
    // 0.32 % (one ray per beam, no footprint at all: 0.53 % on seed 1); 700 m cave 0.85 / 0.73
    // / 1.80 -> 0.85 / 0.75 / 0.76 %; pier and container within their spread. Re-angling the
    // grazed returns too (no limit) gains as much on the cavern but tips the 700 m cave in
    // replays (mean end tilt 0.69 -> 0.95 deg); the grazed ones alone give the cavern nothing
    // (docs/benchmarks.md, "Session 31").
    double column_fit_reangle_rows = 0.3;
    double column_fit_reangle_max_m_per_row = 0.1;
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
    // Stop when the step (the sonar's displacement in metres and rotation in radians, mixed as
    // KISS-ICP's |dx|, but measured at the sonar rather than the world origin, where a 1e-5 rad
    // turn 200 m away reads as 2 mm) falls below this. Point-to-point ICP converges slowly
    // along smooth walls, and stopping early leaves part of each step undone. On an 80 s cave
    // run (RTE with VIO / sonar-only, mean iterations with VIO): 1e-3: 0.83 / 1.38 %, 2.3;
    // 3e-4: 0.26 / 0.68 %, 5.9; 1e-4 (KISS-ICP's): 0.11 / 0.42 %, 14.6 (2.5x the cost).
    double convergence_step = 3e-4;
    // Stop on the distance still to go rather than on the step: while the fine steps shrink by
    // rho = |step| / |previous step| < 1, what is left of the series is |step| / (1 - rho)
    // (rho capped at 0.95, a 20x look-ahead), and that must fall below convergence_step. It
    // runs on where ICP creeps and stops at once where it has converged.
    bool converge_on_remaining = false;
    // Coarse to fine: the first steps use every coarse_stride-th source point; the stride
    // halves once a step is below coarse_step (stride / coarse_stride)^2 (1 cm on every 4th
    // point, 2.5 mm on every 2nd), and the last steps use every point until convergence
    // (1 = always every point). The steps that settle the result see the dense source; on an
    // 80 s cave run this matched the all-points RTE (0.27 % with VIO) at fewer point visits.
    int coarse_stride = 4;
    double coarse_step = 1e-2;
    // Fine steps that repeat the previous one's direction (cos > 0.95) at a ratio rho < 1 are
    // stretched by 1 / (1 - rho), at most this much (Aitken's extrapolation of the linear
    // convergence along smooth walls, registration.cpp); 1 disables it.
    double max_extrapolation = 4.0;
    // Sonar-only runs (constant-velocity prior) use these four instead of
    // converge_on_remaining, convergence_step, max_extrapolation and max_iterations. With the VIO
    // prior, the ICP that stops early keeps the prior in the directions the view hardly fixes,
    // which is right: the VIO is the better guess there (stopping on the remaining distance raised
    // pier RTE 0.83 -> 1.07 % and container 1.34 -> 2.05 %). The constant-velocity guess is not,
    // and what ICP leaves undone is fed back as a rate by Eq. (8). Sonar-only RTE, seed 1 (seed 2),
    // default against these off: 700 m cave 1.89 -> 0.99 % (3.97 -> 0.85 %), cavern 8.81 ->
    // 4.64 % (7.32 -> 7.16 %), container 10.02 -> 9.16 %, pier 8.92 -> 11.69 % (docs/
    // benchmarks.md, "Session 11"), at 10-20 % more iterations (odometry_bench, session 12:
    // 125-128 scans/s).
    bool cv_converge_on_remaining = true;
    double cv_convergence_step = 3e-4;
    double cv_max_extrapolation = 10.0;
    int cv_max_iterations = 60;
    // A VIO run's gap scans (the VIO has nothing, Eq. (8) predicts) register with the four cv_
    // keys too, for the reason above: there the guess is constant velocity, not the VIO. Fusion
    // RTE, false -> true, seed 1: container 1.921 -> 1.295 % (its 3 s gap at the door: heading
    // error after it +8.2 -> +3.3 deg), pier 0.680 -> 0.385 %, cavern 0.088 -> 0.085 %, 700 m
    // cave 0.398 -> 0.413 %; seed 2 / 3: pier 0.421 -> 0.418 / 0.338 -> 0.338, cavern 0.132 ->
    // 0.132 / 0.131 -> 0.131, cave 0.343 -> 0.338 / 0.404 -> 0.414 (docs/benchmarks.md,
    // "Session 21"). Converging on every fusion scan instead was measured and not kept. With
    // depth on the gain is gone (container 1.904 -> 1.976 %, pier 0.637 -> 0.675 %): the depth
    // residual slows the convergence, and the cv_ stop comes too soon there. A deeper stop
    // (1e-4, 200 iterations) swings the other way without depth (pier 0.385 -> 1.045 %): a gap's
    // outcome is sensitive to where its scans stop.
    bool cv_keys_in_vio_gaps = true;
    // Residual: point-to-point (KISS-ICP) by default; point-to-plane against the local map's
    // voxel normals where a voxel is planar (no residual elsewhere) as an option. See
    // docs/odometry.md for the measured difference.
    bool point_to_plane = false;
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
    // Weight (1 / rad^2, in the units of the ICP sums, where a matched point weighs ~1 / m^2)
    // of the VIO's gravity direction on the scan's roll and pitch (Eq. 3b of registration.hpp).
    // ICP's roll and pitch drift in tunnels (the 40 deg vertical field sees little floor or
    // ceiling), and a pitch error turns into z drift; the VIO's are observable through the IMU.
    // 1e5 equals ~1 600 points at 8 m: it holds the weak modes, leaves the well-seen ones to
    // the sonar. 0 disables it.
    double gravity_weight = 1e5;
    // Weights of the predicted pose on the registration (Eq. 3c of registration.hpp), in the
    // units of the ICP sums (a matched point weighs ~1 / m^2): the prediction counts like this
    // many points placed exactly where it says. Directions the scan pins down (thousands of
    // points) barely feel it; directions it does not (sliding along a smooth tunnel, where the
    // ICP Hessian's weakest eigenvalue is ~10) lean on the prediction instead of drifting.
    // VIO rotation: 3e4, about what 500 points at 8 m say about the yaw, against a scan's
    // 10 000-15 000. The VIO's heading increments are far steadier scan to scan than the
    // scan-to-map ICP's (simulated, median error per scan: VIO 0.006 deg; fusion odometry
    // without the weight 0.036 deg on the container, 0.026 the pier, 0.013 the cavern and the
    // 700 m cave, where multipath, a flat seabed or a box's symmetry move the match), and
    // the VIO's slow heading bias (0.6 deg/min) is left to the map, which pulls harder as it
    // grows. Fusion RTE, 0 -> 3e4, seed 1: 700 m cave 0.398 -> 0.398 %, cavern 0.147 ->
    // 0.088, pier 0.825 -> 0.680, container 1.338 -> 1.921 (its 3 s VIO gap at the door, where
    // the view hardly fixes the yaw, turned 2-6 deg one way or the other); seed 2: container
    // 0.970 -> 0.283, pier 1.141 -> 0.421, cavern 0.130 -> 0.132; seed 3 container 1.295 ->
    // 0.612, pier 1.501 -> 0.338, cavern 0.322 -> 0.131; the cave lost a little on seeds 2 and 3
    // (0.325 -> 0.343, 0.394 -> 0.404). 1e5 lost on the cave (0.426 %, seed 1). Fusion PGO
    // false loops over the twelve runs 14 -> 6 (docs/benchmarks.md, "Session 19").
    // VIO translation: off. 200 (with rotation 1000) was measured and lost: RTE 0.354 -> 0.390 %
    // on the 700 m cave, 0.122 -> 0.167 % on the cavern; the VIO's own 1-3 % scale error is
    // worse than ICP's weak directions.
    double vio_translation_weight = 0.0;
    double vio_rotation_weight = 3e4;
    // Constant velocity: the vehicle's speed changes by a few cm a step (sonar-only: 80 s cave
    // 0.78 -> 0.72 % RTE, 40 s 0.57 -> 0.41 %; cavern 8.40 -> 8.76 %, within its spread).
    double cv_translation_weight = 2.0;
    double cv_rotation_weight = 20.0;
    // Eq. (8b) of motion_prior.hpp: the share of the last roll and pitch rate (sonar frame)
    // that the constant-velocity prediction drops, 0 to 1. Where the view hardly fixes tilt
    // (tunnels, the open chamber) ICP leaves part of each tilt error in the pose, Eq. (8) feeds
    // it into the next prediction as a rate, and the tilt runs away. Sonar-only RTE, 1 against
    // 0: 700 m cave 1.89 -> 0.97 % (seed 1), 3.97 -> 3.08 % (seed 2); cavern 8.81 -> 3.83,
    // 7.32 -> 3.74, 4.63 -> 2.66 % (seeds 1-3). But pier 8.92 -> 12.79 % and container
    // 10.02 -> 11.00 % (seed 1): there seabed and pilings fix the tilt and the plain prediction
    // is the better guess. 0.5 was worse than both on the cave (docs/benchmarks.md, "Session
    // 10"). Off by default; for a sonar mounted near level (x and y are roll and pitch).
    double cv_tilt_rate_damping = 0.0;
    // Eq. (8c): the share of the last roll rate about the boresight (sonar x) that the
    // constant-velocity prediction drops, 0 to 1, on top of cv_tilt_rate_damping. It keeps the
    // pitch rate, and with a pitched-down sonar drops only the boresight's share of a turn.
    // Sonar-only RTE, seeds 1-3, 0 -> 0.5: 700 m cave 0.85 / 0.75 / 0.76 -> 0.77 / 0.77 /
    // 0.65 %, 300 m cave 0.75 / 1.80 / 3.05 -> 0.75 / 1.23 / 0.65 %, cavern 0.47 / 0.39 / 0.32
    // -> 0.47 / 0.37 / 0.27 %, pier 7.68 / 2.82 / 4.11 -> 5.25 / 3.34 / 6.21 %, container
    // 7.18 / 9.31 / 9.06 -> 6.49 / 10.22 / 8.82 %; the 700 m cave's roll error over 10 scans
    // 1.92 -> 1.28 deg rms (docs/benchmarks.md, "Session 33"). 1 was worse on the cavern
    // (0.47 -> 0.71 %). Fusion runs take a gap's rotation from the gyro (gyro_in_vio_gaps),
    // so this reaches them only without one.
    double cv_roll_rate_damping = 0.5;
    // The first this many scans of a run whose prediction comes from the VIO take that
    // prediction as their pose, unregistered; the local map is built from them (0: off).
    // Against a map of one or two scans the ICP snaps each scan onto the last one's sampling
    // pattern: in its first five scans the fusion odometry's heading was 0.4-0.9 deg off on the
    // container (0.15-0.27 deg on the pier) while the VIO's increments were within 0.01-0.05.
    // 10 removes that (container_s6: 0.88 -> 0.01 deg after 10 scans), but the runs' RTE
    // moves with what each VIO gap does later, and over seeds 1-6 it lost more than it gained
    // on the pier (5 of 6 worse, pier_s1 0.385 -> 0.712 %: its gap at 179 s). Off by default
    // (docs/benchmarks.md, "Session 23").
    int vio_startup_scans = 0;
    // Over the first vio_startup_rotation_scans scans of a run the VIO's rotation holds the
    // registration with vio_startup_rotation_weight instead of vio_rotation_weight, or with
    // vio_rotation_weight where that is the larger (never looser; 0 scans: off). The local map
    // then holds only the run's first views, and against it the registration pulls the heading
    // off the VIO's; the pull fades once the map holds other views. On container_s2 the fusion
    // odometry's heading was +0.76 / +1.06 / +1.49 deg off after 23 / 62 / 122 scans (the VIO
    // alone: 0.00 / 0.01 / -0.10) and little more after, and that bent start made Fusion PGO's
    // one false loop (docs/benchmarks.md, "Session 28"). vio_rotation_weight 1e5 on every scan
    // holds the start too, but loses on the 700 m cave, where the tunnel walls give the
    // registration a better heading than the VIO's random walk ("Session 34").
    int vio_startup_rotation_scans = 150;
    double vio_startup_rotation_weight = 1e5;
    // A gyro on the sonar (ScanAiding::gyro_rotation, the rotation its rates integrate to
    // between two scans) replaces the constant-velocity rotation of Eq. (8) in a VIO run's gaps
    // (gyro_in_vio_gaps) and, with gyro_without_vio, on every scan of a run without the VIO
    // ("sonar + gyro": not sonar-only). Eq. (8)'s translation stays. Inside a gap the turn rate
    // changes (a diver's turn slows or starts) while constant velocity carries the old one on,
    // and where the view does not fix the heading ICP keeps the error: container_s6 lost
    // 9-11 deg of heading in one 1.3 s gap (docs/benchmarks.md, "Session 23").
    bool gyro_in_vio_gaps = true;
    bool gyro_without_vio = false;
    // The gyro's rotation on the registration (Eq. 3c of registration.hpp), as the VIO's:
    // its error over a 0.2 s scan interval is ~0.003 deg of noise and bias.
    double gyro_rotation_weight = 3e4;

    // Eq. (10b) of motion_prior.hpp: the VIO's translation scale, learnt from what the
    // registration makes of it. A VIO's scale is off by a few per cent (monocular depth, a
    // stereo baseline's calibration; the simulator's per-run s ~ N(0, 1.2 %)). ICP removes most
    // of it from each scan, but where the view fixes the motion along the path weakly (a tunnel)
    // it stops short and keeps a share: the 700 m cave's fusion odometry kept 0.27 % of the
    // VIO's 1.7-2.2 %, 0.07 % of 0.35-0.41 % and 0.13 % of 0.8-1.0 % (seeds 1-3), and in an
    // out-and-back tunnel no loop can see that. Each registered VIO scan moves the correction c
    // by the share of its predicted step that ICP added or removed along the step, weighted by
    // the step's length over vio_scale_window_m (the correction's memory, metres of travel; 0:
    // off, c = 1); steps shorter than vio_scale_min_step_m teach nothing, and c stays within
    // 1 +- vio_scale_max_error. At 50 m the 700 m cave's odometry came out -0.03 / -0.07 /
    // -0.07 % long instead of +0.28 / -0.08 / -0.13 % (seeds 1-3), and Fusion PGO's ATE over
    // five scenes and seeds 1-3 fell 0.107 -> 0.082 m (mean). Off by default: cave700_s3's mesh
    // got worse (0.088 -> 0.109 m), so did the pier's on 5 of seeds 1-6, and pier_s3 took two
    // false loops (docs/benchmarks.md, "Session 27"). The bench's `vio_scale` ablation runs it.
    double vio_scale_window_m = 0.0;
    double vio_scale_min_step_m = 0.02;
    double vio_scale_max_error = 0.1;

    // Whether a run of this kind turns its unaided scans with the gyro (the two keys above).
    bool UsesGyro() const { return kind == PriorKind::kVio ? gyro_in_vio_gaps : gyro_without_vio; }
};

struct DepthConfig {
    bool enabled = false;
    // Information of the depth residual (Eq. 3; VIO-aided runs, and sonar-only runs with
    // leveling.gain 0), as the weight of this many perfectly-matched points of the ICP normal
    // equations (1 / m^2 each). Strong enough to stop z drift in tunnels, soft enough not to
    // pass the sensor's 2 cm noise into every pose.
    double weight = 20.0;
    // Without sonar registration (use_sonar false) z is pulled towards the depth reading by
    // this share per scan: a low-pass of ~5 scans (1 s) against the sensor's 2 cm noise.
    double prior_only_gain = 0.2;
    // Eq. (3c) (depth_leveling.hpp): sonar-only runs (constant-velocity prior, no gravity)
    // re-level the local world from depth along the path, instead of Eq. (3) and the
    // low-pass. Keys depth.level_gain, depth.level_window_m, ... (one per field).
    DepthLevelingConfig leveling;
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

// A key's value, as the YAML file spells it.
using ConfigValue = std::variant<bool, int, double>;

// Every key LoadOdometryConfig reads ("section.member", and "use_sonar") with this config's
// value, in the order OdometryConfigYaml writes them.
std::vector<std::pair<std::string, ConfigValue>> OdometryConfigEntries(
    const OdometryConfig& config);

// "true" / "false", the integer, or the shortest decimal that reads back to the same double.
std::string ConfigValueText(const ConfigValue& value);

// The config as a YAML file that LoadOdometryConfig reads back to the same values: every key,
// grouped by section, so that a run's settings can be kept beside its results and re-run.
std::string OdometryConfigYaml(const OdometryConfig& config);

}  // namespace sonarmap::frontend
