// What a scan must be before the pipeline takes it: errors that name the scan and say what is
// wrong, so bad data from a driver never reaches the odometry or the volume.
#pragma once

#include <string>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "core/status.hpp"

namespace sonarmap::engine {

// A finite stamp; a range image of the sensor's size with finite, non-negative ranges and/or
// finite points (one intensity per point when intensities are given). Empty (neither) is an
// error. `name` ("scan 12 (t = 3.4 s)") starts every message.
[[nodiscard]] Status ValidateScan(const Scan& scan, const SensorModel& sensor,
                                  const std::string& name);

}  // namespace sonarmap::engine
