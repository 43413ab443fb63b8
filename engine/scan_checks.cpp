#include "engine/scan_checks.hpp"

#include <cmath>

namespace sonarmap::engine {

Status ValidateScan(const Scan& scan, const SensorModel& sensor, const std::string& name) {
    if (!std::isfinite(scan.stamp_s)) return InvalidArgument(name + ": the stamp is not finite");
    if (scan.range.empty() && scan.points.empty()) {
        return InvalidArgument(name + ": empty (neither a range image nor points)");
    }
    if (!scan.range.empty()) {
        const RangeImage& image = scan.range;
        if (image.width != sensor.width || image.height != sensor.height ||
            image.range_m.size() != static_cast<size_t>(sensor.PixelCount())) {
            return InvalidArgument(name + ": range image " + std::to_string(image.width) + " x " +
                                   std::to_string(image.height) + " (" +
                                   std::to_string(image.range_m.size()) +
                                   " values), the sensor is " + std::to_string(sensor.width) +
                                   " x " + std::to_string(sensor.height));
        }
        for (size_t i = 0; i < image.range_m.size(); ++i) {
            if (!(std::isfinite(image.range_m[i]) && image.range_m[i] >= 0.0f)) {
                return InvalidArgument(name + ": pixel (" + std::to_string(i % image.width) + ", " +
                                       std::to_string(i / image.width) +
                                       ") has a range that is negative or not finite");
            }
        }
    }
    for (size_t i = 0; i < scan.points.size(); ++i) {
        if (!scan.points[i].allFinite()) {
            return InvalidArgument(name + ": point " + std::to_string(i) + " is not finite");
        }
    }
    if (!scan.intensity.empty() && scan.intensity.size() != scan.points.size()) {
        return InvalidArgument(name + ": " + std::to_string(scan.intensity.size()) +
                               " intensities for " + std::to_string(scan.points.size()) +
                               " points");
    }
    return Status::Ok();
}

}  // namespace sonarmap::engine
