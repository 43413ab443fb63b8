// Rays per second of core::Raycaster on the simulated cave, with sonar-like ray bundles:
//   build/release/bin/raycaster_bench [--benchmark_filter=...]
// BM_CastSonarPing: one ping's 256 x 64 beam axes from a pose in the tunnel (coherent).
// BM_CastRandom: rays in random directions from the same poses (incoherent).
// BM_SimulatePing: a whole simulated ping (3 x 5 sub-rays a beam, echoes, multipath).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>

#include "core/raycaster.hpp"
#include "core/sensor_model.hpp"
#include "sim/materials.hpp"
#include "sim/random.hpp"
#include "sim/scene.hpp"
#include "sim/sonar_simulator.hpp"

namespace {

using namespace sonarmap;

struct CaveFixture {
    sim::Scene scene;
    Raycaster raycaster;
    std::vector<sim::Material> materials;

    CaveFixture() {
        sim::SceneOptions options;
        options.seed = 1;
        Result<sim::Scene> built = sim::BuildScene("cave_loop", options);
        if (!built.ok()) {
            std::fprintf(stderr, "%s\n", built.status().ToString().c_str());
            std::exit(1);
        }
        scene = std::move(built).value();
        for (const sim::ScenePart& part : scene.parts) {
            if (!raycaster.AddMesh(part.mesh).ok()) std::exit(1);
            materials.push_back(sim::GetMaterial(part.material_id));
        }
        if (!raycaster.Commit().ok()) std::exit(1);
    }
    // Poses spread over the route.
    Eigen::Isometry3d Pose(size_t i) const {
        const auto& poses = scene.T_world_sonar.poses();
        return poses[(i * 997) % poses.size()].pose;
    }
};

CaveFixture& Cave() {
    static CaveFixture fixture;
    return fixture;
}

void BM_CastSonarPing(benchmark::State& state) {
    CaveFixture& cave = Cave();
    const SensorModel sensor;
    std::vector<Ray> rays(sensor.PixelCount());
    std::vector<RayHit> hits(rays.size());
    size_t pose_index = 0;
    for (auto _ : state) {
        const Eigen::Isometry3d T = cave.Pose(pose_index++);
        for (int py = 0; py < sensor.height; ++py) {
            for (int px = 0; px < sensor.width; ++px) {
                Ray& ray = rays[py * sensor.width + px];
                ray.origin = T.translation().cast<float>();
                ray.direction = (T.linear() * sensor.Direction(px, py)).cast<float>();
                ray.t_far_m = 15.0f;
            }
        }
        cave.raycaster.CastBatch(rays.data(), rays.size(), hits.data());
        benchmark::DoNotOptimize(hits.data());
    }
    state.counters["rays_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations() * rays.size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CastSonarPing)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CastRandom(benchmark::State& state) {
    CaveFixture& cave = Cave();
    constexpr size_t kRays = 16384;
    std::vector<Ray> rays(kRays);
    std::vector<RayHit> hits(kRays);
    sim::Rng rng(42);
    size_t pose_index = 0;
    for (auto _ : state) {
        const Eigen::Isometry3d T = cave.Pose(pose_index++);
        for (Ray& ray : rays) {
            ray.origin = T.translation().cast<float>();
            ray.direction =
                Eigen::Vector3f(rng.Gaussian(), rng.Gaussian(), rng.Gaussian()).normalized();
            ray.t_far_m = 15.0f;
        }
        cave.raycaster.CastBatch(rays.data(), rays.size(), hits.data());
        benchmark::DoNotOptimize(hits.data());
    }
    state.counters["rays_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations() * kRays), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CastRandom)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SimulatePing(benchmark::State& state) {
    CaveFixture& cave = Cave();
    const SensorModel sensor;
    const sim::SonarSimulator simulator(sensor, cave.raycaster, cave.materials, {});
    size_t pose_index = 0;
    for (auto _ : state) {
        sim::SonarFrame frame = simulator.Render(cave.Pose(pose_index), pose_index);
        ++pose_index;
        benchmark::DoNotOptimize(frame.range.range_m.data());
    }
    state.counters["pings_per_s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatePing)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
