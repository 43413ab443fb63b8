// SonarVolume: surfaces land where the truth is, ghosts leave no surface, submaps follow moved
// poses, .vdb round trips, bad input is refused with a clear message.
#include "volume/sonar_volume.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <utility>

#include "synthetic_scans.hpp"
#include "volume/grid_handle.hpp"
#include "volume/vdb_io.hpp"

namespace sonarmap::volume {
namespace {

using testing::LookAt;
using testing::MakeRaycaster;
using testing::RenderScan;

SonarVolume MakeVolume(const VolumeConfig& config = {}) {
    Result<SonarVolume> v = SonarVolume::Create(config, SensorModel::Sonar3D15Navigation());
    EXPECT_TRUE(v.ok()) << v.status().ToString();
    return std::move(v).value();
}

// Largest and mean distance of the mesh vertices to the true mesh.
struct Distances {
    double mean = 0.0, max = 0.0;
};
Distances MeshDistances(const TriangleMesh& mesh, const Raycaster& truth) {
    Distances d;
    for (const Eigen::Vector3f& v : mesh.vertices) {
        const double e = truth.ClosestPoint(v, 5.0f).distance_m;
        d.mean += e / mesh.vertices.size();
        d.max = std::max(d.max, e);
    }
    return d;
}

TEST(SonarVolume, PlaneSeenFromSeveralPosesIsMeshedWithinAVoxel) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const TriangleMesh wall = testing::WallMesh(6.0, 6.0);
    const Raycaster truth = MakeRaycaster(wall);
    SonarVolume volume = MakeVolume();
    int index = 0;
    for (double y : {-1.0, 0.0, 1.0}) {
        for (double z : {-0.5, 0.5}) {
            const Eigen::Isometry3d T = LookAt({0.0, y, z}, {6.0, 0.3 * y, 0.0});
            ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T, index), T, index).ok());
            ++index;
        }
    }
    const TriangleMesh mesh = volume.ExtractMesh();
    ASSERT_GT(mesh.vertices.size(), 1000u);
    const Distances d = MeshDistances(mesh, truth);
    EXPECT_LT(d.max, 0.10);  // one voxel
    EXPECT_LT(d.mean, 0.02);
    ASSERT_EQ(mesh.vertex_attributes.count("confidence"), 1u);
    for (float c : mesh.vertex_attributes.at("confidence")) {
        EXPECT_GT(c, 0.0f);
        EXPECT_LE(c, 1.0f);
    }
    // Faces look back at the sonar (normals towards -x, where it was).
    double nx = 0.0;
    for (size_t i = 0; i < mesh.triangles.size(); ++i) nx += mesh.TriangleNormal(i).x();
    EXPECT_LT(nx, 0.0);
}

TEST(SonarVolume, SphereSeenFromSeveralPosesIsMeshedWithinAVoxel) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Eigen::Vector3d centre(0.0, 0.0, 0.0);
    const Raycaster truth = MakeRaycaster(testing::SphereMesh(centre, 1.5));
    SonarVolume volume = MakeVolume();
    for (int i = 0; i < 8; ++i) {
        const double a = 2.0 * M_PI * i / 8;
        const Eigen::Vector3d p(6.0 * std::cos(a), 6.0 * std::sin(a), (i % 2 ? 1.0 : -1.0));
        const Eigen::Isometry3d T = LookAt(p, centre);
        ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T, i), T).ok());
    }
    const TriangleMesh mesh = volume.ExtractMesh();
    ASSERT_GT(mesh.vertices.size(), 1000u);
    const Distances d = MeshDistances(mesh, truth);
    EXPECT_LT(d.max, 0.10);
    EXPECT_LT(d.mean, 0.02);
}

