// Beam cones: one echo's hit evidence spreads over a footprint that widens with range.
#include "volume/beam_cone.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "volume/cone_window.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::volume {
namespace {

// Vertical extent (m) of the voxels one centre-pixel echo at `range_m` marks occupied.
double OccupiedHeightM(double range_m, bool cones) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    VolumeConfig config;
    config.use_cones = cones;
    config.raycast_validation = false;
    // Silent neighbours would (rightly) vote the footprint's rim free; measure the hit alone.
    config.carve = CarveMode::kNone;
    Result<SonarVolume> volume = SonarVolume::Create(config, sensor);
    EXPECT_TRUE(volume.ok());
    Scan scan;
    scan.range = RangeImage(sensor.width, sensor.height);
    // Pixel (128, 32) looks almost straight ahead (yaw 0.18 deg, pitch 0.32 deg up).
    scan.range.at(128, 32) = static_cast<float>(range_m);
    EXPECT_TRUE(volume->Integrate(scan, Eigen::Isometry3d::Identity()).ok());
    double z_min = 1e9, z_max = -1e9;
    for (double z = -2.0; z <= 2.0; z += 0.02) {
        for (double y = -0.5; y <= 0.5; y += 0.05) {
            if (volume->VoxelAt({range_m, y, z}).log_odds > 0.0f) {
                z_min = std::min(z_min, z), z_max = std::max(z_max, z);
            }
        }
    }
    return z_max >= z_min ? z_max - z_min : 0.0;
}

TEST(BeamCone, FootprintWidensWithRange) {
    const BeamCone cone(SensorModel::Sonar3D15Navigation(), true, 1.0);
    EXPECT_NEAR(cone.FootprintHalfExtentsM(15.0).y(), 15.0 * std::tan(2.4 * M_PI / 180), 1e-9);
    const double near_m = OccupiedHeightM(3.0, true);
    const double far_m = OccupiedHeightM(12.0, true);
    EXPECT_GT(far_m, 2.5 * near_m);
    EXPECT_GT(far_m, 0.4);  // ~0.75 m of vertical footprint at 12 m, quantised to voxels
    // A thin ray marks about one voxel at any range.
    EXPECT_LT(OccupiedHeightM(12.0, false), 0.25);
}

TEST(BeamCone, WeightIsOneOnAxisAndHalfAtHalfBeamWidth) {
    const SensorModel s = SensorModel::Sonar3D15Navigation();
    const BeamCone cone(s, true, 0.75);
    EXPECT_NEAR(cone.Weight(0.0f, 0.0f), 1.0f, 1e-6);
    const double half_px_v = 0.5 * s.beam_width_vertical_deg / (s.fov_vertical_deg / 63.0);
    EXPECT_NEAR(cone.WeightY(static_cast<float>(half_px_v)), 0.5f, 0.02f);
    EXPECT_EQ(cone.WeightX(5.0f), 0.0f);  // outside the cone
}

// Eq. 2d on one pixel's cone window. The rows below p (py + 1, py + 2: farther along a floor)
// report the floor 0.3 and 0.6 m beyond p's echo at 6 m. A voxel in the band of the surface p's
// cone saw takes no miss from them; a voxel before that band, or beyond it, takes the same
// evidence as without Eq. 2d; and echoes across a depth edge stay misses.
TEST(ConeWindows, AnEchoFartherAlongTheSameSurfaceIsNoMissAtThatSurface) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const VolumeConfig config;
    const BeamCone cone(sensor, true, config.cone_span);
    const int px = 128, py = 32, p = py * sensor.width + px;
    const ConeWindows::Params params{
        static_cast<float>(config.noise_band_m),   static_cast<float>(config.TruncationM()),
        static_cast<float>(sensor.range_max_m),    static_cast<float>(config.log_odds_hit),
        static_cast<float>(config.log_odds_miss),  static_cast<float>(config.log_odds_no_return),
        static_cast<float>(config.log_odds_ghost), true};
    // Rows from `silent_from` on return nothing.
    const auto windows_of = [&](float step_m, int silent_from = 1 << 20) {
        std::vector<float> range(static_cast<size_t>(sensor.width * sensor.height));
        for (int y = 0; y < sensor.height; ++y) {
            for (int x = 0; x < sensor.width; ++x) {
                range[static_cast<size_t>(y * sensor.width + x)] =
                    y >= silent_from ? 0.0f
                                     : 6.0f + step_m * static_cast<float>(std::max(0, y - py)) +
                                           0.1f * static_cast<float>(std::min(0, y - py));
            }
        }
        ConeWindows windows;
        BuildConeWindows(range, sensor, config, cone, &windows);
        return windows;
    };
    const auto dl_with = [&](const ConeWindows& w, float d, float surface_m,
                             const ConeWindows::Params& with) {
        float value = 0.0f;
        EXPECT_TRUE(w.DeltaLogOdds(p, d, with, &value, nullptr, surface_m));
        return value;
    };
    const auto dl = [&](const ConeWindows& w, float d, float surface_m) {
        return dl_with(w, d, surface_m, params);
    };
    const ConeWindows floor = windows_of(0.3f);
    ASSERT_EQ(floor.count[static_cast<size_t>(p)], floor.stride) << "3 x 5 echoes";
    // In the band: only the hit of p's row speaks (the rows above are hidden at 6.05 m).
    const float spared = dl(floor, 6.05f, 6.0f), carved = dl(floor, 6.05f, 1e30f);
    EXPECT_GT(spared, carved + 0.1f);
    EXPECT_NEAR(spared, dl(floor, 6.05f, 6.0f + 0.09f), 1e-6f);
    // Before the band and beyond it: misses as before.
    EXPECT_FLOAT_EQ(dl(floor, 5.5f, 6.0f), dl(floor, 5.5f, 1e30f));
    EXPECT_LT(dl(floor, 5.5f, 6.0f), 0.0f);
    EXPECT_FLOAT_EQ(dl(floor, 6.2f, 6.0f), dl(floor, 6.2f, 1e30f));
    // Rows 2 m farther per step are another surface across a depth edge: still misses.
    const ConeWindows edge = windows_of(2.0f);
    EXPECT_FLOAT_EQ(dl(edge, 6.05f, 6.0f), dl(edge, 6.05f, 1e30f));
    // Carving off (TSDF band only): an echo beyond the truncation band says nothing, spared or
    // not. Row py + 2 (0.55 m beyond the voxel) weighs as little as if it were silent.
    ConeWindows::Params band_only = params;
    band_only.carve = false;
    EXPECT_FLOAT_EQ(dl_with(floor, 6.05f, 6.0f, band_only),
                    dl_with(windows_of(0.3f, py + 2), 6.05f, 6.0f, band_only));
}

}  // namespace
}  // namespace sonarmap::volume
