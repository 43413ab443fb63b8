// Integration shortcuts (volume/block_classifier.hpp: balls behind every echo, voxels at the free
// clamp) change the work, not the map; the tile summaries' constant-time index gives what a loop
// over the tiles gives.
#include "volume/integrator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "synthetic_scans.hpp"
#include "volume/grids.hpp"
#include "volume/prepared_scan.hpp"

namespace sonarmap::volume {
namespace {

using testing::LookAt;

// A wall with a sphere in front of it, seen from a few poses whose fields of view reach past the
// wall's edges (silent pixels), so that the scans hold free space, shadows behind the sphere and
// silence next to echoes.
std::vector<std::pair<Scan, Eigen::Isometry3d>> Scene(const SensorModel& sensor) {
    TriangleMesh mesh = testing::WallMesh(7.0, 2.0);
    const TriangleMesh sphere = testing::SphereMesh({4.0, 0.3, 0.0}, 0.6);
    const int offset = static_cast<int>(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), sphere.vertices.begin(), sphere.vertices.end());
    for (const Eigen::Vector3i& t : sphere.triangles) {
        mesh.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
    }
    const Raycaster truth = testing::MakeRaycaster(mesh);
    std::vector<std::pair<Scan, Eigen::Isometry3d>> scans;
    int index = 0;
    // Repeated poses drive the free space to the clamp, where the clamp shortcut applies.
    for (int round = 0; round < 4; ++round) {
        for (double y : {-0.8, 0.0, 0.8}) {
            const Eigen::Isometry3d T = LookAt({0.0, y, 0.2 * round - 0.3}, {7.0, 0.0, 0.0});
            scans.emplace_back(testing::RenderFootprintScan(truth, sensor, T, index++), T);
        }
    }
    return scans;
}

Grids IntegrateAll(const VolumeConfig& config, const SensorModel& sensor,
                   const std::vector<std::pair<Scan, Eigen::Isometry3d>>& scans,
                   const Shortcuts& shortcuts) {
    InitializeOpenVdb();
    Grids grids = Grids::Create(config.voxel_size_m, static_cast<float>(config.TruncationM()));
    const BeamCone cone(sensor, config.use_cones, config.cone_span);
    PreparedScan prepared;
    for (const auto& [scan, T] : scans) {
        PrepareScan(scan.range.range_m, sensor, T, config, cone, &prepared);
        (void)IntegrateScan(prepared, sensor, config, cone, &grids, shortcuts);
    }
    return grids;
}

// Voxels (value or active state) where two grids disagree, over the union of their active voxels.
size_t Differences(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
    size_t differ = 0;
    auto acc_a = a.getConstAccessor();
    auto acc_b = b.getConstAccessor();
    const auto compare = [&](const openvdb::FloatGrid& grid) {
        for (auto it = grid.cbeginValueOn(); it; ++it) {
            openvdb::CoordBBox box;
            it.getBoundingBox(box);
            for (auto ijk = box.begin(); ijk; ++ijk) {
                if (acc_a.getValue(*ijk) != acc_b.getValue(*ijk) ||
                    acc_a.isValueOn(*ijk) != acc_b.isValueOn(*ijk)) {
                    ++differ;
                }
            }
        }
    };
    compare(a);
    compare(b);
    return differ;
}

TEST(IntegrateScan, ShortcutsLeaveTheGridsUnchanged) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const auto scans = Scene(sensor);
    const VolumeConfig config;
    Shortcuts none;
    none.behind_balls = false;
    none.skip_clamped_free = false;
    const Grids reference = IntegrateAll(config, sensor, scans, none);
    ASSERT_GT(reference.weight->activeVoxelCount(), 1000u);
    // Free space reached the clamp somewhere (else the clamp shortcut is not exercised).
    float l_min = 0.0f;
    for (auto it = reference.occupancy->cbeginValueOn(); it; ++it) l_min = std::min(l_min, *it);
    EXPECT_EQ(l_min, static_cast<float>(config.log_odds_min));

