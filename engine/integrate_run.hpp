// Integration of a dataset's scans into a volume from given poses: the loop shared by
// `sonarmap integrate` (any poses, e.g. ground truth) and `sonarmap map` (optimised poses).
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "core/trajectory.hpp"
#include "io/dataset.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::engine {

struct IntegrationSummary {
    size_t scans = 0;
    size_t echoes = 0;
    size_t pixels = 0;
    size_t fine_blocks = 0;
    size_t coarse_blocks = 0;
    double integrate_s = 0.0;  // inside SonarVolume::Integrate
    double wall_s = 0.0;       // including reading the scans
    std::vector<size_t> suppressed_per_scan;
};

using IntegrationProgress = std::function<void(size_t done, size_t total)>;

// Integrates scans 0 .. n-1 (n = max_scans, or all when 0) at `T_world_sonar` interpolated at
// each stamp; `submap_of_scan` (optional) gives each scan's submap id (0 otherwise). A scan
// outside the poses' span is an OutOfRange naming it and `poses_name`.
[[nodiscard]] Result<IntegrationSummary> IntegrateDataset(
    const io::Dataset& dataset, const Trajectory& T_world_sonar, const std::string& poses_name,
    volume::SonarVolume* volume, size_t max_scans = 0,
    const std::function<int(size_t scan)>& submap_of_scan = {},
    const IntegrationProgress& progress = {});

}  // namespace sonarmap::engine
