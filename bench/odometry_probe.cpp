// odometry_probe: where sonar-only odometry's drift comes from, on a simulated dive (a
// measurement tool, never a test). Two modes; both feed the odometry's local map
// (frontend/voxel_hash_map.hpp) every scan from the first one on, downsampled as the odometry
// does, and use the sonar-only preprocessing and registration settings (frontend/odometry.cpp;
// --config: an odometry YAML, docs/odometry.md).
//
//   odometry_probe DATASET [--from N] [--to M] [--every K] [--sigma S] [--config FILE.yaml]
//
// Pull: the map is placed at the true poses. Every K-th scan n in N..M-1, before it enters the
// map, is registered from its true pose with the adaptive threshold held at S (m). Printed per
// window of 100 scans and for the whole range: the mean and rms of the registration's error in
// the sonar frame (translation x y z, mm; rotation about x y z, deg).
//
//   odometry_probe DATASET --from N --replay R [--sigma S] [--config FILE.yaml]
//
// Replay: the map is placed at the true poses up to scan N - 1; from scan N on, R scans run as
// the sonar-only odometry does (Eq. 8's prediction from the last two poses, which start at the
// truth; the adaptive threshold from S; each scan enters the map at its estimate). Printed
// every 10 scans: the tilt error (the angle between the true and the estimated up), the
// heading error about the world's vertical and the position error. A view that makes the
// odometry tip over does so here from a clean start, in seconds instead of a whole run.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "frontend/adaptive_threshold.hpp"
#include "frontend/config.hpp"
#include "frontend/motion_prior.hpp"
#include "frontend/odometry.hpp"
#include "frontend/preprocess.hpp"
#include "frontend/registration.hpp"
#include "frontend/voxel_hash_map.hpp"
#include "io/dataset.hpp"

namespace {

using namespace sonarmap;

constexpr double kRadToDeg = 180.0 / M_PI;

int Fail(const Status& status) {
    std::fprintf(stderr, "odometry_probe: %s\n", status.ToString().c_str());
    return 1;
}

// Running sums of a 6-vector: mean and rms per component.
struct Stats {
    Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
    Eigen::Matrix<double, 6, 1> sum_sq = Eigen::Matrix<double, 6, 1>::Zero();
    long count = 0;
    void Add(const Eigen::Matrix<double, 6, 1>& e) {
        sum += e, sum_sq += e.cwiseProduct(e), ++count;
    }
    void Print(const std::string& label) const {
        if (count == 0) return;
        const Eigen::Matrix<double, 6, 1> mean = sum / count;
        const Eigen::Matrix<double, 6, 1> rms = (sum_sq / count).cwiseSqrt();
        std::printf(
            "%-14s n %4ld  mean t %+6.1f %+6.1f %+6.1f mm  r %+6.3f %+6.3f %+6.3f deg"
            "   rms t %5.1f %5.1f %5.1f mm  r %5.3f %5.3f %5.3f deg\n",
            label.c_str(), count, mean[0], mean[1], mean[2], mean[3], mean[4], mean[5], rms[0],
            rms[1], rms[2], rms[3], rms[4], rms[5]);
    }
};

struct Probe {
    const io::Dataset* dataset = nullptr;
    const Trajectory* truth = nullptr;
    frontend::OdometryConfig config;
    frontend::RegistrationConfig registration;  // the sonar-only one
    std::vector<Eigen::Vector3d> directions;

