// TUM trajectories: one pose a line, "timestamp tx ty tz qx qy qz qw" (quaternion order x y z w
// as stored, Hamilton convention, the rotation of T_a_b), '#' comments and blank lines skipped.
#pragma once

#include <string>

#include "core/status.hpp"
#include "core/trajectory.hpp"

namespace sonarmap::io {

// Reads a TUM file. Every line needs 8 finite numbers; stamps strictly increase; the quaternion
// is normalised, but a norm outside [0.9, 1.1] is an error. Errors name the file and line.
[[nodiscard]] Result<Trajectory> ReadTum(const std::string& path);

// Writes stamps with 9 decimals and positions / quaternions in the shortest form that reads
// back exactly (qw >= 0). Atomic.
[[nodiscard]] Status WriteTum(const std::string& path, const Trajectory& trajectory);

}  // namespace sonarmap::io