// A patch of ghost echoes at 4 m in front of a wall at 8 m, seen once; later scans from the
// same place see the wall through it.
TEST(SonarVolume, GhostSeenOnceAndSeenThroughLeavesNoSurface) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(testing::WallMesh(8.0, 8.0));
    VolumeConfig config;
    config.raycast_validation = false;  // the volumetric mechanism alone
    SonarVolume volume = MakeVolume(config);
    const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    Scan ghost = RenderScan(truth, sensor, T, 0);
    for (int py = 24; py < 40; ++py) {
        for (int px = 110; px < 146; ++px) ghost.range.at(px, py) = 4.0f;
    }
    ASSERT_TRUE(volume.Integrate(ghost, T).ok());
    const auto near_ghost = [](const TriangleMesh& mesh) {
        int n = 0;
        for (const Eigen::Vector3f& v : mesh.vertices) n += std::abs(v.x() - 4.0f) < 0.5f;
        return n;
    };
    ASSERT_GT(near_ghost(volume.ExtractMesh()), 50) << "the ghost must first be a surface";
    for (int i = 1; i <= 10; ++i) {
        const Eigen::Isometry3d Ti = LookAt({0.0, 0.1 * (i % 3 - 1), 0.1 * (i % 2)}, {8, 0, 0});
        ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, Ti, i), Ti).ok());
    }
    const TriangleMesh mesh = volume.ExtractMesh();
    EXPECT_EQ(near_ghost(mesh), 0);
    int on_wall = 0;
    for (const Eigen::Vector3f& v : mesh.vertices) on_wall += std::abs(v.x() - 8.0f) < 0.1f;
    EXPECT_GT(on_wall, 1000);
}

// Silence at a surface (Eq. 2c): a floor the map holds, then scans with no echo at all. Beams
// that skim it (1-4 deg off the floor: a smooth floor sends them away) leave it; beams that meet
// it squarely (within 20 deg of its normal: it would have echoed) carve it. Without the
// incidence term both carve it.
TEST(SonarVolume, SilenceCarvesASurfaceMetSquarelyButNotOneSkimmed) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth =
        MakeRaycaster(testing::PlaneMesh({5.0, 0.0, -2.0}, Eigen::Vector3d::UnitZ(), 10.0));
    const auto count_in = [](const TriangleMesh& mesh, double x0, double x1, double half_y) {
        int n = 0;
        for (const Eigen::Vector3f& v : mesh.vertices) {
            n += v.x() >= x0 && v.x() <= x1 && std::abs(v.y()) <= half_y &&
                 std::abs(v.z() + 2.0f) < 0.2f;
        }
        return n;
    };
    const Eigen::Isometry3d skim = LookAt({0.0, 0.0, -1.7}, {10.0, 0.0, -1.7});
    const Eigen::Isometry3d square = LookAt({6.0, 0.0, 1.0}, {6.0, 0.01, -2.0});
    Scan silent;
    silent.range = RangeImage(sensor.width, sensor.height);
    std::vector<int> skimmed_left, squared_left;
    for (bool incidence : {true, false}) {
        VolumeConfig config;
        config.raycast_validation = false;  // silence alone
        config.silence_incidence = incidence;
        SonarVolume volume = MakeVolume(config);
        int index = 0;
        for (double x : {0.0, 2.0, 4.0}) {
            for (double y : {-1.0, 1.0}) {
                const Eigen::Isometry3d T = LookAt({x, y, 1.0}, {x + 4.0, 0.5 * y, -2.0});
                ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T, index), T).ok());
                ++index;
            }
        }
        const TriangleMesh before = volume.ExtractMesh();
        const int skimmed = count_in(before, 4.0, 8.0, 1.0);  // 1.9-4.3 deg below the beams
        const int squared = count_in(before, 5.5, 6.5, 0.5);  // within 10 deg of the normal
        ASSERT_GT(skimmed, 200) << "the floor must first be a surface";
        ASSERT_GT(squared, 20);
        for (int i = 0; i < 80; ++i) {
            silent.index = index++;
            ASSERT_TRUE(volume.Integrate(silent, skim).ok());
        }
        skimmed_left.push_back(count_in(volume.ExtractMesh(), 4.0, 8.0, 1.0) * 100 / skimmed);
        for (int i = 0; i < 80; ++i) {
            silent.index = index++;
            ASSERT_TRUE(volume.Integrate(silent, square).ok());
        }
        squared_left.push_back(count_in(volume.ExtractMesh(), 5.5, 6.5, 0.5) * 100 / squared);
    }
    EXPECT_GE(skimmed_left[0], 95) << "skimming silence must not carve the floor";
    EXPECT_LE(skimmed_left[1], 20) << "without the incidence term it does";
    EXPECT_EQ(squared_left[0], 0) << "silence met squarely carves";
    EXPECT_EQ(squared_left[1], 0);
}