    Result<std::vector<Eigen::Vector3d>> Points(int n, double* stamp_s) const {
        const Result<Scan> scan = dataset->LoadScan(static_cast<size_t>(n));
        if (!scan.ok()) return scan.status();
        *stamp_s = scan->stamp_s;
        return frontend::Preprocess(*scan, dataset->info().sensor, directions, config.preprocess);
    }
    void AddToMap(const std::vector<Eigen::Vector3d>& points, const Eigen::Isometry3d& T,
                  frontend::VoxelHashMap* map) const {
        std::vector<Eigen::Vector3d> map_points =
            frontend::VoxelDownsample(points, 0.5 * config.map.voxel_size_m);
        for (Eigen::Vector3d& p : map_points) p = T * p;
        map->Update(map_points, T.translation());
    }
};

int Pull(const Probe& probe, int from, int to, int every, double sigma_m) {
    frontend::VoxelHashMap map(probe.config.map.voxel_size_m, probe.config.map.max_distance_m,
                               probe.config.map.max_points_per_voxel);
    Stats all, block;
    int block_start = -1;
    to = std::min(to, static_cast<int>(probe.dataset->ScanCount()));
    for (int n = 0; n < to; ++n) {
        double stamp_s = 0.0;
        const Result<std::vector<Eigen::Vector3d>> points = probe.Points(n, &stamp_s);
        if (!points.ok()) return Fail(points.status());
        const std::optional<Eigen::Isometry3d> pose = probe.truth->Interpolate(stamp_s);
        if (!pose) continue;
        if (n >= from && (n - from) % every == 0 && !map.empty()) {
            const frontend::RegistrationResult result = frontend::RegisterScan(
                *points, map, *pose, 3.0 * sigma_m, sigma_m / 3.0, probe.registration);
            const Eigen::Isometry3d error = pose->inverse() * result.T_world_sonar;
            Eigen::Matrix<double, 6, 1> e;
            e.head<3>() = 1000.0 * error.translation();
            const Eigen::AngleAxisd aa(error.linear());
            e.tail<3>() = aa.angle() * kRadToDeg * aa.axis();
            if (block_start < 0) block_start = n;
            if (n - block_start >= 100) {
                block.Print("scans " + std::to_string(block_start) + "-");
                block = Stats();
                block_start = n;
            }
            block.Add(e);
            all.Add(e);
        }
        probe.AddToMap(*points, *pose, &map);
    }
    block.Print("scans " + std::to_string(block_start) + "-");
    all.Print("all");
    return 0;
}

// One replay: `map` holds the truth-placed scans before `from`; `points` and `truth` are the
// scans' points and true poses from `from - 2` on. Returns the tilt error at the end and
// prints the path every 10 scans when `verbose`.
struct ReplayEnd {
    double tilt_deg = 0.0, max_tilt_deg = 0.0, heading_deg = 0.0, position_m = 0.0;
};
ReplayEnd ReplayOnce(const Probe& probe, frontend::VoxelHashMap map,
                     const std::vector<std::vector<Eigen::Vector3d>>& points,
                     const std::vector<Eigen::Isometry3d>& truth, int from, double sigma_m,
                     bool verbose) {
    frontend::AdaptiveThresholdConfig threshold_config = probe.config.threshold;
    threshold_config.initial_threshold_m = sigma_m;
    frontend::AdaptiveThreshold threshold(threshold_config, probe.config.preprocess.range_max_m);
    const frontend::MotionPriorConfig& prior = probe.config.prior;
    Eigen::Isometry3d previous = truth[0], last = truth[1];
    ReplayEnd out;
    for (size_t i = 2; i < points.size(); ++i) {
        const Eigen::Isometry3d T_pred = frontend::ConstantVelocityPrediction(
            previous, last, prior.cv_tilt_rate_damping, prior.cv_roll_rate_damping);
        frontend::RegistrationAiding aiding;
        if (prior.cv_translation_weight > 0.0 || prior.cv_rotation_weight > 0.0) {
            aiding.motion = frontend::MotionPriorObservation{T_pred, prior.cv_translation_weight,
                                                             prior.cv_rotation_weight};
        }
        const frontend::RegistrationResult result =
            frontend::RegisterScan(points[i], map, T_pred, threshold.MaxCorrespondenceM(),
                                   threshold.KernelM(), probe.registration, aiding);
        Eigen::Isometry3d T = T_pred;
        if (result.correspondences >= probe.config.registration.min_correspondences) {
            T = result.T_world_sonar;
            threshold.UpdateModelDeviation(T_pred.inverse() * T);
        }
        // As the odometry does (frontend/odometry.cpp): a rotation again after the steps.
        T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
        probe.AddToMap(points[i], T, &map);
        previous = last, last = T;

        const Eigen::Isometry3d& pose = truth[i];
        const Eigen::Vector3d up_true = pose.linear().transpose().col(2);
        const Eigen::Vector3d up_estimate = T.linear().transpose().col(2);
        out.tilt_deg = std::acos(std::clamp(up_true.dot(up_estimate), -1.0, 1.0)) * kRadToDeg;
        out.max_tilt_deg = std::max(out.max_tilt_deg, out.tilt_deg);
        const Eigen::Matrix3d R_error = T.linear() * pose.linear().transpose();
        out.heading_deg = std::atan2(R_error(1, 0), R_error(0, 0)) * kRadToDeg;
        out.position_m = (T.translation() - pose.translation()).norm();
        if (verbose && (i % 10 == 1 || i + 1 == points.size())) {
            std::printf(
                "scan %5d  tilt %6.2f deg  heading %+7.2f deg  position %.3f m  "
                "sigma %.3f m\n",
                from + static_cast<int>(i) - 2, out.tilt_deg, out.heading_deg, out.position_m,
                threshold.ThresholdM());
        }
    }
    return out;
}

// Replays of `scans` scans starting at from, from + every, ... below `to`.
int Replay(const Probe& probe, int from, int to, int every, int scans, double sigma_m) {
    frontend::VoxelHashMap map(probe.config.map.voxel_size_m, probe.config.map.max_distance_m,
                               probe.config.map.max_points_per_voxel);
    const int count = static_cast<int>(probe.dataset->ScanCount());
    if (std::max(2, from) + scans > count) {
        return Fail(InvalidArgument(
            probe.dataset->directory() + ": a replay of " + std::to_string(scans) +
            " scans from scan " + std::to_string(std::max(2, from)) + " needs " +
            std::to_string(std::max(2, from) + scans) + " scans, not " + std::to_string(count)));
    }
    to = std::min(to, count - scans);
    const bool verbose = from + every >= to;
    std::vector<std::vector<Eigen::Vector3d>> points(static_cast<size_t>(count));
    std::vector<Eigen::Isometry3d> truth(static_cast<size_t>(count));
    for (int n = 0; n < count; ++n) {
        double stamp_s = 0.0;
        Result<std::vector<Eigen::Vector3d>> p = probe.Points(n, &stamp_s);
        if (!p.ok()) return Fail(p.status());
        const std::optional<Eigen::Isometry3d> pose = probe.truth->Interpolate(stamp_s);
        if (!pose) return Fail(InvalidArgument("scan " + std::to_string(n) + ": no truth"));
        points[n] = std::move(*p);
        truth[n] = *pose;
    }
    std::vector<double> tilts, max_tilts;
    int next = std::max(2, from);
    for (int n = 0; n < to; ++n) {
        if (n == next) {
            const std::vector<std::vector<Eigen::Vector3d>> window(points.begin() + n - 2,
                                                                   points.begin() + n + scans);
            const std::vector<Eigen::Isometry3d> poses(truth.begin() + n - 2,
                                                       truth.begin() + n + scans);
            const ReplayEnd end = ReplayOnce(probe, map, window, poses, n, sigma_m, verbose);
            std::printf(
                "replay %5d-%5d  tilt %6.2f deg (max %6.2f)  heading %+7.2f deg  "
                "position %.3f m\n",
                n, n + scans - 1, end.tilt_deg, end.max_tilt_deg, end.heading_deg, end.position_m);
            tilts.push_back(end.tilt_deg);
            max_tilts.push_back(end.max_tilt_deg);
            next += every;
        }
        probe.AddToMap(points[n], truth[n], &map);
    }
    if (tilts.empty()) return 0;
    std::vector<double> sorted = tilts;
    std::sort(sorted.begin(), sorted.end());
    double mean = 0.0, mean_max = 0.0;
    int over2 = 0, over5 = 0;
    for (size_t i = 0; i < tilts.size(); ++i) {
        mean += tilts[i] / tilts.size(), mean_max += max_tilts[i] / tilts.size();
        over2 += tilts[i] > 2.0, over5 += tilts[i] > 5.0;
    }
    std::printf(
        "replays %zu  tilt at the end: median %.2f deg, mean %.2f deg, > 2 deg %d, "
        "> 5 deg %d; largest on the way: mean %.2f deg\n",
        tilts.size(), sorted[sorted.size() / 2], mean, over2, over5, mean_max);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::string dataset_dir, config_path;
    int from = 0, to = 1000000, every = 5, replay = 0;
    double sigma_m = 0.1;
    CLI::App app("Where sonar-only odometry's drift comes from (docs/benchmarks.md, Session 30)");
    app.add_option("dataset", dataset_dir, "Simulated dataset folder")->required();
    app.add_option("--from", from, "First scan probed")->check(CLI::NonNegativeNumber);
    app.add_option("--to", to, "One past the last scan probed")->check(CLI::NonNegativeNumber);
    app.add_option("--every", every, "Probe every K-th scan")->check(CLI::PositiveNumber);
    app.add_option("--sigma", sigma_m, "Adaptive threshold sigma (held, or the replay's start), m")
        ->check(CLI::PositiveNumber);
    app.add_option("--config", config_path, "Odometry config YAML");
    app.add_option("--replay", replay, "Run the odometry from the truth at --from for R scans")
        ->check(CLI::NonNegativeNumber);
    CLI11_PARSE(app, argc, argv);

    const Result<io::Dataset> dataset = io::Dataset::Open(dataset_dir);
    if (!dataset.ok()) return Fail(dataset.status());
    const Result<Trajectory> truth = dataset->LoadGroundTruth();
    if (!truth.ok()) return Fail(truth.status());
    Probe probe;
    probe.dataset = &*dataset;
    probe.truth = &*truth;
    if (!config_path.empty()) {
        Result<frontend::OdometryConfig> loaded = frontend::LoadOdometryConfig(config_path);
        if (!loaded.ok()) return Fail(loaded.status());
        probe.config = *loaded;
    }
    // Sonar-only: the odometry's own settings for a constant-velocity run.
    probe.config.prior.kind = frontend::PriorKind::kConstantVelocity;
    probe.registration = frontend::RegistrationFor(probe.config, true);
    probe.config.preprocess = frontend::PreprocessFor(probe.config);
    probe.directions = frontend::PixelDirections(dataset->info().sensor);
    if (replay > 0) return Replay(probe, from, to, every, replay, sigma_m);
    return Pull(probe, from, to, every, sigma_m);
}
