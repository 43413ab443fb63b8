// Beam cones: one echo's hit evidence spreads over a footprint that widens with range.
#include "volume/beam_cone.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace sonarmap::volume
