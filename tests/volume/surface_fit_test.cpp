// The surface a beam cone saw (Eq. 3a): fitting the cone window's echoes recovers the range
// along the axis of an oblique wall that footprint smear scatters, and so meshes it closer to
// the truth than thin rays.
#include "volume/surface_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "synthetic_scans.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::volume {
namespace {

using testing::LookAt;
using testing::MakeRaycaster;
using testing::PlaneMesh;
using testing::RenderFootprintScan;
using testing::RenderScan;

// A wall tilted 60 degrees from facing the sonar (about the sonar's y axis, so the range varies
// along the tall, 2.4-degree beam axis: the worst case of the smear).
TriangleMesh ObliqueWall() {
    const double tilt = 60.0 * M_PI / 180.0;
    return PlaneMesh({7.0, 0.0, 0.0}, {-std::cos(tilt), 0.0, std::sin(tilt)}, 6.0);
}

TEST(SurfaceFit, ConeFitRecoversTheAxisRangeOfAnObliqueWall) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(ObliqueWall());
    const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const Scan axis = RenderScan(truth, sensor, T, 0);
    const Scan smeared = RenderFootprintScan(truth, sensor, T, 0);
    VolumeConfig config;
    SurfaceFit cones, thin;
    FitSurfaces(smeared.range.range_m, sensor, config, BeamCone(sensor, true, 0.75), &cones);
    FitSurfaces(smeared.range.range_m, sensor, config, BeamCone(sensor, false, 0.75), &thin);
    // Mean absolute error over the wall up to 10 m (beyond, at grazing incidence, neighbours
    // differ by more than the depth-edge gate and the fit keeps the raw echo).
    double e_cones = 0.0, e_thin = 0.0;
    int n = 0;
    for (int py = 4; py < sensor.height - 4; ++py) {
        for (int px = 4; px < sensor.width - 4; ++px) {
            const size_t i = static_cast<size_t>(py * sensor.width + px);
            const float r = axis.range.range_m[i];
            if (!(r > 0.0f) || r > 10.0f || !(smeared.range.range_m[i] > 0.0f)) continue;
            e_cones += std::abs(cones.range_m[i] - r);
            e_thin += std::abs(thin.range_m[i] - r);
            ++n;
        }
    }
    ASSERT_GT(n, 5000);
    EXPECT_GT(e_thin / n, 0.05) << "the smear must be visible in the raw echoes";
    EXPECT_LT(e_cones / n, 0.5 * e_thin / n);
}

// Mean distance to the truth of the mesh of an oblique wall seen from ten poses, over the
// vertices within 9 m of the sonar and 2 m of the centre line (both variants mesh that part).
double ObliqueWallMeshError(bool cones) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(ObliqueWall());
    VolumeConfig config;
    config.use_cones = cones;
    Result<SonarVolume> volume = SonarVolume::Create(config, sensor);
    EXPECT_TRUE(volume.ok());
    for (int i = 0; i < 10; ++i) {
        const Eigen::Isometry3d T = LookAt({0.0, 0.2 * (i - 5), 0.2 * (i % 2)}, {7.0, 0.0, 0.0});
        EXPECT_TRUE(volume->Integrate(RenderFootprintScan(truth, sensor, T, i), T).ok());
    }
    double sum = 0.0;
    int n = 0;
    for (const Eigen::Vector3f& v : volume->ExtractMesh().vertices) {
        if (v.norm() > 9.0f || std::abs(v.y()) > 2.0f) continue;
        sum += truth.ClosestPoint(v, 5.0f).distance_m;
        ++n;
    }
    EXPECT_GT(n, 300) << (cones ? "cones" : "thin rays");
    return n > 0 ? sum / n : 1.0;
}

TEST(SurfaceFit, ConesMeshASmearedObliqueWallCloserThanThinRays) {
    const double cones = ObliqueWallMeshError(true);
    const double thin = ObliqueWallMeshError(false);
    EXPECT_LT(cones, 0.8 * thin) << "cones " << cones << " m, thin rays " << thin << " m";
    EXPECT_LT(cones, 0.03);
}

}  // namespace
}  // namespace sonarmap::volume