// Eq. 2d: a patch of floor mapped from above, then passed at a distance by a sonar gliding
// 2.5 m above the floor, beside it (as the pier's seabed from the next lane), with the footprint
// smear of real beams. A cone that meets the floor obliquely spans up to a metre of range and
// reports an echo from anywhere along it, so the cones next to a voxel on the floor often report
// the floor farther on. Counted as misses, those echoes carve the floor the map holds; within the
// band of the surface the voxel's own cone saw they are not misses.
TEST(SonarVolume, AFloorMetObliquelyIsNotCarvedByEchoesFartherAlongIt) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth =
        MakeRaycaster(testing::PlaneMesh({8.0, 0.0, -2.0}, Eigen::Vector3d::UnitZ(), 25.0));
    const auto in_patch = [](float x, float y) {
        return x >= 4.0f && x <= 8.0f && std::abs(y) <= 1.0f;
    };
    std::vector<double> mapped, covered, mean_m;
    for (bool spare : {true, false}) {
        VolumeConfig config;
        config.spare_surface_band = spare;
        SonarVolume volume = MakeVolume(config);
        const auto coverage = [&] {
            const Raycaster map = MakeRaycaster(volume.ExtractMesh());
            int points = 0, near = 0;
            for (float fx = 4.0f; fx <= 8.0f; fx += 0.1f) {
                for (float fy = -1.0f; fy <= 1.0f; fy += 0.1f) {
                    ++points;
                    near += map.ClosestPoint({fx, fy, -2.0f}, 0.2f).found();
                }
            }
            return static_cast<double>(near) / points;
        };
        int index = 0;
        for (int i = 0; i < 10; ++i, ++index) {  // from above
            const double x = 2.0 + 0.4 * i;
            const Eigen::Isometry3d T = LookAt({x, 0.0, 1.0}, {x + 3.0, 0.0, -2.0});
            ASSERT_TRUE(
                volume.Integrate(testing::RenderFootprintScan(truth, sensor, T, index), T).ok());
        }
        mapped.push_back(coverage());
        for (int i = 0; i < 60; ++i, ++index) {  // beside it: 5-14 m away, 63-80 deg
            const double x = -6.0 + 0.1 * i;
            const Eigen::Isometry3d T = LookAt({x, 3.0, 0.5}, {x + 8.0, 3.0, -2.0});
            ASSERT_TRUE(
                volume.Integrate(testing::RenderFootprintScan(truth, sensor, T, index), T).ok());
        }
        covered.push_back(coverage());
        double sum = 0.0;
        int n = 0;
        for (const Eigen::Vector3f& v : volume.ExtractMesh().vertices) {
            if (!in_patch(v.x(), v.y())) continue;
            sum += std::abs(v.z() + 2.0f), ++n;
        }
        ASSERT_GT(n, 0);
        mean_m.push_back(sum / n);
    }
    ASSERT_GE(mapped[0], 0.95) << "the patch must first be mapped";
    ASSERT_GE(mapped[1], 0.95);
    EXPECT_GE(covered[0], 0.90) << "passing beside it must leave it";
    EXPECT_GE(covered[0], covered[1] + 0.10) << "without Eq. 2d the farther echoes carve it";
    EXPECT_LT(mean_m[0], 0.03);
}

