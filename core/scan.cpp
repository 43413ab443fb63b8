#include "core/scan.hpp"

#include <cassert>

namespace sonarmap {

int RangeImage::ValidCount() const {
    int count = 0;
    for (float r : range_m) count += r > 0.0f ? 1 : 0;
    return count;
}

std::vector<Eigen::Vector3f> RangeImageToPoints(const RangeImage& image, const SensorModel& model,
                                                std::vector<int>* pixel_index) {
    assert(image.width == model.width && image.height == model.height);
    std::vector<Eigen::Vector3f> points;
    points.reserve(image.range_m.size());
    if (pixel_index != nullptr) pixel_index->clear();
    // Angles depend on the column or row only: compute each once.
    std::vector<double> cos_yaw(image.width), sin_yaw(image.width);
    for (int px = 0; px < image.width; ++px) {
        const double yaw = model.YawRad(px);
        cos_yaw[px] = std::cos(yaw);
        sin_yaw[px] = std::sin(yaw);
    }
    for (int py = 0; py < image.height; ++py) {
        const double pitch = model.PitchRad(py);
        const double cp = std::cos(pitch), sp = std::sin(pitch);
        for (int px = 0; px < image.width; ++px) {
            const float r = image.at(px, py);
            if (!(r > 0.0f)) continue;
            points.emplace_back(static_cast<float>(r * cp * cos_yaw[px]),
                                static_cast<float>(r * cp * sin_yaw[px]),
                                static_cast<float>(-r * sp));
            if (pixel_index != nullptr) pixel_index->push_back(py * image.width + px);
        }
    }
    return points;
}

}  // namespace sonarmap
