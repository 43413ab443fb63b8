#include "volume/sonar_volume.hpp"

#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <unordered_set>

#include "core/trajectory.hpp"
#include "volume/beam_cone.hpp"
#include "volume/grid_handle.hpp"
#include "volume/integrator.hpp"
#include "volume/multipath_filter.hpp"
#include "volume/prepared_scan.hpp"
#include "volume/shape_prior.hpp"
#include "volume/vdb_io.hpp"

#ifndef SONARMAP_VERSION
#define SONARMAP_VERSION "unknown"
#endif

namespace sonarmap::volume {
namespace {

constexpr size_t kPruneIntervalScans = 100;  // prune(0) walks the whole tree: amortise it

CylinderFitConfig CylinderConfig(const VolumeConfig& config) {
    CylinderFitConfig fit;
    fit.tolerance_m = config.cylinder_tolerance_m;
    fit.min_area_m2 = config.cylinder_min_area_m2;
    fit.min_arc_deg = config.cylinder_min_arc_deg;
    fit.max_rms_m = config.cylinder_max_rms_m;
    return fit;
}

struct StoredScan {
    Eigen::Isometry3d T_submap_sonar;
    std::vector<std::uint16_t> range;  // metres / sensor.range_scale_m, 0 = no return
};

struct Submap {
    Eigen::Isometry3d T_world_submap = Eigen::Isometry3d::Identity();
    std::vector<StoredScan> scans;
};

// World-axis box around the frustum of a sonar at T_world_sonar (to range_max), grown by
// margin_m on every side.
std::pair<Eigen::Vector3d, Eigen::Vector3d> FrustumBox(const SensorModel& sensor,
                                                       const Eigen::Isometry3d& T_world_sonar,
                                                       double margin_m) {
    Eigen::Vector3d lo = T_world_sonar.translation(), hi = lo;
    for (int a = 0; a <= 4; ++a) {
        for (int b = 0; b <= 4; ++b) {
            const Eigen::Vector3d p =
                T_world_sonar * sensor.PixelToPoint(a / 4.0 * (sensor.width - 1),
                                                    b / 4.0 * (sensor.height - 1),
                                                    sensor.range_max_m);
            lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        }
    }
    const Eigen::Vector3d m = Eigen::Vector3d::Constant(margin_m);
    return {lo - m, hi + m};
}

}  // namespace

struct SonarVolume::Impl {
    VolumeConfig config;
    SensorModel sensor;
    BeamCone cone;
    GridsPtr grids;
    RaycastValidator validator;
    PreparedScan prepared;                   // the last scan; kept so its buffers are reused
    std::unique_ptr<tbb::task_arena> arena;  // only when config.num_threads > 0
    std::map<int, Submap> submaps;
    size_t scans = 0;
    size_t suppressed = 0;
    int scans_since_validation_map = 0;
    std::vector<Cylinder> cylinders;  // of the last validation mesh (shape prior)
    // Where the sonar has been, one point per 0.5 m cell (the shape prior's viewpoints).
    std::unordered_set<std::int64_t> visited_cells;
    std::vector<Eigen::Vector3d> visited;

    void Visit(const Eigen::Vector3d& p) {
        const auto cell = [](double v) { return static_cast<std::int64_t>(std::floor(v / 0.5)); };
        const std::int64_t key = ((cell(p.x()) & 0x1fffff) << 42) |
                                 ((cell(p.y()) & 0x1fffff) << 21) | (cell(p.z()) & 0x1fffff);
        if (visited_cells.insert(key).second) visited.push_back(p);
    }
    // The visited points within reach of the validation mesh around `p`.
    std::vector<Eigen::Vector3d> ViewpointsNear(const Eigen::Vector3d& p) const {
        const double reach = 2.0 * sensor.range_max_m + config.validation_margin_m;
        std::vector<Eigen::Vector3d> near;
        for (const Eigen::Vector3d& o : visited) {
            if ((o - p).squaredNorm() <= reach * reach) near.push_back(o);
        }
        return near;
    }

    Impl(const VolumeConfig& c, const SensorModel& s)
        : config(c),
          sensor(s),
          cone(s, c.use_cones, c.cone_span),
          grids(CreateGrids(c.voxel_size_m, static_cast<float>(c.TruncationM()))) {
        if (c.num_threads > 0) arena = std::make_unique<tbb::task_arena>(c.num_threads);
    }