// A ghost behind a wall the map already holds is rejected by the raycast validation.
TEST(SonarVolume, EchoBehindAKnownWallIsSuppressedAndCounted) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(testing::WallMesh(5.0, 8.0));
    VolumeConfig config;
    config.validation_interval_scans = 1;
    SonarVolume volume = MakeVolume(config);
    for (int i = 0; i < 6; ++i) {
        const Eigen::Isometry3d T = LookAt({0.0, 0.1 * i, 0.0}, {5, 0, 0});
        ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T, i), T).ok());
    }
    const Eigen::Isometry3d T = LookAt({0.0, 0.2, 0.0}, {5, 0, 0});
    Scan ghost = RenderScan(truth, sensor, T, 6);
    int planted = 0;
    for (int py = 24; py < 40; ++py) {
        for (int px = 110; px < 146; ++px, ++planted) ghost.range.at(px, py) = 9.0f;
    }
    const Result<ScanStats> stats = volume.Integrate(ghost, T);
    ASSERT_TRUE(stats.ok());
    EXPECT_EQ(stats->suppressed_multipath, planted);
    EXPECT_EQ(volume.Stats().suppressed_multipath, static_cast<size_t>(planted));
    for (const Eigen::Vector3f& v : volume.ExtractMesh().vertices) EXPECT_LT(v.x(), 6.0f);
}

TEST(SonarVolume, MovedSubmapIsRefusedWithoutADoubledWall) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(testing::WallMesh(6.0, 8.0));
    SonarVolume volume = MakeVolume();
    const Eigen::Isometry3d T0 = LookAt({0.0, 0.0, 0.0}, {6, 0, 0});
    const Eigen::Isometry3d T1 = LookAt({0.0, 1.0, 0.0}, {6, 0, 0});
    ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T0, 0), T0, 0).ok());
    // Submap 1 is integrated with a pose 0.5 m off in x (odometry drift): a second wall.
    Eigen::Isometry3d T1_wrong = T1;
    T1_wrong.translation().x() += 0.5;
    ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T1, 1), T1_wrong, 1).ok());
    int doubled = 0;
    for (const Eigen::Vector3f& v : volume.ExtractMesh().vertices) doubled += v.x() > 6.3f;
    ASSERT_GT(doubled, 100) << "the wrong pose must first double the wall";
    ASSERT_TRUE(volume.ReintegrateSubmap(1, T1).ok());
    const TriangleMesh mesh = volume.ExtractMesh();
    ASSERT_GT(mesh.vertices.size(), 1000u);
    EXPECT_LT(MeshDistances(mesh, truth).max, 0.10);
    ASSERT_TRUE(volume.RemoveSubmap(1).ok());
    EXPECT_FALSE(volume.RemoveSubmap(1).ok());
}

// Store() keeps a scan without fusing it; Rebuild() then gives the map Integrate() does.
TEST(SonarVolume, StoredScansAreFusedByRebuildAsIntegrated) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(testing::WallMesh(6.0, 8.0));
    VolumeConfig config;
    config.keep_scans_for_submaps = true;
    SonarVolume integrated = MakeVolume(config);
    SonarVolume stored = MakeVolume(config);
    const Eigen::Isometry3d T0 = LookAt({0.0, 0.0, 0.0}, {6, 0, 0});
    const Eigen::Isometry3d T1 = LookAt({0.0, 1.0, 0.0}, {6, 0, 0});
    const Scan a = RenderScan(truth, sensor, T0, 0), b = RenderScan(truth, sensor, T1, 1);
    ASSERT_TRUE(integrated.Integrate(a, T0, 0).ok());
    ASSERT_TRUE(integrated.Integrate(b, T1, 1).ok());
    ASSERT_TRUE(stored.Store(a, T0, 0).ok());
    ASSERT_TRUE(stored.Store(b, T1, 1).ok());
    EXPECT_TRUE(stored.ExtractMesh().vertices.empty()) << "stored, not fused";
    EXPECT_EQ(stored.SubmapIds(), integrated.SubmapIds());
    ASSERT_TRUE(integrated.Rebuild().ok());
    ASSERT_TRUE(stored.Rebuild().ok());
    const TriangleMesh expected = integrated.ExtractMesh(), mesh = stored.ExtractMesh();
    ASSERT_GT(mesh.vertices.size(), 1000u);
    ASSERT_EQ(mesh.vertices.size(), expected.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        ASSERT_EQ(mesh.vertices[i], expected.vertices[i]) << "vertex " << i;
    }
    // The same checks as Integrate(); and without kept scans there is nothing to store into.
    Scan empty;
    EXPECT_FALSE(stored.Store(empty, T0, 0).ok());
    EXPECT_FALSE(stored.Store(a, T0, -1).ok());
    VolumeConfig unkept_config;
    unkept_config.keep_scans_for_submaps = false;
    SonarVolume unkept = MakeVolume(unkept_config);
    const Status refused = unkept.Store(a, T0, 0);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.message().find("without keeping scans"), std::string::npos);
}

