// Ground-truth motion of a diver or a small ROV through waypoints, sampled as T_world_sonar.
//
// Path. Each leg's waypoints are joined by a centripetal Catmull-Rom spline (alpha = 1/2, no
// cusps or self-loops, passes through every waypoint), sampled every ~5 cm and parametrised by
// arc length s. Legs must join: a leg starts where the previous one ended.
//
// Speed. Every leg starts and ends at rest. Per 1/sample_hz step
//   v <- min(v + a dt, v_cruise(s_route), sqrt(2 a (L - s))),   s <- s + v dt,
// i.e. a trapezoidal profile (accelerate at a, cruise, brake at a into the leg's end), with the
// cruise speed drifting smoothly inside [speed_min, speed_max] along the route:
//   v_cruise = mid + half (0.6 sin(2 pi s / 37 m + p1) + 0.4 sin(2 pi s / 83 m + p2)).
//
// Attitude. FLU body (x forward, y left, z up):
//   R_world_flu = Rz(yaw) Ry(pitch) Rx(roll),
// where with z up a positive rotation about the left axis turns the nose DOWN: pitch > 0 is
// nose down. Yaw follows the horizontal tangent (plus Leg::heading_offset_deg, plus 180 deg on
// a reverse leg), pitch follows the path slope (limited to +-max_pitch_deg), both unwrapped and
// low-passed (first order). During the stop after a leg the vehicle turns on the spot from the
// arriving to the departing heading with a smoothstep 3u^2 - 2u^3 (peak rate 1.5 x mean), the
// stop lengthened if needed so the peak rate stays below max_turn_rate_deg_s. A gentle wobble
// (three sinusoids per axis, 0.05-0.3 Hz, seeded phases) is added to yaw, pitch and roll.
// The sonar sits at the vehicle origin, pitched down by tilt_deg about the body y axis:
//   R_world_sonar = R_world_flu Ry(tilt) diag(1, -1, -1)   (sonar x fwd, y right, z down).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "core/trajectory.hpp"

namespace sonarmap::sim {

// A smooth path through waypoints, then a stop where the vehicle may turn on the spot.
struct Leg {
    std::vector<Eigen::Vector3d> waypoints;  // world frame, at least 2
    double stop_s_after = 0.0;               // dwell at the end (lengthened to fit the turn)
    bool reverse = false;                    // the vehicle backs along the path, facing against it
    double heading_offset_deg = 0.0;  // nose turned left (+) of the travel direction (crabbing)
};

struct MotionOptions {
    double speed_min_mps = 0.2, speed_max_mps = 0.5;  // cruise speed drifts inside this band
    double accel_mps2 = 0.1;
    double tilt_deg = 0.0;  // sonar pitched down from the vehicle's x axis
    // Gentle attitude wobble amplitudes (sum of 3 sinusoids, 0.05-0.3 Hz, seeded phases).
    double wobble_yaw_deg = 3.0, wobble_pitch_deg = 2.0, wobble_roll_deg = 3.0;
    double sample_hz = 100.0;
    double max_pitch_deg = 30.0;         // heading pitch follows the path slope, limited
    double max_turn_rate_deg_s = 20.0;   // peak yaw rate of a turn on the spot
    double yaw_time_constant_s = 0.3;    // low-pass of the path heading
    double pitch_time_constant_s = 1.5;  // low-pass of the path pitch

    [[nodiscard]] bool IsValid(std::string* why) const;
};

// Samples T_world_sonar from t = 0 at sample_hz. duration_s_limit > 0 ends the trajectory at
// that time (or earlier, if the route ends first). Same legs, options and seed -> same poses.
[[nodiscard]] Result<Trajectory> GenerateMotion(const std::vector<Leg>& legs,
                                                const MotionOptions& options, std::uint64_t seed,
                                                double duration_s_limit = 0.0);

// The Catmull-Rom path through `waypoints` (consecutive duplicates dropped), one point every
// <= step_m.
std::vector<Eigen::Vector3d> SmoothPath(const std::vector<Eigen::Vector3d>& waypoints,
                                        double step_m = 0.05);
// Length of a polyline, m.
double PolylineLengthM(const std::vector<Eigen::Vector3d>& points);
// Total length of the smoothed legs, m: what GenerateMotion will travel.
double LegsLengthM(const std::vector<Leg>& legs);
// The first `length_m` of a polyline (the last point interpolated).
std::vector<Eigen::Vector3d> TruncatePolyline(const std::vector<Eigen::Vector3d>& points,
                                              double length_m);

// R_world_sonar from the FLU attitude (pitch > 0 nose down) and the mount tilt, radians.
Eigen::Matrix3d RotationWorldSonar(double yaw, double pitch, double roll, double tilt);

}  // namespace sonarmap::sim
