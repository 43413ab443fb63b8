// Odometry speed on full 256 x 64 scans: Odometry::Register (preprocess, constant-velocity
// prediction, ICP against the local map, map update) on scans rendered in memory from the
// simulated cave, one process, the default TBB arena. Counters: scans/s and points per scan.
#include <benchmark/benchmark.h>

#include <vector>

#include "core/raycaster.hpp"
#include "frontend/odometry.hpp"
#include "frontend/preprocess.hpp"
#include "sim/materials.hpp"
#include "sim/scene.hpp"
#include "sim/sonar_simulator.hpp"

namespace {

using namespace sonarmap;

// 300 consecutive scans (60 s at 5 Hz) of the cave loop: long enough that most of the timed
// scans are past the start-up transient (the adaptive threshold starts at a 1.5 m gate).
const std::vector<Scan>& Scans() {
    static const std::vector<Scan> scans = [] {
        std::vector<Scan> out;
        sim::SceneOptions options;
        options.duration_s = 62.0;
        const Result<sim::Scene> scene = sim::BuildScene("cave_loop", options);
        if (!scene.ok()) return out;
        Raycaster raycaster;
        std::vector<sim::Material> materials;
        for (const sim::ScenePart& part : scene->parts) {
            if (!raycaster.AddMesh(part.mesh).ok()) return out;
            materials.push_back(sim::GetMaterial(part.material_id));
        }
        if (!raycaster.Commit().ok()) return out;
        const SensorModel sensor = SensorModel::Sonar3D15Navigation();
        const sim::SonarSimulator simulator(sensor, raycaster, materials, sim::SonarSimConfig{});
        for (int i = 0; i < 300; ++i) {
            Scan scan;
            scan.index = i;
            scan.stamp_s = 0.2 * (i + 1);
            const auto pose = scene->T_world_sonar.Interpolate(scan.stamp_s);
            if (!pose) break;
            scan.range = simulator.Render(*pose, static_cast<std::uint64_t>(i)).range;
            out.push_back(std::move(scan));
        }
        return out;
    }();
    return scans;
}

void BM_OdometryRegister(benchmark::State& state) {
    const std::vector<Scan>& scans = Scans();
    if (scans.size() < 10) {
        state.SkipWithError("could not render the scans");
        return;
    }
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const frontend::OdometryConfig config;
    auto odometry = std::make_unique<frontend::Odometry>(config, sensor);
    size_t next = 0;
    double points = 0.0;
    double iterations = 0.0;
    size_t registered = 0;
    for (auto _ : state) {
        if (next == scans.size()) {
            state.PauseTiming();
            odometry = std::make_unique<frontend::Odometry>(config, sensor);
            next = 0;
            state.ResumeTiming();
        }
        const auto step = odometry->Register(scans[next++]);
        if (step.ok() && step->registered) {
            points += step->points;
            iterations += step->iterations;
            ++registered;
        }
    }
    state.counters["scans_per_s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["points_per_scan"] = registered > 0 ? points / registered : 0.0;
    state.counters["icp_iterations"] = registered > 0 ? iterations / registered : 0.0;
}
// Every scan of the sequence once, start-up transient included.
BENCHMARK(BM_OdometryRegister)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(300);

void BM_Preprocess(benchmark::State& state) {
    const std::vector<Scan>& scans = Scans();
    if (scans.empty()) {
        state.SkipWithError("could not render the scans");
        return;
    }
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const frontend::PreprocessConfig config;
    size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(frontend::Preprocess(scans[i++ % scans.size()], sensor, config));
    }
}
BENCHMARK(BM_Preprocess)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