    Shortcuts clamp_only = none;
    clamp_only.skip_clamped_free = true;
    Shortcuts behind_only = none;
    behind_only.behind_balls = true;
    for (const Shortcuts& s : {clamp_only, behind_only, Shortcuts{}}) {
        const Grids g = IntegrateAll(config, sensor, scans, s);
        EXPECT_EQ(Differences(*reference.tsdf, *g.tsdf), 0u);
        EXPECT_EQ(Differences(*reference.weight, *g.weight), 0u);
        EXPECT_EQ(Differences(*reference.occupancy, *g.occupancy), 0u);
    }
}

TEST(PreparedScan, SummaryIndexMatchesALoopOverTheTiles) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> range(0.5f, 14.0f);
    std::uniform_int_distribution<int> kind(0, 9);
    std::vector<float> r(static_cast<size_t>(sensor.PixelCount()));
    for (float& v : r) {
        const int k = kind(rng);
        v = k < 2 ? 0.0f : (k == 2 ? -range(rng) : range(rng));  // silent, ghost, echo
    }
    const VolumeConfig config;
    const BeamCone cone(sensor, true, config.cone_span);
    PreparedScan s;
    PrepareScan(r, sensor, Eigen::Isometry3d::Identity(), config, cone, &s);
    std::uniform_int_distribution<int> px(0, sensor.width - 1), py(0, sensor.height - 1);
    for (int trial = 0; trial < 500; ++trial) {
        int x0 = px(rng), x1 = px(rng), y0 = py(rng), y1 = py(rng);
        if (x0 > x1) std::swap(x0, x1);
        if (y0 > y1) std::swap(y0, y1);
        PreparedScan::Tile want;
        want.ghost_min_m = 1e30f, want.min_range_m = 1e30f;
        for (int ty = y0 / PreparedScan::kTile; ty <= y1 / PreparedScan::kTile; ++ty) {
            for (int tx = x0 / PreparedScan::kTile; tx <= x1 / PreparedScan::kTile; ++tx) {
                const PreparedScan::Tile& t = s.tiles[static_cast<size_t>(ty * s.tiles_x + tx)];
                want.echoes += t.echoes, want.no_returns += t.no_returns;
                want.ghosts += t.ghosts, want.hear_silence += t.hear_silence;
                if (t.echoes > 0) want.min_range_m = std::min(want.min_range_m, t.min_range_m);
                want.max_range_m = std::max(want.max_range_m, t.max_range_m);
                if (t.ghosts > 0) want.ghost_min_m = std::min(want.ghost_min_m, t.ghost_min_m);
                want.ghost_max_m = std::max(want.ghost_max_m, t.ghost_max_m);
                want.surface_min_m = std::min(want.surface_min_m, t.surface_min_m);
                want.surface_max_m = std::max(want.surface_max_m, t.surface_max_m);
            }
        }
        if (want.echoes == 0) want.min_range_m = 0.0f;
        if (want.ghosts == 0) want.ghost_min_m = 0.0f;
        const PreparedScan::Tile got = s.Summarize(x0, y0, x1, y1);
        ASSERT_EQ(got.echoes, want.echoes);
        ASSERT_EQ(got.no_returns, want.no_returns);
        ASSERT_EQ(got.ghosts, want.ghosts);
        ASSERT_EQ(got.hear_silence, want.hear_silence);
        ASSERT_EQ(got.min_range_m, want.min_range_m);
        ASSERT_EQ(got.max_range_m, want.max_range_m);
        ASSERT_EQ(got.ghost_min_m, want.ghost_min_m);
        ASSERT_EQ(got.ghost_max_m, want.ghost_max_m);
        ASSERT_EQ(got.surface_min_m, want.surface_min_m);
        ASSERT_EQ(got.surface_max_m, want.surface_max_m);
        int hear = 0;
        for (int y = y0; y <= y1; ++y) {
            for (int x = x0; x <= x1; ++x) {
                hear += s.cones.silent_g[static_cast<size_t>(y * sensor.width + x)] > 0.0f;
            }
        }
        ASSERT_EQ(s.HearSilence(x0, y0, x1, y1), hear);
    }
}

}  // namespace
}  // namespace sonarmap::volume