// Rebuild() re-fuses the stored scans from empty grids: it must give exactly the map and the
// ghost count that fusing the scans one by one gave, with the validation map refreshed every
// other scan and ghosts in the scans right after a refresh and between refreshes (a ghost is
// caught only if its scan is validated against the map as refreshed so far).
TEST(SonarVolume, RebuildGivesTheMapAndGhostsOfFusingScanByScan) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(testing::WallMesh(5.0, 8.0));
    VolumeConfig config;
    config.keep_scans_for_submaps = true;
    config.validation_interval_scans = 2;  // refreshed after scans 1, 3, 5, 7, 9
    SonarVolume fused = MakeVolume(config);
    SonarVolume stored = MakeVolume(config);
    int planted = 0;
    for (int i = 0; i < 10; ++i) {
        const Eigen::Isometry3d T = LookAt({0.0, 0.1 * i, 0.05 * i}, {5, 0, 0});
        Scan scan = RenderScan(truth, sensor, T, i);
        // Ranges as a recording holds them, on the sensor's range step: the stored scans
        // Rebuild fuses keep that step (sonar_volume.hpp).
        for (float& r : scan.range.range_m) {
            r = static_cast<float>(std::round(r / sensor.range_scale_m) * sensor.range_scale_m);
        }
        if (i == 6 || i == 7 || i == 8) {  // right after a refresh, and between
            for (int py = 24; py < 40; ++py) {
                for (int px = 110; px < 146; ++px, ++planted) scan.range.at(px, py) = 9.0f;
            }
        }
        ASSERT_TRUE(fused.Integrate(scan, T, i / 3).ok());
        ASSERT_TRUE(stored.Store(scan, T, i / 3).ok());
    }
    ASSERT_TRUE(stored.Rebuild().ok());
    EXPECT_EQ(fused.Stats().suppressed_multipath, static_cast<size_t>(planted));
    EXPECT_EQ(stored.Stats().suppressed_multipath, fused.Stats().suppressed_multipath);
    EXPECT_EQ(stored.Stats().scans, fused.Stats().scans);
    const TriangleMesh expected = fused.ExtractMesh(), mesh = stored.ExtractMesh();
    ASSERT_GT(mesh.vertices.size(), 1000u);
    ASSERT_EQ(mesh.vertices.size(), expected.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        ASSERT_EQ(mesh.vertices[i], expected.vertices[i]) << "vertex " << i;
    }
}

