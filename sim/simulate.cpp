#include "sim/simulate.hpp"

#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <sstream>

#include "core/raycaster.hpp"
#include "io/dataset.hpp"
#include "sim/random.hpp"

namespace sonarmap::sim {
namespace {

enum StreamPurpose : std::uint64_t { kScanNoise = 201, kStampJitter = 202 };

std::uintmax_t FolderBytes(const std::string& dir) {
    std::uintmax_t bytes = 0;
    std::error_code ec;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(dir, ec)) {
        if (entry.is_regular_file(ec)) bytes += entry.file_size(ec);
    }
    return bytes;
}

// Scan stamps at the sensor rate with a small jitter, strictly increasing.
std::vector<double> ScanStamps(const Trajectory& truth, const SimulateOptions& options) {
    std::vector<double> stamps;
    Rng rng(StreamKey(options.seed, kStampJitter));
    const double period = 1.0 / options.sensor.rate_hz;
    const double jitter = std::min(options.stamp_jitter_s, 0.2 * period);
    for (double t = truth.StartS() + period;; t += period) {
        const double stamp = t + jitter * std::clamp(rng.Gaussian(), -3.0, 3.0);
        if (stamp > truth.EndS()) break;
        stamps.push_back(stamp);
    }
    return stamps;
}

}  // namespace

Result<SimulateSummary> Simulate(const SimulateOptions& options, const std::string& out_dir,
                                 const ProgressCallback& progress) {
    std::string why;
    if (!options.sensor.IsValid(&why)) return InvalidArgument("sensor model: " + why);
    if (options.duration_s < 0.0) return InvalidArgument("duration must not be negative");
    if (options.length_m < 0.0) return InvalidArgument("length must not be negative");
    const auto start = std::chrono::steady_clock::now();

    SceneOptions scene_options;
    scene_options.seed = options.seed;
    scene_options.duration_s = options.duration_s;
    scene_options.length_m = options.length_m;
    Result<Scene> scene = BuildScene(options.scene, scene_options);
    if (!scene.ok()) return scene.status();

    Raycaster raycaster;
    std::vector<Material> materials;
    for (const ScenePart& part : scene->parts) {
        Result<std::uint32_t> id = raycaster.AddMesh(part.mesh);
        if (!id.ok()) return Status(id.status().code(), part.name + ": " + id.status().message());
        materials.push_back(GetMaterial(part.material_id));
    }
    SONARMAP_RETURN_IF_ERROR(raycaster.Commit());
    const SonarSimulator sonar(options.sensor, raycaster, materials, options.sonar);

    const Trajectory& truth = scene->T_world_sonar;
    const std::vector<double> stamps = ScanStamps(truth, options);
    if (stamps.empty()) return InvalidArgument("the route is shorter than one scan period");

    Result<io::DatasetWriter> writer = io::DatasetWriter::Create(out_dir, options.sensor);
    if (!writer.ok()) return writer.status();

    // Render in parallel, write in order: a pipeline of a few scans in flight.
    struct Work {
        size_t index = 0;
        Eigen::Isometry3d T_world_sonar;
        SonarFrame frame;
    };
    SimulateSummary summary;
    Trajectory T_world_sonar_at_scans;
    Status failure;
    size_t next = 0;
    tbb::parallel_pipeline(
        4, tbb::make_filter<void, Work*>(tbb::filter_mode::serial_in_order,
                                         [&](tbb::flow_control& fc) -> Work* {
                                             if (next >= stamps.size() || !failure.ok()) {
                                                 fc.stop();
                                                 return nullptr;
                                             }
                                             auto* work = new Work;
                                             work->index = next++;
                                             work->T_world_sonar =
                                                 *truth.Interpolate(stamps[work->index]);
                                             return work;
                                         }) &
               tbb::make_filter<Work*, Work*>(
                   tbb::filter_mode::parallel,
                   [&](Work* work) {
                       work->frame = sonar.Render(work->T_world_sonar,
                                                  StreamKey(options.seed, kScanNoise, work->index));
                       return work;
                   }) &
               tbb::make_filter<Work*, void>(tbb::filter_mode::serial_in_order, [&](Work* work) {
                   std::unique_ptr<Work> owned(work);
                   if (!failure.ok()) return;
                   Scan scan;
                   scan.index = static_cast<int>(work->index);
                   scan.stamp_s = stamps[work->index];
                   scan.range = std::move(work->frame.range);
                   Status status = writer->AddScan(scan, &work->frame.labels);
                   if (status.ok()) {
                       status = T_world_sonar_at_scans.Append(scan.stamp_s, work->T_world_sonar);
                   }
                   if (!status.ok()) {
                       failure = status;
                       return;
                   }
                   summary.labels += work->frame.counts;
                   if (progress) progress(work->index + 1, stamps.size());
               }));
    SONARMAP_RETURN_IF_ERROR(failure);

    Result<VioSimResult> vio = SimulateVio(truth, DefaultSonarCamera(), options.vio, options.seed);
    if (!vio.ok()) return vio.status();
    const std::vector<io::DepthSample> depth =
        SimulateDepth(truth, scene->water_surface_z_m, options.depth, options.seed);
    const std::vector<io::GyroSample> gyro = SimulateGyro(truth, options.gyro, options.seed);

    writer->SetGroundTruth(T_world_sonar_at_scans);
    writer->SetGroundTruthMesh(scene->MergedMesh());
    writer->SetPriorOdometry(vio->T_odom_camera, DefaultSonarCamera());
    writer->SetDepth(depth, scene->water_surface_z_m);
    writer->SetGyro(gyro, Eigen::Isometry3d::Identity());
    writer->SetMetadata("generator", "sonarmap simulate");
    writer->SetMetadata("scene", scene->name);
    writer->SetMetadata("seed", std::to_string(options.seed));
    writer->SetMetadata("description", scene->description);
    writer->SetMetadata("vio_failures", std::to_string(vio->failures));
    std::ostringstream length;
    length.precision(6);
    length << scene->route_length_m;
    writer->SetMetadata("route_length_m", length.str());
    SONARMAP_RETURN_IF_ERROR(writer->Finish());

    summary.scene = scene->name;
    summary.seed = options.seed;
    summary.scans = stamps.size();
    summary.duration_s = truth.EndS() - truth.StartS();
    summary.route_length_m = scene->route_length_m;
    summary.triangles = raycaster.TriangleCount();
    summary.vio_failures = vio->failures;
    summary.prior_samples = vio->T_odom_camera.size();
    summary.depth_samples = depth.size();
    summary.gyro_samples = gyro.size();
    summary.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary.scans_per_s = summary.wall_s > 0.0 ? summary.scans / summary.wall_s : 0.0;
    summary.bytes_written = FolderBytes(out_dir);
    return summary;
}

}  // namespace sonarmap::sim
