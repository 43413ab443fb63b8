#include "engine/mesh_metrics.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <vector>

#include "core/raycaster.hpp"

namespace sonarmap::engine {
namespace {

Result<Raycaster> Build(const TriangleMesh& mesh, const char* what) {
    Raycaster r;
    const Result<std::uint32_t> added = r.AddMesh(mesh);
    if (!added.ok())
        return Status(added.status().code(), std::string(what) + ": " + added.status().message());
    SONARMAP_RETURN_IF_ERROR(r.Commit());
    return r;
}

}  // namespace

Result<MeshEvaluation> EvaluateMesh(const TriangleMesh& mesh, const io::Dataset& dataset,
                                    const Trajectory& T_world_sonar, const MeshEvalOptions& options,
                                    const std::function<void(size_t, size_t)>& progress) {
    if (options.scan_stride < 1 || options.pixel_stride < 1) {
        return InvalidArgument("mesh evaluation: scan_stride and pixel_stride must be >= 1 (got " +
                               std::to_string(options.scan_stride) + " and " +
                               std::to_string(options.pixel_stride) + ")");
    }
    Result<TriangleMesh> truth_mesh = dataset.LoadGroundTruthMesh();
    if (!truth_mesh.ok()) return truth_mesh.status();
    Result<Raycaster> truth = Build(*truth_mesh, "ground-truth mesh");
    if (!truth.ok()) return truth.status();
    MeshEvaluation e;
    e.vertices = mesh.vertices.size();
    if (mesh.empty()) return e;
    Result<Raycaster> map = Build(mesh, "map mesh");
    if (!map.ok()) return map.status();

    // Accuracy over the vertices.
    std::vector<float> d(mesh.vertices.size());
    const float cap = static_cast<float>(options.accuracy_cap_m);
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, d.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                d[i] = std::min(cap, truth->ClosestPoint(mesh.vertices[i], cap).distance_m);
            }
        });
    double sum = 0.0;
    for (float x : d) sum += x;
    e.mean_distance_m = sum / d.size();
    std::sort(d.begin(), d.end());
    e.median_distance_m = d[d.size() / 2];
    e.p95_distance_m = d[std::min(d.size() - 1, d.size() * 95 / 100)];

    // Completeness and ghost survival over the labelled echoes.
    const SensorModel& sensor = dataset.info().sensor;
    std::vector<size_t> scans;
    const size_t scan_count = options.scan_limit > 0
                                  ? std::min(options.scan_limit, dataset.ScanCount())
                                  : dataset.ScanCount();
    for (size_t i = 0; i < scan_count; i += static_cast<size_t>(options.scan_stride)) {
        scans.push_back(i);
    }
    std::atomic<size_t> direct{0}, covered{0}, ghosts{0}, surviving{0};
    std::atomic<bool> failed{false};
    Status error;
    const auto evaluate_scan = [&](size_t k) {
        const size_t i = scans[k];
        const Result<Scan> scan = dataset.LoadScan(i);
        const Result<ByteImage> labels = dataset.LoadLabels(i);
        const auto pose = scan.ok() ? T_world_sonar.Interpolate(scan->stamp_s)
                                    : std::optional<Eigen::Isometry3d>();
        const bool image =
            scan.ok() && scan->range.width == sensor.width && scan->range.height == sensor.height;
        if (!scan.ok() || !labels.ok() || !pose || !image) {
            if (!failed.exchange(true)) {
                error = !scan.ok()     ? scan.status()
                        : !labels.ok() ? labels.status()
                        : !image
                            ? InvalidArgument("scan " + std::to_string(i) +
                                              " has no range image (labels need one)")
                            : OutOfRange("scan " + std::to_string(i) + " is outside the poses");
            }
            return;
        }
        const Eigen::Vector3f origin = pose->translation().cast<float>();
        for (int py = 0; py < sensor.height; py += options.pixel_stride) {
            for (int px = 0; px < sensor.width; px += options.pixel_stride) {
                const auto label = static_cast<PixelLabel>(labels->at(px, py));
                const float r = scan->range.at(px, py);
                const Eigen::Vector3f dir =
                    (pose->linear() * sensor.Direction(px, py)).cast<float>();
                if (label == PixelLabel::kDirect && r > 0.0f) {
                    Ray ray;
                    ray.origin = origin;
                    ray.direction = dir;
                    const RayHit hit = truth->Cast(ray);
                    if (!hit.hit()) continue;
                    ++direct;
                    const Eigen::Vector3f p = origin + hit.range_m * dir;
                    const float radius = static_cast<float>(options.completeness_radius_m);
                    if (map->ClosestPoint(p, radius).found()) ++covered;
                } else if (label == PixelLabel::kMultipath && r > 0.0f) {
                    const Eigen::Vector3f p = origin + r * dir;
                    const float min_truth = static_cast<float>(options.ghost_min_truth_distance_m);
                    if (truth->ClosestPoint(p, min_truth).found()) continue;
                    ++ghosts;
                    if (map->ClosestPoint(p, static_cast<float>(options.ghost_radius_m)).found()) {
                        ++surviving;
                    }
                }
            }
        }
    };
    // In batches, so that progress is reported from the calling thread.
    constexpr size_t kBatch = 64;
    for (size_t begin = 0; begin < scans.size() && !failed; begin += kBatch) {
        const size_t end = std::min(scans.size(), begin + kBatch);
        tbb::parallel_for(begin, end, evaluate_scan);
        if (progress) progress(end, scans.size());
    }
    if (failed) return error;
    e.direct_points = direct;
    e.completeness = direct > 0 ? static_cast<double>(covered) / direct : 0.0;
    e.ghost_points = ghosts;
    e.ghost_survival = ghosts > 0 ? static_cast<double>(surviving) / ghosts : 0.0;
    return e;
}

}  // namespace sonarmap::engine
