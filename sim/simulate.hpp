// `sonarmap simulate`: a scene, its ground-truth motion, the sonar, the VIO prior and the depth
// sensor, written as a dataset folder (docs/dataset.md).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/sensor_model.hpp"
#include "core/status.hpp"
#include "sim/navigation_sim.hpp"
#include "sim/scene.hpp"
#include "sim/sonar_simulator.hpp"

namespace sonarmap::sim {

struct SimulateOptions {
    std::string scene = "cave_loop";
    std::uint64_t seed = 1;
    double duration_s = 0.0;  // > 0: stop after this many seconds of the route
    double length_m = 0.0;    // > 0: total route length (scene default otherwise)
    SensorModel sensor;
    SonarSimConfig sonar;
    VioSimConfig vio;
    DepthSimConfig depth;
    GyroSimConfig gyro;
    double stamp_jitter_s = 0.001;  // sonar ping time jitter (sigma)
};

struct SimulateSummary {
    std::string scene;
    std::uint64_t seed = 0;
    size_t scans = 0;
    double duration_s = 0.0;  // simulated time
    double route_length_m = 0.0;
    size_t triangles = 0;
    LabelCounts labels;  // over all scans
    int vio_failures = 0;
    size_t prior_samples = 0;
    size_t depth_samples = 0;
    size_t gyro_samples = 0;
    double wall_s = 0.0;  // rendering and writing
    double scans_per_s = 0.0;
    std::uintmax_t bytes_written = 0;

    double Fraction(std::uint64_t count) const {
        return labels.total() > 0 ? static_cast<double>(count) / labels.total() : 0.0;
    }
};

// Called after each scan is written: (scans done, scans in all).
using ProgressCallback = std::function<void(size_t done, size_t total)>;

[[nodiscard]] Result<SimulateSummary> Simulate(const SimulateOptions& options,
                                               const std::string& out_dir,
                                               const ProgressCallback& progress = {});

}  // namespace sonarmap::sim
