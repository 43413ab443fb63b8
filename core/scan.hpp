// One sonar measurement: a range image (structured sensors such as the Sonar 3D-15), and/or a
// point set in the sonar frame (unstructured sensors, point-cloud recordings).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/sensor_model.hpp"

namespace sonarmap {

// A W x H image of ranges in metres, row-major (index = py * width + px); 0 = no return.
struct RangeImage {
    int width = 0;
    int height = 0;
    std::vector<float> range_m;

    RangeImage() = default;
    RangeImage(int w, int h) : width(w), height(h), range_m(static_cast<size_t>(w) * h, 0.0f) {}

    float& at(int px, int py) { return range_m[static_cast<size_t>(py) * width + px]; }
    float at(int px, int py) const { return range_m[static_cast<size_t>(py) * width + px]; }
    bool empty() const { return range_m.empty(); }
    // Pixels holding a return (range > 0).
    int ValidCount() const;
};

// An 8-bit per-pixel image (echo strength on a log scale, or per-pixel labels), row-major.
struct ByteImage {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> data;

    ByteImage() = default;
    ByteImage(int w, int h) : width(w), height(h), data(static_cast<size_t>(w) * h, 0) {}
    std::uint8_t& at(int px, int py) { return data[static_cast<size_t>(py) * width + px]; }
    std::uint8_t at(int px, int py) const { return data[static_cast<size_t>(py) * width + px]; }
};

struct Scan {
    int index = 0;                        // position in its dataset (0-based)
    double stamp_s = 0.0;                 // time of the ping, seconds
    RangeImage range;                     // empty for unstructured sensors
    std::optional<ByteImage> strength;    // echo strength, same size as `range`
    std::vector<Eigen::Vector3f> points;  // p_sonar, for unstructured sensors
    std::vector<float> intensity;         // optional, one per entry of `points`
};

// The returns of a range image as points in the sonar frame (no-return pixels dropped).
// `pixel_index` (optional) receives py * width + px of each point.
std::vector<Eigen::Vector3f> RangeImageToPoints(const RangeImage& image, const SensorModel& model,
                                                std::vector<int>* pixel_index = nullptr);

// Per-pixel labels of simulated scans (labels/NNNNNN.png).
enum class PixelLabel : std::uint8_t {
    kNone = 0,       // no return reported
    kDirect = 1,     // the echo of the surface the beam points at
    kMultipath = 2,  // a ghost: the echo came back over a mirrored path
    kNoise = 3,      // speckle: a spurious return at a random range
};

}  // namespace sonarmap
