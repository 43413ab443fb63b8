// Integration rate of the sonar volume against thin-ray baselines and OctoMap, on the first
// scans of a dataset with its ground-truth poses (default out/demo, the seed-1 cave loop):
//   build/release/bin/volume_bench [--benchmark_filter=...]
//   SONARMAP_BENCH_DATASET=out/cavern SONARMAP_BENCH_SCANS=200 build/release/bin/volume_bench
// Each iteration maps all loaded scans into a fresh map (0.10 m voxels, 2 TBB threads).
//   BM_Volume/cones_coarse_validated  the default: beam cones, coarse free-space carving,
//                                     occupancy gating, raycast validation
//   BM_Volume/cones_coarse            the same without raycast validation
//   BM_Volume/thin_band               thin rays, TSDF band only (the VDBFusion default)
//   BM_Volume/thin_carve_fine         thin rays, voxel-level carving from the sensor
//                                     (VDBFusion with space carving)
//   BM_OctoMap                        octomap::OcTree::insertPointCloud with the same echoes,
//                                     origin, 15 m max range and 0.10 m resolution
// Counters: scans/s and beams/s (pixels, returns or not, per wall-clock second); the CPU column
// is the process's CPU time (all threads), less sensitive than wall time to a shared machine.
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "io/dataset.hpp"
#include "volume/sonar_volume.hpp"

#ifdef SONARMAP_HAVE_OCTOMAP
#include <octomap/octomap.h>
#endif

namespace {

using namespace sonarmap;

struct Data {
    SensorModel sensor;
    std::vector<Scan> scans;
    std::vector<Eigen::Isometry3d> poses;
    bool ok = false;
};

const Data& LoadData() {
    static const Data data = [] {
        Data d;
        const char* dir = std::getenv("SONARMAP_BENCH_DATASET");
        const char* count = std::getenv("SONARMAP_BENCH_SCANS");
        const std::string path = dir ? dir : SONARMAP_SOURCE_DIR "/out/demo";
        const size_t n = count ? std::strtoul(count, nullptr, 10) : 200;
        const Result<io::Dataset> dataset = io::Dataset::Open(path);
        if (!dataset.ok()) {
            std::fprintf(stderr, "volume_bench: %s\n", dataset.status().ToString().c_str());
            return d;
        }
        const Result<Trajectory> truth = dataset->LoadGroundTruth();
        if (!truth.ok()) return d;
        d.sensor = dataset->info().sensor;
        for (size_t i = 0; i < std::min(n, dataset->ScanCount()); ++i) {
            Result<Scan> scan = dataset->LoadScan(i);
            const auto pose = scan.ok() ? truth->Interpolate(scan->stamp_s) : std::nullopt;
            if (!pose) continue;
            d.scans.push_back(std::move(scan).value());
            d.poses.push_back(*pose);
        }
        d.ok = !d.scans.empty();
        return d;
    }();
    return data;
}

void SetRates(benchmark::State& state, const Data& d) {
    const double scans = static_cast<double>(d.scans.size() * state.iterations());
    state.counters["scans/s"] = benchmark::Counter(scans, benchmark::Counter::kIsRate);
    state.counters["beams/s"] =
        benchmark::Counter(scans * d.sensor.PixelCount(), benchmark::Counter::kIsRate);
}

void BM_Volume(benchmark::State& state, volume::VolumeConfig config) {
    const Data& d = LoadData();
    if (!d.ok) return state.SkipWithError("no dataset (set SONARMAP_BENCH_DATASET)");
    config.num_threads = 2;
    config.keep_scans_for_submaps = false;
    size_t voxels = 0, memory = 0;
    for (auto _ : state) {
        Result<volume::SonarVolume> v = volume::SonarVolume::Create(config, d.sensor);
        for (size_t i = 0; i < d.scans.size(); ++i) {
            benchmark::DoNotOptimize(v->Integrate(d.scans[i], d.poses[i]).ok());
        }
        const volume::VolumeStats s = v->Stats();
        voxels = s.tsdf_voxels, memory = s.grid_memory_bytes;
    }
    SetRates(state, d);
    state.counters["tsdf_voxels"] = static_cast<double>(voxels);
    state.counters["grid_MB"] = memory / 1e6;
}

volume::VolumeConfig Config(bool cones, volume::CarveMode carve, bool validate, bool gating) {
    volume::VolumeConfig c;
    c.use_cones = cones;
    c.carve = carve;
    c.raycast_validation = validate;
    c.volumetric_multipath = gating;
    return c;
}

BENCHMARK_CAPTURE(BM_Volume, cones_coarse_validated,
                  Config(true, volume::CarveMode::kCoarse, true, true))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
// The default without Eq. 2c (silence at a surface scaled by incidence): its cost.
volume::VolumeConfig NoSilenceIncidence() {
    volume::VolumeConfig c = Config(true, volume::CarveMode::kCoarse, true, true);
    c.silence_incidence = false;
    return c;
}
BENCHMARK_CAPTURE(BM_Volume, cones_coarse_validated_no_eq2c, NoSilenceIncidence())
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
// The default without Eq. 2d (echoes farther along a surface spare its band): its cost.
volume::VolumeConfig NoSpareSurfaceBand() {
    volume::VolumeConfig c = Config(true, volume::CarveMode::kCoarse, true, true);
    c.spare_surface_band = false;
    return c;
}
BENCHMARK_CAPTURE(BM_Volume, cones_coarse_validated_no_eq2d, NoSpareSurfaceBand())
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Volume, cones_coarse, Config(true, volume::CarveMode::kCoarse, false, true))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Volume, thin_band, Config(false, volume::CarveMode::kNone, false, false))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Volume, thin_carve_fine, Config(false, volume::CarveMode::kFine, false, false))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

#ifdef SONARMAP_HAVE_OCTOMAP
void BM_OctoMap(benchmark::State& state) {
    const Data& d = LoadData();
    if (!d.ok) return state.SkipWithError("no dataset (set SONARMAP_BENCH_DATASET)");
    // The same echoes in the world frame, prepared outside the timed loop.
    std::vector<octomap::Pointcloud> clouds(d.scans.size());
    for (size_t i = 0; i < d.scans.size(); ++i) {
        for (const Eigen::Vector3f& p : RangeImageToPoints(d.scans[i].range, d.sensor)) {
            const Eigen::Vector3d w = d.poses[i] * p.cast<double>();
            clouds[i].push_back(static_cast<float>(w.x()), static_cast<float>(w.y()),
                                static_cast<float>(w.z()));
        }
    }
    tbb::task_arena arena(2);  // OctoMap is serial (no OpenMP in the Debian build's insert)
    size_t nodes = 0, memory = 0;
    for (auto _ : state) {
        octomap::OcTree tree(0.10);
        for (size_t i = 0; i < d.scans.size(); ++i) {
            const Eigen::Vector3d o = d.poses[i].translation();
            tree.insertPointCloud(clouds[i], octomap::point3d(o.x(), o.y(), o.z()),
                                  d.sensor.range_max_m);
        }
        nodes = tree.size(), memory = tree.memoryUsage();
    }
    SetRates(state, d);
    state.counters["nodes"] = static_cast<double>(nodes);
    state.counters["tree_MB"] = memory / 1e6;
}
BENCHMARK(BM_OctoMap)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
#endif

}  // namespace

BENCHMARK_MAIN();
