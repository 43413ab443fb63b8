// The dive pictures: Eq. (4) on a hand-made pair, the files of a small mapped "cave" read and
// rendered, and every kind of bad folder refused with a message that names the file.
#include "render/dive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "io/ply.hpp"
#include "io/tum.hpp"
#include "tests/io/test_util.hpp"
#include "tests/render/test_meshes.hpp"

namespace sonarmap::render {
namespace {

using io::testing::HasText;
using io::testing::TempDir;
using io::testing::WriteBytes;

Eigen::Isometry3d Pose(const Eigen::Vector3d& t, double yaw_rad = 0.0) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = t;
    return T;
}

// Truth: 1 m/s east for 10 s. Estimate: the same path drifting north by 0.1 m/s, expressed in
// another world frame (turned 90 degrees, shifted).
void MakePair(Trajectory* truth, Trajectory* estimate) {
    const Eigen::Isometry3d T_est_gt = Pose({5, -3, 2}, M_PI / 2);
    for (int i = 0; i <= 10; ++i) {
        const double t = i;
        ASSERT_TRUE(truth->Append(t, Pose({t, 0, -1})).ok());
        ASSERT_TRUE(estimate->Append(t, T_est_gt * Pose({t, 0.1 * t, -1})).ok());
    }
}

TEST(AnchoredError, MatchesAHandComputedDrift) {
    Trajectory truth, estimate;
    MakePair(&truth, &estimate);
    const Result<ErrorProfile> error = AnchoredError(estimate, truth);
    ASSERT_TRUE(error.ok()) << error.status().ToString();
    ASSERT_EQ(error->error_m.size(), 11u);
    for (size_t i = 0; i <= 10; ++i) {
        EXPECT_NEAR(error->distance_m[i], static_cast<double>(i), 1e-9);  // along the truth
        EXPECT_NEAR(error->error_m[i], 0.1 * i, 1e-9);                    // Eq. (4)
        EXPECT_DOUBLE_EQ(error->stamp_s[i], static_cast<double>(i));
    }
    EXPECT_TRUE(error->T_est_gt.isApprox(Pose({5, -3, 2}, M_PI / 2), 1e-9));
}

TEST(AnchoredError, NeedsOverlappingStamps) {
    Trajectory truth, estimate;
    ASSERT_TRUE(truth.Append(0.0, Pose({0, 0, 0})).ok());
    ASSERT_TRUE(truth.Append(1.0, Pose({1, 0, 0})).ok());
    ASSERT_TRUE(estimate.Append(5.0, Pose({0, 0, 0})).ok());
    ASSERT_TRUE(estimate.Append(6.0, Pose({1, 0, 0})).ok());
    const Result<ErrorProfile> error = AnchoredError(estimate, truth);
    EXPECT_EQ(error.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_TRUE(HasText(error.status().message(), "right dataset"));
}

// A mapped "tunnel": a room 20 x 4 x 3 m facing inwards with a confidence attribute, swum
// through and back, one accepted and one rejected loop closure.
void WriteDive(const std::string& dir, bool with_mesh = true) {
    if (with_mesh) {
        TriangleMesh mesh = testing::Box({0, 0, -3}, {20, 4, 0}, true);
        for (size_t i = 0; i < mesh.vertices.size(); ++i) {
            mesh.vertex_attributes["confidence"].push_back(static_cast<float>(i) / 7.0f);
        }
        ASSERT_TRUE(io::WritePlyMesh(dir + "/mesh.ply", mesh).ok());
    }
    Trajectory trajectory, odometry;
    for (int i = 0; i <= 40; ++i) {
        const double x = i <= 20 ? 1.0 + 0.9 * i : 1.0 + 0.9 * (40 - i);
        const double y = i <= 20 ? 1.5 : 2.5;
        ASSERT_TRUE(trajectory.Append(0.5 * i, Pose({x, y, -1.5})).ok());
        ASSERT_TRUE(odometry.Append(0.5 * i, Pose({x, y + 0.01 * i, -1.5})).ok());
    }
    ASSERT_TRUE(io::WriteTum(dir + "/trajectory.tum", trajectory).ok());
    ASSERT_TRUE(io::WriteTum(dir + "/odometry.tum", odometry).ok());
    WriteBytes(dir + "/keyframes.csv",
               "index,timestamp_s,tx,ty,tz,qx,qy,qz,qw\n"
               "0,0,1,1.5,-1.5,0,0,0,1\n"
               "10,5,10,1.5,-1.5,0,0,0,1\n"
               "30,15,10,2.5,-1.5,0,0,0,1\n"
               "40,20,1,2.5,-1.5,0,0,0,1\n");
    WriteBytes(dir + "/loops.csv",
               "query,target,query_scan,target_scan,distance_m,accepted,reason,inlier_ratio,"
               "overlap,constraint_ratio,iterations,tx,ty,tz,qx,qy,qz,qw\n"
               "2,1,30,10,1,1,ok,0.9,0.8,1,5,0,1,0,0,0,0,1\n"
               "3,0,40,0,1,0,overlap too low,0.1,0.1,1,5,0,1,0,0,0,0,1\n");
}

TEST(Dive, LoadsAMappedFolder) {
    TempDir dir;
    WriteDive(dir.path());
    const Result<DiveInputs> inputs = LoadDive(dir.path(), "");
    ASSERT_TRUE(inputs.ok()) << inputs.status().ToString();
    ASSERT_TRUE(inputs->mesh.has_value());
    EXPECT_EQ(inputs->mesh->triangles.size(), 12u);
    EXPECT_EQ(inputs->estimate.size(), 41u);
    EXPECT_EQ(inputs->estimate_name, "optimised");
    ASSERT_TRUE(inputs->odometry.has_value());
    EXPECT_FALSE(inputs->truth.has_value());
    ASSERT_EQ(inputs->loops.size(), 1u);  // the rejected row is left out
    EXPECT_EQ(inputs->loops[0].query, 2u);
    EXPECT_EQ(inputs->loops[0].target, 1u);
    EXPECT_DOUBLE_EQ(inputs->loops[0].stamp_query_s, 15.0);
    EXPECT_TRUE(inputs->loops[0].p_query_world.isApprox(Eigen::Vector3d(10, 2.5, -1.5)));
    EXPECT_TRUE(inputs->loops[0].p_target_world.isApprox(Eigen::Vector3d(10, 1.5, -1.5)));
    EXPECT_TRUE(inputs->notes.empty());
}

TEST(Dive, WritesPicturesOfTheRequestedSize) {
    TempDir dir;
    WriteDive(dir.path());
    Result<DiveInputs> inputs = LoadDive(dir.path(), "");
    ASSERT_TRUE(inputs.ok());
    // The truth: the estimate shifted by 5 m and turned (Eq. (4) anchors it back).
    Trajectory truth;
    for (const StampedPose& p : inputs->estimate.poses()) {
        ASSERT_TRUE(truth.Append(p.stamp_s, Pose({5, 5, 0}, 0.3) * p.pose).ok());
    }
    inputs->truth = truth;
    DiveRenderOptions options;
    options.size = {320, 240};
    options.color_by = ColorBy::kConfidence;
    const Result<DiveRenderSummary> summary = RenderDive(*inputs, options, dir.path());
    ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    ASSERT_EQ(summary->files.size(), 3u);
    for (const char* name : {"render_top.png", "render_perspective.png", "render_error.png"}) {
        const Result<Image> image = ReadPng(dir.File(name));
        ASSERT_TRUE(image.ok()) << name << ": " << image.status().ToString();
        EXPECT_EQ(image->width(), 320) << name;
        EXPECT_EQ(image->height(), 240) << name;
    }
    EXPECT_GT(summary->mesh_pixels_top, 10000u);   // of 640 x 480 supersampled pixels
    EXPECT_NEAR(summary->max_error_m, 0.0, 1e-6);  // the truth is the estimate, anchored
}

TEST(Dive, WithoutAMeshDrawsTheTrajectoryOnly) {
    TempDir dir;
    WriteDive(dir.path(), /*with_mesh=*/false);
    const Result<DiveInputs> inputs = LoadDive(dir.path(), "");
    ASSERT_TRUE(inputs.ok());
    EXPECT_FALSE(inputs->mesh.has_value());
    ASSERT_EQ(inputs->notes.size(), 1u);
    EXPECT_TRUE(HasText(inputs->notes[0], "no mesh.ply"));
    DiveRenderOptions options;
    options.size = {200, 150};
    const Result<DiveRenderSummary> summary = RenderDive(*inputs, options, dir.path());
    ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    EXPECT_EQ(summary->files.size(), 2u);  // no truth: no error plot
    EXPECT_EQ(summary->mesh_pixels_top, 0u);
    EXPECT_TRUE(ReadPng(dir.File("render_top.png")).ok());
}

TEST(Dive, RefusesBadFoldersWithClearMessages) {
    TempDir dir;
    EXPECT_EQ(LoadDive(dir.File("missing"), "").status().code(), ErrorCode::kNotFound);
    const Result<DiveInputs> empty = LoadDive(dir.path(), "");
    EXPECT_EQ(empty.status().code(), ErrorCode::kNotFound);
    EXPECT_TRUE(HasText(empty.status().message(), "neither trajectory.tum nor odometry.tum"));

    WriteDive(dir.path());
    WriteBytes(dir.File("trajectory.tum"), "# nothing\n");
    EXPECT_TRUE(HasText(LoadDive(dir.path(), "").status().message(), "has no poses"));
    WriteBytes(dir.File("trajectory.tum"), "0 1 2 nan 0 0 0 1\n");
    EXPECT_TRUE(HasText(LoadDive(dir.path(), "").status().message(), "trajectory.tum"));

    WriteDive(dir.path());
    ASSERT_TRUE(io::WritePlyMesh(dir.File("mesh.ply"), TriangleMesh()).ok());
    const Result<DiveInputs> no_triangles = LoadDive(dir.path(), "");
    EXPECT_TRUE(HasText(no_triangles.status().message(), "mesh.ply: has no triangles"));
    WriteBytes(dir.File("mesh.ply"),
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
               "end_header\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n");
    const Result<DiveInputs> nan_mesh = LoadDive(dir.path(), "");
    EXPECT_FALSE(nan_mesh.ok());
    EXPECT_TRUE(HasText(nan_mesh.status().message(), "mesh.ply"));
    EXPECT_TRUE(HasText(nan_mesh.status().message(), "finite"));

    WriteDive(dir.path());
    WriteBytes(dir.File("loops.csv"),
               "query,target,accepted\n"
               "9,0,1\n");
    const Result<DiveInputs> bad_loop = LoadDive(dir.path(), "");
    EXPECT_EQ(bad_loop.status().code(), ErrorCode::kParseError);
    EXPECT_TRUE(HasText(bad_loop.status().message(), "loops.csv:2"));

    WriteDive(dir.path());
    const Result<DiveInputs> no_truth = LoadDive(dir.path(), dir.File("no_dataset"));
    EXPECT_FALSE(no_truth.ok());
    EXPECT_TRUE(HasText(no_truth.status().message(), "no_dataset"));
}

TEST(Dive, RefusesBadOptions) {
    TempDir dir;
    WriteDive(dir.path());
    Result<DiveInputs> inputs = LoadDive(dir.path(), "");
    ASSERT_TRUE(inputs.ok());
    DiveRenderOptions options;
    options.size = {10, 4000};
    EXPECT_TRUE(
        HasText(RenderDive(*inputs, options, dir.path()).status().message(), "out of range"));
    options = DiveRenderOptions();
    options.size = {200, 150};
    options.perspective_elevation_deg = 95.0;
    EXPECT_FALSE(RenderDive(*inputs, options, dir.path()).ok());
    options = DiveRenderOptions();
    options.size = {200, 150};
    EXPECT_EQ(RenderDive(*inputs, options, dir.File("nowhere")).status().code(),
              ErrorCode::kNotFound);
    // Colour by confidence needs the property.
    inputs->mesh->vertex_attributes.clear();
    options.color_by = ColorBy::kConfidence;
    EXPECT_TRUE(HasText(RenderDive(*inputs, options, dir.path()).status().message(), "confidence"));
}

}  // namespace
}  // namespace sonarmap::render