TEST(SonarVolume, VdbRoundTripKeepsGridsAndMetadata) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(testing::WallMesh(5.0, 6.0));
    VolumeConfig config;
    config.voxel_size_m = 0.08;
    SonarVolume volume = MakeVolume(config);
    const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T, 0), T).ok());
    const std::string path =
        ::testing::TempDir() + "/volume_roundtrip_" + std::to_string(::getpid()) + ".vdb";
    ASSERT_TRUE(volume.Save(path).ok());
    const Result<SonarVolume> loaded = SonarVolume::Load(path);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_DOUBLE_EQ(loaded->config().voxel_size_m, 0.08);
    EXPECT_EQ(loaded->sensor().width, sensor.width);
    EXPECT_DOUBLE_EQ(loaded->sensor().beam_width_vertical_deg, sensor.beam_width_vertical_deg);
    for (double x = 1.0; x < 6.0; x += 0.37) {
        const Eigen::Vector3d p(x, 0.3, -0.2);
        EXPECT_EQ(volume.VoxelAt(p).log_odds, loaded->VoxelAt(p).log_odds);
        EXPECT_EQ(volume.VoxelAt(p).tsdf_m, loaded->VoxelAt(p).tsdf_m);
    }
    EXPECT_EQ(volume.ExtractMesh().vertices.size(), loaded->ExtractMesh().vertices.size());
    std::remove(path.c_str());
    const Result<SonarVolume> missing = SonarVolume::Load(path);
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.status().message().find(path), std::string::npos);
}

