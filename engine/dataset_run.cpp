#include "engine/dataset_run.hpp"

#include <algorithm>
#include <future>

#include "io/text.hpp"

namespace sonarmap::engine {

PipelineConfig ConfigForDataset(const io::Dataset& dataset, PipelineConfig base) {
    const io::DatasetInfo& info = dataset.info();
    base.sensor = info.sensor;
    if (info.prior_odometry) base.T_sonar_camera = info.prior_odometry->T_sonar_camera;
    if (info.depth) base.z_surface_m = info.depth->z_surface_m;
    return base;
}

namespace {

// Fusion mode with a prior that spans none of the scans would run as sonar-only, every scan a
// fallback, and say so only in a count: refuse it by name. A prior that covers part of the
// dive (the VIO started late, or lost track) runs, and its gaps are counted.
Status CheckPriorCoversScans(const io::Dataset& dataset, const Trajectory& priors) {
    const std::string file = dataset.info().prior_odometry->file;
    const double first_scan_s = dataset.scans().front().stamp_s;
    const double last_scan_s = dataset.scans().back().stamp_s;
    if (priors.size() < 2) {
        return InvalidArgument(dataset.directory() + ": fusion mode (--prior vio): " + file +
                               " holds " + std::to_string(priors.size()) +
                               " pose(s); the VIO prior needs two or more");
    }
    if (priors.EndS() < first_scan_s || priors.StartS() > last_scan_s) {
        return InvalidArgument(dataset.directory() + ": fusion mode (--prior vio): " + file +
                               " spans " + io::FormatStamp(priors.StartS()) + " to " +
                               io::FormatStamp(priors.EndS()) + " s, and no scan (" +
                               io::FormatStamp(first_scan_s) + " to " +
                               io::FormatStamp(last_scan_s) + " s) lies in it");
    }
    return Status::Ok();
}

}  // namespace

Status RunDataset(const io::Dataset& dataset, Pipeline* pipeline, const DatasetProgress& progress,
                  size_t max_scans) {
    const io::DatasetInfo& info = dataset.info();
    const PipelineConfig& config = pipeline->config();
    if (dataset.ScanCount() == 0) return InvalidArgument(dataset.directory() + ": no scans");
    Trajectory priors;
    if (info.prior_odometry) {
        Result<Trajectory> loaded = dataset.LoadPriorOdometry();
        if (!loaded.ok()) return loaded.status();
        priors = std::move(loaded).value();
        if (config.mode == MapMode::kFusion) {
            SONARMAP_RETURN_IF_ERROR(CheckPriorCoversScans(dataset, priors));
        }
    } else if (config.mode == MapMode::kFusion) {
        return InvalidArgument(dataset.directory() +
                               ": fusion mode (--prior vio) needs a prior_odometry entry in "
                               "dataset.yaml, and this dataset has none");
    }
    std::vector<io::DepthSample> depth;
    if (config.depth) {
        if (!info.depth) {
            return InvalidArgument(dataset.directory() +
                                   ": --depth on needs depth.csv, and this dataset has none");
        }
        Result<std::vector<io::DepthSample>> loaded = dataset.LoadDepth();
        if (!loaded.ok()) return loaded.status();
        depth = std::move(loaded).value();
    }

    std::vector<io::GyroSample> gyro;
    if (info.gyro && config.EffectiveOdometry().prior.UsesGyro()) {
        Result<std::vector<io::GyroSample>> loaded = dataset.LoadGyro();
        if (!loaded.ok()) return loaded.status();
        gyro = std::move(loaded).value();
    }

    const size_t n = max_scans > 0 ? std::min(max_scans, dataset.ScanCount()) : dataset.ScanCount();
    // Scan i + 1 is read and decoded on another thread while scan i is pushed (the dataset's
    // readers are const and hold no shared state).
    const auto load = [&dataset](size_t i) {
        return std::async(std::launch::async, [&dataset, i] { return dataset.LoadScan(i); });
    };
    std::future<Result<Scan>> next_scan = load(0);
    size_t next_prior = 0, next_depth = 0, next_gyro = 0;
    for (size_t i = 0; i < n; ++i) {
        const double stamp_s = dataset.scans()[i].stamp_s;
        // Up to and including the first sample at or after the scan.
        while (next_prior < priors.size() &&
               (next_prior == 0 || priors[next_prior - 1].stamp_s < stamp_s)) {
            SONARMAP_RETURN_IF_ERROR(
                pipeline->PushPrior(priors[next_prior].stamp_s, priors[next_prior].pose));
            ++next_prior;
        }
        while (next_depth < depth.size() &&
               (next_depth == 0 || depth[next_depth - 1].stamp_s < stamp_s)) {
            SONARMAP_RETURN_IF_ERROR(
                pipeline->PushDepth(depth[next_depth].stamp_s, depth[next_depth].depth_m));
            ++next_depth;
        }
        while (next_gyro < gyro.size() &&
               (next_gyro == 0 || gyro[next_gyro - 1].stamp_s < stamp_s)) {
            SONARMAP_RETURN_IF_ERROR(
                pipeline->PushGyro(gyro[next_gyro].stamp_s, gyro[next_gyro].rate_rad_s));
            ++next_gyro;
        }
        Result<Scan> scan = next_scan.get();
        if (i + 1 < n) next_scan = load(i + 1);
        if (!scan.ok()) return scan.status();
        const Result<PipelineStep> step = pipeline->PushScan(std::move(scan).value());
        if (!step.ok()) return step.status();
        if (progress) progress(i + 1, n, *step);
    }
    return Status::Ok();
}

}  // namespace sonarmap::engine
