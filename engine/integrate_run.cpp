#include "engine/integrate_run.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace sonarmap::engine {

Result<IntegrationSummary> IntegrateDataset(const io::Dataset& dataset,
                                            const Trajectory& T_world_sonar,
                                            const std::string& poses_name,
                                            volume::SonarVolume* volume, size_t max_scans,
                                            const std::function<int(size_t scan)>& submap_of_scan,
                                            const IntegrationProgress& progress) {
    if (T_world_sonar.empty()) return InvalidArgument(poses_name + ": no poses");
    IntegrationSummary summary;
    const size_t n = max_scans > 0 ? std::min(max_scans, dataset.ScanCount()) : dataset.ScanCount();
    const auto start = std::chrono::steady_clock::now();
    for (size_t i = 0; i < n; ++i) {
        Result<Scan> scan = dataset.LoadScan(i);
        if (!scan.ok()) return scan.status();
        const auto pose = T_world_sonar.Interpolate(scan->stamp_s);
        if (!pose) {
            char span[160];
            std::snprintf(span, sizeof(span),
                          " (t = %.3f s) is outside the pose span [%.3f, %.3f] s", scan->stamp_s,
                          T_world_sonar.StartS(), T_world_sonar.EndS());
            return OutOfRange("scan " + std::to_string(i) + span + " of " + poses_name);
        }
        const int submap = submap_of_scan ? submap_of_scan(i) : 0;
        const Result<volume::ScanStats> stats = volume->Integrate(*scan, *pose, submap);
        if (!stats.ok()) {  // say where the pose came from: a bad pose is the file's
            return Status(
                stats.status().code(),
                stats.status().message() + " (the pose interpolated from " + poses_name + ")");
        }
        summary.integrate_s += stats->seconds;
        summary.fine_blocks += stats->fine_blocks;
        summary.coarse_blocks += stats->coarse_blocks;
        summary.echoes += static_cast<size_t>(stats->echoes);
        summary.pixels += static_cast<size_t>(stats->echoes + stats->no_returns);
        summary.suppressed_per_scan.push_back(stats->suppressed_multipath);
        ++summary.scans;
        if (progress) progress(i + 1, n);
    }
    summary.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
}

}  // namespace sonarmap::engine