// A map file that was cut short or changed after it was written is refused, naming the file,
// before OpenVDB parses it: OpenVDB checks nothing itself, and a flipped byte in a leaf's data
// made it crash (scripts/fuzz_inputs.py --target vdb). Files whose grids disagree with their
// metadata are refused too.
TEST(SonarVolume, DamagedOrInconsistentVdbFilesAreClearErrors) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Raycaster truth = MakeRaycaster(testing::WallMesh(5.0, 6.0));
    SonarVolume volume = MakeVolume(VolumeConfig{});
    const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    ASSERT_TRUE(volume.Integrate(RenderScan(truth, sensor, T, 0), T).ok());
    const std::string dir = ::testing::TempDir() + "/vdb_damage_" + std::to_string(::getpid());
    ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
    const std::string good = dir + "/good.vdb";
    ASSERT_TRUE(volume.Save(good).ok());
    std::string bytes;
    {
        std::ifstream in(good, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    ASSERT_GT(bytes.size(), 1000u);
    // The checksum line other VDB tools never read.
    EXPECT_EQ(bytes.substr(bytes.size() - 24, 15), "SONARMAP-CRC32:");
    EXPECT_TRUE(SonarVolume::Load(good).ok());
    const auto write = [&](const std::string& name, const std::string& data) {
        std::ofstream(dir + "/" + name, std::ios::binary) << data;
        return dir + "/" + name;
    };
    const auto refused = [](const std::string& path, const std::string& why) {
        const Result<SonarVolume> loaded = SonarVolume::Load(path);
        if (loaded.ok()) return ::testing::AssertionFailure() << path << " was read";
        const std::string& message = loaded.status().message();
        if (message.find(path) == std::string::npos || message.find(why) == std::string::npos) {
            return ::testing::AssertionFailure() << message;
        }
        return ::testing::AssertionSuccess();
    };
    std::string flipped = bytes;
    flipped[bytes.size() / 2] ^= 0x10;  // inside the grids' data
    EXPECT_TRUE(refused(write("flipped.vdb", flipped), "damaged: the checksum"));
    EXPECT_TRUE(refused(write("cut.vdb", bytes.substr(0, bytes.size() / 2)), "cut short"));
    EXPECT_TRUE(refused(write("no_trailer.vdb", bytes.substr(0, bytes.size() - 24)), "cut short"));
    EXPECT_TRUE(refused(write("empty.vdb", ""), "cut short"));
    std::string bad_digits = bytes;
    bad_digits.replace(bytes.size() - 9, 8, "zzzzzzzz");
    EXPECT_TRUE(refused(write("digits.vdb", bad_digits), "unreadable checksum"));
    EXPECT_TRUE(refused(dir + "/missing.vdb", "no such file"));

    // Checksums that match, over grids the metadata does not describe.
    const auto written = [&](const std::string& name, double grid_voxel_m, VdbMetadata meta) {
        const GridsPtr grids = CreateGrids(grid_voxel_m, 0.3f);
        EXPECT_TRUE(WriteVdb(dir + "/" + name, *grids, meta).ok());
        return dir + "/" + name;
    };
    VdbMetadata meta;
    meta.sonarmap_version = "test";
    meta.voxel_size_m = 0.1;
    meta.truncation_m = 0.3;
    meta.sensor = sensor;
    EXPECT_TRUE(SonarVolume::Load(written("consistent.vdb", 0.1, meta)).ok());
    EXPECT_TRUE(refused(written("sizes.vdb", 0.2, meta), "has 0.200000 m voxels, the metadata"));
    VdbMetadata nan_size = meta;
    nan_size.voxel_size_m = std::nan("");
    EXPECT_TRUE(refused(written("nan_size.vdb", 0.1, nan_size), "sonarmap_voxel_size_m is nan"));
    VdbMetadata no_sensor = meta;
    no_sensor.sensor.width = 0;
    EXPECT_TRUE(refused(written("sensor.vdb", 0.1, no_sensor), "sensor model"));
    ASSERT_EQ(std::system(("rm -rf " + dir).c_str()), 0);
}

TEST(SonarVolume, BadArgumentsGiveClearErrors) {
    VolumeConfig config;
    for (double v : {0.0, -0.1, std::nan("")}) {
        config.voxel_size_m = v;
        const Result<SonarVolume> bad =
            SonarVolume::Create(config, SensorModel::Sonar3D15Navigation());
        ASSERT_FALSE(bad.ok());
        EXPECT_NE(bad.status().message().find("voxel size"), std::string::npos);
    }
    // Eq. 2c's angles: full before none, within 0 .. 90 deg, no NaN.
    for (const auto& [full, none] : {std::pair{75.0, 50.0}, {50.0, 95.0}, {std::nan(""), 75.0}}) {
        VolumeConfig angles;
        angles.silent_full_deg = full;
        angles.silent_none_deg = none;
        const Result<SonarVolume> bad =
            SonarVolume::Create(angles, SensorModel::Sonar3D15Navigation());
        ASSERT_FALSE(bad.ok()) << full << " / " << none;
        EXPECT_NE(bad.status().message().find("silence incidence"), std::string::npos);
    }
    SonarVolume volume = MakeVolume();
    Scan scan;
    scan.index = 7;
    const Result<ScanStats> empty = volume.Integrate(scan, Eigen::Isometry3d::Identity());
    ASSERT_FALSE(empty.ok());
    EXPECT_NE(empty.status().message().find("scan 7: empty scan"), std::string::npos);
    scan.range = RangeImage(256, 64);
    Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
    nan_pose.translation().x() = std::nan("");
    const Result<ScanStats> bad_pose = volume.Integrate(scan, nan_pose);
    ASSERT_FALSE(bad_pose.ok());
    EXPECT_NE(bad_pose.status().message().find("pose"), std::string::npos);
    // Finite, but past what the grid's 32-bit voxel index reaches (2^30 voxels, 107 000 km
    // at 0.10 m): refused by name, where the scan used to vanish from the map unsaid.
    Eigen::Isometry3d far_pose = Eigen::Isometry3d::Identity();
    far_pose.translation() = Eigen::Vector3d(3.0, 1e9, -2.0);
    const Result<ScanStats> far = volume.Integrate(scan, far_pose);
    ASSERT_FALSE(far.ok());
    EXPECT_NE(far.status().message().find("scan 7: pose at (3, 1e+09, -2) m is beyond the "
                                          "volume's reach"),
              std::string::npos)
        << far.status().message();
    EXPECT_EQ(volume.Stats().scans, 0u);
    Eigen::Isometry3d distant = Eigen::Isometry3d::Identity();
    distant.translation().x() = 1e6;  // 1000 km out is still a place
    ASSERT_TRUE(volume.Integrate(scan, distant, 3).ok());
    EXPECT_NE(volume.MoveSubmap(3, far_pose).message().find("submap 3: pose at"),
              std::string::npos);
    scan.range = RangeImage(10, 10);
    EXPECT_FALSE(volume.Integrate(scan, Eigen::Isometry3d::Identity()).ok());
    EXPECT_EQ(volume.Stats().scans, 1u);
}

}  // namespace
}  // namespace sonarmap::volume
