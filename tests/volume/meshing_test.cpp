// The mesh's occupancy gate: a TSDF zero crossing is dropped only where the occupancy calls the
// cell free (every corner below MeshOptions::min_log_odds), kept where it is merely uncertain.
#include "volume/meshing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "volume/grids.hpp"

namespace sonarmap::volume {
namespace {

// A plane x = 1 m seen from -x: TSDF = 1 - x within the band, weight 1, occupancy `log_odds`
// in every voxel of the band.
Grids PlaneGrids(float log_odds) {
    InitializeOpenVdb();
    const double voxel_m = 0.1;
    Grids grids = Grids::Create(voxel_m, 0.3f);
    auto tsdf = grids.tsdf->getAccessor();
    auto weight = grids.weight->getAccessor();
    auto occupancy = grids.occupancy->getAccessor();
    for (int i = 5; i <= 15; ++i) {
        for (int j = -10; j <= 10; ++j) {
            for (int k = -10; k <= 10; ++k) {
                const openvdb::Coord c(i, j, k);
                tsdf.setValue(c, static_cast<float>(1.0 - i * voxel_m));
                weight.setValue(c, 1.0f);
                occupancy.setValue(c, log_odds);
            }
        }
    }
    return grids;
}

TEST(MeshGate, KeepsAnUncertainSurfaceAndDropsOneSeenThrough) {
    const MeshOptions options;
    EXPECT_GT(ExtractMeshFromGrids(PlaneGrids(1.0f), options).triangles.size(), 100u);
    // p = 0.38: a real wall seen at grazing incidence, its cone hits spread thin.
    EXPECT_GT(ExtractMeshFromGrids(PlaneGrids(-0.5f), options).triangles.size(), 100u);
    // p = 0.18: views saw through it (a ghost cleared by later scans).
    EXPECT_EQ(ExtractMeshFromGrids(PlaneGrids(-1.5f), options).triangles.size(), 0u);
    MeshOptions ungated;
    ungated.gate_occupancy = false;
    EXPECT_GT(ExtractMeshFromGrids(PlaneGrids(-1.5f), ungated).triangles.size(), 100u);
}

// Normals point to the free side, towards the sonar, for the whole map and for a box of it (the
// validation mesh, whose normals the shape prior reads). The box's copy of the grid once lacked
// the level-set class, and volumeToMesh then turned every normal into the surface.
TEST(MeshOrientation, ABoxOfTheMapFacesTheSonarAsTheWholeMapDoes) {
    const Grids grids = PlaneGrids(1.0f);
    MeshOptions box;
    box.region = std::make_pair(Eigen::Vector3d(0.5, -0.5, -0.5), Eigen::Vector3d(1.5, 0.5, 0.5));
    for (const MeshOptions& options : {MeshOptions{}, box}) {
        const TriangleMesh mesh = ExtractMeshFromGrids(grids, options);
        int on_plane = 0;  // away from the slab's edges, where the band ends and curls
        for (size_t i = 0; i < mesh.triangles.size(); ++i) {
            const Eigen::Vector3i& t = mesh.triangles[i];
            const Eigen::Vector3f c =
                (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0f;
            if (std::abs(c.y()) > 0.5f || std::abs(c.z()) > 0.5f) continue;
            EXPECT_LT(mesh.TriangleNormal(i).x(), -0.99f) << "triangle " << i;
            ++on_plane;
        }
        EXPECT_GT(on_plane, 100);
    }
}

}  // namespace
}  // namespace sonarmap::volume