    template <typename F>
    void Run(F&& f) {
        if (arena) {
            arena->execute(f);
        } else {
            f();
        }
    }

    // The echoes of `range_m` at T_world_sonar: validated, prepared, integrated.
    ScanStats IntegrateRanges(std::vector<float> range_m, const Eigen::Isometry3d& T_world_sonar) {
        const auto start = std::chrono::steady_clock::now();
        ScanStats stats;
        for (float r : range_m) (r > 0.0f ? stats.echoes : stats.no_returns)++;
        Run([&] {
            if (config.raycast_validation) {
                stats.suppressed_multipath =
                    validator.Validate(sensor, cone, T_world_sonar, config.noise_band_m, &range_m);
                if (config.validation_cylinders) {
                    stats.suppressed_multipath += RejectEchoesInside(
                        sensor, T_world_sonar, cylinders, config.noise_band_m, &range_m);
                }
            }
            if (config.validation_cylinders) Visit(T_world_sonar.translation());
            PrepareScan(std::move(range_m), sensor, T_world_sonar, config, cone, &prepared);
            const BlockCounts counts = IntegrateScan(prepared, sensor, config, cone, grids.get());
            stats.fine_blocks = counts.fine_blocks;
            stats.coarse_blocks = counts.coarse_blocks;
            stats.voxels_updated = counts.voxels_updated;
            if (config.raycast_validation &&
                ++scans_since_validation_map >= config.validation_interval_scans) {
                scans_since_validation_map = 0;
                MeshOptions options;
                options.min_weight = config.validation_min_weight;
                options.min_log_odds = config.validation_min_log_odds;
                options.region = FrustumBox(sensor, T_world_sonar, config.validation_margin_m);
                TriangleMesh map = ExtractMeshFromGrids(*grids, options);
                if (config.validation_cylinders) {
                    cylinders = MergeCylinders(
                        std::move(cylinders),
                        FitCylinders(map, ViewpointsNear(T_world_sonar.translation()),
                                     sensor.range_max_m, CylinderConfig(config)),
                        config.cylinder_tolerance_m);
                }
                validator.SetMap(map);
            }
        });
        ++scans;
        // Free space far from the sonar settles at the clamp: fold such leaves into tiles.
        if (scans % kPruneIntervalScans == 0) Run([&] { PruneUniformOccupancy(grids.get()); });
        suppressed += static_cast<size_t>(stats.suppressed_multipath);
        stats.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return stats;
    }
};

SonarVolume::SonarVolume(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SonarVolume::SonarVolume(SonarVolume&&) noexcept = default;
SonarVolume& SonarVolume::operator=(SonarVolume&&) noexcept = default;
SonarVolume::~SonarVolume() = default;

Result<SonarVolume> SonarVolume::Create(const VolumeConfig& config, const SensorModel& sensor) {
    std::string why;
    if (!config.IsValid(&why)) return InvalidArgument("volume config: " + why);
    if (!sensor.IsValid(&why)) return InvalidArgument("sensor model: " + why);
    return SonarVolume(std::make_unique<Impl>(config, sensor));
}

namespace {

// OpenVDB indexes voxels with 32-bit integers. A pose whose scan could reach past 2^30 voxels
// from the origin (107 000 km at 0.10 m) is a corrupt pose: without this check its scan
// vanished from the map without a word.
Status CheckReach(const std::string& name, const Eigen::Isometry3d& T_world_sonar,
                  double voxel_size_m, double range_max_m) {
    const double reach_m = voxel_size_m * static_cast<double>(1 << 30) - range_max_m;
    const Eigen::Vector3d& t = T_world_sonar.translation();
    if (t.cwiseAbs().maxCoeff() <= reach_m) return Status::Ok();
    char text[160];
    std::snprintf(text, sizeof(text),
                  ": pose at (%.6g, %.6g, %.6g) m is beyond the volume's reach (%.6g m from the "
                  "origin at %.3g m voxels)",
                  t.x(), t.y(), t.z(), reach_m, voxel_size_m);
    return InvalidArgument(name + text);
}

}  // namespace

// Checks a scan for Integrate() and Store(), opens its submap and keeps it there (with
// config.keep_scans_for_submaps); the ranges the sensor reports, others zeroed.
Result<std::vector<float>> SonarVolume::Admit(const Scan& scan,
                                              const Eigen::Isometry3d& T_world_sonar,
                                              int submap_id) {
    const SensorModel& s = impl_->sensor;
    const std::string name = "scan " + std::to_string(scan.index);
    if (scan.range.empty()) {
        return InvalidArgument(name + ": empty scan (no range image; point scans are not " +
                               "supported by the volume)");
    }
    if (scan.range.width != s.width || scan.range.height != s.height ||
        scan.range.range_m.size() != static_cast<size_t>(s.PixelCount())) {
        return InvalidArgument(name + ": range image is " + std::to_string(scan.range.width) +
                               " x " + std::to_string(scan.range.height) + ", the sensor is " +
                               std::to_string(s.width) + " x " + std::to_string(s.height));
    }
    if (!IsValidPose(T_world_sonar)) {
        return InvalidArgument(name + ": pose is not finite or not a proper rotation");
    }
    SONARMAP_RETURN_IF_ERROR(
        CheckReach(name, T_world_sonar, impl_->config.voxel_size_m, s.range_max_m));
    if (submap_id < 0) return InvalidArgument(name + ": submap id must be >= 0");
    std::vector<float> range = scan.range.range_m;
    for (float& r : range) {
        if (!std::isfinite(r) || r < 0.0f) {
            return InvalidArgument(name + ": range image holds a negative or non-finite range");
        }
        if (r > 0.0f && !s.IsValidRange(r)) r = 0.0f;  // outside what the sensor reports
    }
    auto [it, inserted] = impl_->submaps.try_emplace(submap_id);
    if (inserted) it->second.T_world_submap = T_world_sonar;
    if (impl_->config.keep_scans_for_submaps) {
        StoredScan stored;
        stored.T_submap_sonar = it->second.T_world_submap.inverse() * T_world_sonar;
        stored.range.resize(range.size());
        for (size_t i = 0; i < range.size(); ++i) {
            stored.range[i] = static_cast<std::uint16_t>(
                std::min(65535.0, std::round(range[i] / s.range_scale_m)));
        }
        it->second.scans.push_back(std::move(stored));
    }
    return range;
}

Result<ScanStats> SonarVolume::Integrate(const Scan& scan, const Eigen::Isometry3d& T_world_sonar,
                                         int submap_id) {
    Result<std::vector<float>> range = Admit(scan, T_world_sonar, submap_id);
    if (!range.ok()) return range.status();
    return impl_->IntegrateRanges(std::move(range).value(), T_world_sonar);
}

Status SonarVolume::Store(const Scan& scan, const Eigen::Isometry3d& T_world_sonar, int submap_id) {
    if (!impl_->config.keep_scans_for_submaps) {
        return InvalidArgument("cannot store scan " + std::to_string(scan.index) +
                               " unfused: the volume was created without keeping scans");
    }
    return Admit(scan, T_world_sonar, submap_id).status();
}

TriangleMesh SonarVolume::ExtractMesh(const MeshOptions& options) const {
    TriangleMesh mesh;
    impl_->Run([&] { mesh = ExtractMeshFromGrids(*impl_->grids, options); });
    return mesh;
}

Status SonarVolume::Save(const std::string& path) const {
    VdbMetadata meta;
    meta.sonarmap_version = SONARMAP_VERSION;
    meta.voxel_size_m = impl_->config.voxel_size_m;
    meta.truncation_m = impl_->config.TruncationM();
    meta.sensor = impl_->sensor;
    meta.extra["use_cones"] = impl_->config.use_cones ? "true" : "false";
    meta.extra["scans"] = std::to_string(impl_->scans);
    return WriteVdb(path, *impl_->grids, meta);
}

Result<SonarVolume> SonarVolume::Load(const std::string& path, const VolumeConfig& config) {
    GridsPtr grids = CreateGrids(config.voxel_size_m, static_cast<float>(config.TruncationM()));
    VdbMetadata meta;
    SONARMAP_RETURN_IF_ERROR(ReadVdb(path, grids.get(), &meta));
    VolumeConfig c = config;
    c.voxel_size_m = meta.voxel_size_m;
    c.truncation_voxels = meta.truncation_m / meta.voxel_size_m;
    Result<SonarVolume> volume = Create(c, meta.sensor);
    if (!volume.ok())
        return Status(volume.status().code(), path + ": " + volume.status().message());
    volume->impl_->grids = std::move(grids);
    return volume;
}

std::vector<int> SonarVolume::SubmapIds() const {
    std::vector<int> ids;
    for (const auto& [id, submap] : impl_->submaps) ids.push_back(id);
    return ids;
}

Result<Eigen::Isometry3d> SonarVolume::SubmapPose(int submap_id) const {
    const auto it = impl_->submaps.find(submap_id);
    if (it == impl_->submaps.end()) {
        return NotFound("no submap " + std::to_string(submap_id));
    }
    return it->second.T_world_submap;
}

Status SonarVolume::MoveSubmap(int submap_id, const Eigen::Isometry3d& T_world_submap) {
    const auto it = impl_->submaps.find(submap_id);
    if (it == impl_->submaps.end()) return NotFound("no submap " + std::to_string(submap_id));
    if (!IsValidPose(T_world_submap)) {
        return InvalidArgument("submap " + std::to_string(submap_id) + ": pose is not valid");
    }
    SONARMAP_RETURN_IF_ERROR(CheckReach("submap " + std::to_string(submap_id), T_world_submap,
                                        impl_->config.voxel_size_m, impl_->sensor.range_max_m));
    it->second.T_world_submap = T_world_submap;
    return Status::Ok();
}

Status SonarVolume::RemoveSubmap(int submap_id) {
    if (impl_->submaps.erase(submap_id) == 0) {
        return NotFound("no submap " + std::to_string(submap_id));
    }
    return Status::Ok();
}

Status SonarVolume::Rebuild() {
    if (!impl_->config.keep_scans_for_submaps) {
        return InvalidArgument("cannot rebuild: the volume was created without keeping scans");
    }
    Impl& m = *impl_;
    m.grids = CreateGrids(m.config.voxel_size_m, static_cast<float>(m.config.TruncationM()));
    m.validator.Clear();
    m.scans = 0, m.suppressed = 0, m.scans_since_validation_map = 0;
    m.cylinders.clear(), m.visited.clear(), m.visited_cells.clear();  // the poses have moved
    for (const auto& [id, submap] : m.submaps) {
        for (const StoredScan& stored : submap.scans) {
            std::vector<float> range(stored.range.size());
            for (size_t i = 0; i < range.size(); ++i) {
                range[i] = static_cast<float>(stored.range[i] * m.sensor.range_scale_m);
            }
            (void)m.IntegrateRanges(std::move(range),
                                    submap.T_world_submap * stored.T_submap_sonar);
        }
    }
    return Status::Ok();
}

Status SonarVolume::ReintegrateSubmap(int submap_id, const Eigen::Isometry3d& T_world_submap) {
    SONARMAP_RETURN_IF_ERROR(MoveSubmap(submap_id, T_world_submap));
    return Rebuild();
}

SonarVolume::Voxel SonarVolume::VoxelAt(const Eigen::Vector3d& p_world) const {
    const VoxelValues v = volume::VoxelAt(*impl_->grids, p_world);
    return {v.tsdf_m, v.weight, v.log_odds};
}

VolumeStats SonarVolume::Stats() const {
    VolumeStats s;
    const GridCounts c = CountGrids(*impl_->grids);
    s.scans = impl_->scans;
    s.tsdf_voxels = c.tsdf_voxels;
    s.occupancy_leaves = c.occupancy_leaves;
    s.occupancy_tiles = c.occupancy_tiles;
    s.grid_memory_bytes = c.memory_bytes;
    for (const auto& [id, submap] : impl_->submaps) {
        s.stored_scan_bytes += submap.scans.size() * impl_->sensor.PixelCount() * 2;
    }
    s.suppressed_multipath = impl_->suppressed;
    return s;
}

const VolumeConfig& SonarVolume::config() const { return impl_->config; }
const SensorModel& SonarVolume::sensor() const { return impl_->sensor; }

}  // namespace sonarmap::volume
