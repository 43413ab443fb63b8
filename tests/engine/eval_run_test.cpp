// `sonarmap eval` from its files (engine/eval_run.hpp): a hand-made dataset and output folder
// whose every figure is known, and the hostile inputs the command must survive with a message.
//
// The scene (ground-truth world, z up): two true walls, the planes x = +3 and x = -3. Five
// scans from (0, y, z) on a zigzag, scans 0-3 looking along +x, scan 4 along -x. Pixels in the
// left half of the image (px < 128) are direct echoes of the wall; the right half are ghosts at
// |x| = 6 (rows py < 32) or |x| = 9 (the rest). The "map" is a wall at x = 3.1 (a 3 x 3 grid of
// vertices) and a ghost wall at x = 6 (4 vertices), written in an estimate world that is the
// true one moved by a rigid G. With the default strides (every 4th scan: 0 and 4; every 2nd
// pixel: 64 x 32 per half image):
//   accuracy     9 vertices 0.1 m off, 4 capped at 2 m: mean 8.9 / 13, median 0.1, p95 2
//   completeness scan 0's 2048 direct points are 0.1 m from the map, scan 4's 2048 are 6 m
//                away: 0.5
//   ghosts       4096 ghost points, 3 m or more from the truth; scan 0's 1024 at x = 6 lie on
//                the map's ghost wall: survival 0.25
#include "engine/eval_run.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/dataset.hpp"
#include "io/ply.hpp"
#include "io/tum.hpp"

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

fs::path TempDir(const std::string& name) {
    return fs::temp_directory_path() /
           ("sonarmap_eval_test_" + name + "_" + std::to_string(::getpid()));
}

void WriteText(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

std::string ReadText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// A rectangle in the plane x = `x` over y, z in [-half, half], as an n x n vertex grid.
void AddWall(double x, double half, int n, TriangleMesh* mesh) {
    const int base = static_cast<int>(mesh->vertices.size());
    for (int a = 0; a < n; ++a) {
        for (int b = 0; b < n; ++b) {
            const double y = -half + 2 * half * a / (n - 1), z = -half + 2 * half * b / (n - 1);
            mesh->vertices.emplace_back(x, y, z);
        }
    }
    for (int a = 0; a + 1 < n; ++a) {
        for (int b = 0; b + 1 < n; ++b) {
            const int v = base + a * n + b;
            mesh->triangles.emplace_back(v, v + n, v + 1);
            mesh->triangles.emplace_back(v + 1, v + n, v + n + 1);
        }
    }
}

Eigen::Isometry3d TruePose(int i, bool straight) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const Eigen::Matrix3d forward = Eigen::Vector3d(1, -1, -1).asDiagonal();  // level, along +x
    T.linear() =
        i < 4 ? forward : Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()) * forward;  // along -x
    T.translation() = Eigen::Vector3d(0.0, i, straight ? 0.0 : 0.5 * (i % 2));
    return T;
}

Eigen::Isometry3d G() {  // true world -> estimate world
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(10.0, -4.0, -5.0);
    return T;
}

// The dataset of the file comment; without the true mesh and labels when `simulated` is false.
void WriteDataset(const fs::path& dir, bool simulated, bool straight) {
    const SensorModel sensor;
    Result<io::DatasetWriter> writer = io::DatasetWriter::Create(dir.string(), sensor);
    ASSERT_TRUE(writer.ok()) << writer.status().ToString();
    Trajectory truth;
    for (int i = 0; i < 5; ++i) {
        const Eigen::Isometry3d T = TruePose(i, straight);
        const double sign = i < 4 ? 1.0 : -1.0;  // which wall the scan looks at
        Scan scan;
        scan.index = i;
        scan.stamp_s = 0.2 * i;
        scan.range = RangeImage(sensor.width, sensor.height);
        ByteImage labels(sensor.width, sensor.height);
        for (int py = 0; py < sensor.height; ++py) {
            for (int px = 0; px < sensor.width; ++px) {
                const bool direct = px < sensor.width / 2;
                const double wall_x = direct ? 3.0 : py < sensor.height / 2 ? 6.0 : 9.0;
                const Eigen::Vector3d d_world = T.linear() * sensor.Direction(px, py);
                scan.range.at(px, py) = static_cast<float>(sign * wall_x / d_world.x());
                labels.at(px, py) = static_cast<std::uint8_t>(direct ? PixelLabel::kDirect
                                                                     : PixelLabel::kMultipath);
            }
        }
        ASSERT_TRUE(writer->AddScan(scan, simulated ? &labels : nullptr).ok());
        ASSERT_TRUE(truth.Append(scan.stamp_s, T).ok());
    }
    writer->SetGroundTruth(truth);
    if (simulated) {
        TriangleMesh walls;
        AddWall(3.0, 30.0, 2, &walls);
        AddWall(-3.0, 30.0, 2, &walls);
        writer->SetGroundTruthMesh(walls);
    }
    ASSERT_TRUE(writer->Finish().ok());
}

// The run's output folder: the true poses and the map moved into the estimate world by G.
void WriteRun(const fs::path& dir, bool with_mesh, const std::string& tum_name = "trajectory.tum",
              bool straight = false) {
    fs::create_directories(dir);
    Trajectory estimate;
    for (int i = 0; i < 5; ++i)
        ASSERT_TRUE(estimate.Append(0.2 * i, G() * TruePose(i, straight)).ok());
    ASSERT_TRUE(io::WriteTum((dir / tum_name).string(), estimate).ok());
    if (!with_mesh) return;
    TriangleMesh map;
    AddWall(3.1, 20.0, 3, &map);
    AddWall(6.0, 20.0, 2, &map);
    for (Eigen::Vector3f& v : map.vertices) v = (G() * v.cast<double>()).cast<float>();
    ASSERT_TRUE(io::WritePlyMesh((dir / "mesh.ply").string(), map).ok());
}

// The z RMSE of an estimate = G * truth: the tilt of G moves the heights (docs/metrics.md).
double ExpectedZRmse(bool straight) {
    double z2 = 0.0;
    const Eigen::Vector3d p0 = TruePose(0, straight).translation();
    for (int i = 0; i < 5; ++i) {
        const Eigen::Vector3d d = TruePose(i, straight).translation() - p0;
        const double dz = (G().linear() * d).z() - d.z();
        z2 += dz * dz;
    }
    return std::sqrt(z2 / 5);
}

class EvalRunTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        root_ = new fs::path(TempDir("root"));
        fs::remove_all(*root_);
        WriteDataset(*root_ / "dataset", true, false);
        WriteDataset(*root_ / "real", false, false);
        WriteDataset(*root_ / "straight", true, true);
    }
    static void TearDownTestSuite() {
        fs::remove_all(*root_);
        delete root_;
    }
    static std::string Dataset() { return (*root_ / "dataset").string(); }
    static fs::path Out(const std::string& name) { return *root_ / name; }

    static fs::path* root_;
};
fs::path* EvalRunTest::root_ = nullptr;

TEST_F(EvalRunTest, HandMadeRunGivesTheKnownFiguresInEvalJson) {
    const fs::path out = Out("run");
    WriteRun(out, true);
    const Result<EvalReport> report = EvaluateRun(out.string(), Dataset());
    ASSERT_TRUE(report.ok()) << report.status().ToString();
    ASSERT_TRUE(WriteEvalJson((out / "eval.json").string(), *report).ok());
    const nlohmann::json j = nlohmann::json::parse(ReadText(out / "eval.json"));

    EXPECT_EQ(j["format"], "sonarmap-eval");
    EXPECT_EQ(j["estimate"]["file"], (out / "trajectory.tum").string());
    EXPECT_EQ(j["matching"]["matched_poses"], 5);
    const auto& t = j["trajectory"];
    EXPECT_NEAR(t["path_length_m"].get<double>(), 4.0 * std::sqrt(1.25), 1e-9);
    EXPECT_NEAR(t["ate_rmse_m"].get<double>(), 0.0, 1e-6);
    EXPECT_NEAR(t["ate_anchored_rmse_m"].get<double>(), 0.0, 1e-6);
    EXPECT_NEAR(t["end_point_error_m"].get<double>(), 0.0, 1e-6);
    EXPECT_NEAR(t["z_rmse_m"].get<double>(), ExpectedZRmse(false), 1e-6);
    EXPECT_GT(ExpectedZRmse(false), 0.01);
    EXPECT_TRUE(t["rte_percent"].is_null());  // the path is shorter than 10 m
    EXPECT_EQ(t["rte_segments"], 0);

    ASSERT_TRUE(j["mesh_evaluated"].get<bool>());
    const auto& m = j["mesh"];
    EXPECT_EQ(m["alignment"], "se3");
    EXPECT_EQ(m["vertices"], 13);
    EXPECT_EQ(m["scans"], 5);
    EXPECT_NEAR(m["accuracy"]["mean_m"].get<double>(), (9 * 0.1 + 4 * 2.0) / 13, 1e-4);
    EXPECT_NEAR(m["accuracy"]["median_m"].get<double>(), 0.1, 1e-4);
    EXPECT_NEAR(m["accuracy"]["p95_m"].get<double>(), 2.0, 1e-4);
    EXPECT_EQ(m["completeness"]["true_points"], 4096);
    EXPECT_NEAR(m["completeness"]["ratio"].get<double>(), 0.5, 1e-12);
    EXPECT_EQ(m["ghost_survival"]["ghost_points"], 4096);
    EXPECT_NEAR(m["ghost_survival"]["ratio"].get<double>(), 0.25, 1e-12);

    // The alignment that moved the mesh is G^-1 (tx ty tz of the JSON).
    const Eigen::Vector3d t_inv = G().inverse().translation();
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(m["T_truth_estimate"]["tx_ty_tz"][k].get<double>(), t_inv[k], 1e-6);
    }
}

TEST_F(EvalRunTest, MeshAlignmentChoicesAgreeWhenTheyShould) {
    const fs::path out = Out("align");
    WriteRun(out, true);
    EvalOptions anchored;
    anchored.mesh_alignment = MeshAlignment::kAnchored;
    const Result<EvalReport> a = EvaluateRun(out.string(), Dataset(), anchored);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    EXPECT_NEAR(a->mesh->completeness, 0.5, 1e-12);
    EXPECT_NEAR(a->mesh->ghost_survival, 0.25, 1e-12);

    // Taken as already in the true world, the map is turned 90 deg and 10 m off: every vertex is
    // beyond the cap, and only the true points where its walls happen to cross the true ones
    // are covered.
    EvalOptions none;
    none.mesh_alignment = MeshAlignment::kNone;
    const Result<EvalReport> n = EvaluateRun(out.string(), Dataset(), none);
    ASSERT_TRUE(n.ok()) << n.status().ToString();
    EXPECT_NEAR(n->mesh->mean_distance_m, 2.0, 1e-6);
    EXPECT_LT(n->mesh->completeness, 0.25);
    EXPECT_LT(n->mesh->ghost_survival, 0.25);
}

// report.json says the run mapped only the first scan: scan 4 (the unmapped wall) is not held
// against the map, so completeness is 1 and ghost survival 1024 / 2048.
TEST_F(EvalRunTest, ScoresOnlyTheScansTheRunMapped) {
    const fs::path out = Out("first_scan");
    WriteRun(out, true);
    WriteText(out / "report.json", "{\"scans\": 1}\n");
    const Result<EvalReport> r = EvaluateRun(out.string(), Dataset());
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->mesh_scans, 1u);
    EXPECT_EQ(r->mesh->direct_points, 2048u);
    EXPECT_NEAR(r->mesh->completeness, 1.0, 1e-12);
    EXPECT_NEAR(r->mesh->ghost_survival, 0.5, 1e-12);

    WriteText(out / "report.json", "{\"scans\": 1");  // truncated: all scans, and a note
    const Result<EvalReport> t = EvaluateRun(out.string(), Dataset());
    ASSERT_TRUE(t.ok()) << t.status().ToString();
    EXPECT_EQ(t->mesh_scans, 5u);
    EXPECT_NE(t->mesh_note.find("report.json is not readable JSON"), std::string::npos);
}

TEST_F(EvalRunTest, StraightPathFallsBackToTheAnchoredMeshAlignment) {
    const fs::path out = Out("straight_run");
    WriteRun(out, true, "trajectory.tum", true);
    const Result<EvalReport> r = EvaluateRun(out.string(), (*root_ / "straight").string());
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->mesh_alignment, MeshAlignment::kAnchored);
    EXPECT_NE(r->mesh_note.find("straight"), std::string::npos) << r->mesh_note;
    ASSERT_TRUE(r->mesh);
    EXPECT_NEAR(r->mesh->completeness, 0.5, 1e-12);
    EXPECT_NEAR(r->mesh->median_distance_m, 0.1, 1e-4);
}

TEST_F(EvalRunTest, WithoutAMeshOnlyTheTrajectoryIsScoredAndTheJsonSaysSo) {
    const fs::path out = Out("odometry_only");
    WriteRun(out, false, "odometry.tum");
    const Result<EvalReport> r = EvaluateRun(out.string(), Dataset());
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->estimate_file, (out / "odometry.tum").string());
    const nlohmann::json j = nlohmann::json::parse(EvalReportJsonText(*r));
    EXPECT_FALSE(j["mesh_evaluated"].get<bool>());
    EXPECT_TRUE(j["mesh"].is_null());
    EXPECT_NE(j["mesh_note"].get<std::string>().find("mesh.ply not found"), std::string::npos);
    EXPECT_NEAR(j["trajectory"]["ate_rmse_m"].get<double>(), 0.0, 1e-6);

    // A dataset without the true mesh scores the trajectory too.
    const Result<EvalReport> real = EvaluateRun(out.string(), (*root_ / "real").string());
    ASSERT_TRUE(real.ok()) << real.status().ToString();
    EXPECT_FALSE(real->mesh);
}

// Each bad input is an error whose message names the file at fault.
void ExpectError(const Result<EvalReport>& r, const std::string& part) {
    ASSERT_FALSE(r.ok()) << "expected an error mentioning " << part;
    EXPECT_NE(r.status().message().find(part), std::string::npos) << r.status().ToString();
}

// loops.csv of a map folder: one accepted loop 4 -> 0 written `shift_m` off the truth along the
// target's x, and a rejected candidate (which does not count).
void WriteLoops(const fs::path& dir, double shift_m) {
    Eigen::Isometry3d T = TruePose(0, false).inverse() * TruePose(4, false);
    T.translation().x() += shift_m;
    const Eigen::Quaterniond q(T.rotation());
    std::string row = "4,0,4,0,1.0,1,accepted,0.9,0.9,0.1,10";
    for (double v : {T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(),
                     q.z(), q.w()}) {
        row += "," + std::to_string(v);
    }
    WriteText(dir / "loops.csv",
              "query,target,query_scan,target_scan,distance_m,accepted,reason,inlier_ratio,"
              "overlap,constraint_ratio,iterations,tx,ty,tz,qx,qy,qz,qw\n" +
                  row + "\n3,0,3,0,1.0,0,overlap,0.1,0.1,0.1,5,0,0,0,0,0,0,1\n");
}

TEST_F(EvalRunTest, AcceptedLoopsAreScoredAgainstTheTruthIntoEvalJson) {
    const fs::path out = Out("with_loops");
    WriteRun(out, false);
    const Result<EvalReport> none = EvaluateRun(out.string(), Dataset());
    ASSERT_TRUE(none.ok()) << none.status().ToString();
    EXPECT_FALSE(none->loops);  // no loops.csv: no loop figures, and eval.json says null
    EXPECT_TRUE(nlohmann::json::parse(EvalReportJsonText(*none))["loops"].is_null());

    WriteLoops(out, 0.6);  // more than 0.5 m off: false
    const Result<EvalReport> r = EvaluateRun(out.string(), Dataset());
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_TRUE(r->loops);
    const nlohmann::json j = nlohmann::json::parse(EvalReportJsonText(*r))["loops"];
    EXPECT_EQ(j["candidates"].get<int>(), 2);
    EXPECT_EQ(j["accepted"].get<int>(), 1);
    EXPECT_EQ(j["false"].get<int>(), 1);
    EXPECT_NEAR(j["max_translation_error_m"].get<double>(), 0.6, 1e-4);
    EXPECT_EQ(j["file"].get<std::string>(), (out / "loops.csv").string());

    WriteLoops(out, 0.2);  // within the rule: a true loop
    const Result<EvalReport> good = EvaluateRun(out.string(), Dataset());
    ASSERT_TRUE(good.ok()) << good.status().ToString();
    EXPECT_EQ(good->loops->false_loops, 0u);

    // A malformed loops.csv fails the evaluation with its line, not a silent skip.
    WriteText(out / "loops.csv",
              "query,target,query_scan,target_scan,distance_m,accepted,reason,inlier_ratio,"
              "overlap,constraint_ratio,iterations,tx,ty,tz,qx,qy,qz,qw\n"
              "4,0,9,0,1.0,1,accepted,0.9,0.9,0.1,10,0,0,0,0,0,0,1\n");
    ExpectError(EvaluateRun(out.string(), Dataset()), "loops.csv:2:");
}

TEST_F(EvalRunTest, HostileInputsAreClearErrors) {
    const fs::path out = Out("hostile");
    WriteRun(out, false);
    const std::string tum = (out / "trajectory.tum").string();
    const std::string good = ReadText(tum);

    // Cut inside the last line (line 6: a header and 5 poses), as a crash mid-write would.
    const size_t last_line = good.rfind('\n', good.size() - 2) + 1;
    WriteText(tum, good.substr(0, last_line) + "0.8 1.25 -3");
    ExpectError(EvaluateRun(out.string(), Dataset()), tum + ":6: expected 8 columns");

    WriteText(tum, good + "1.0 nan 0 0 0 0 0 1\n");
    ExpectError(EvaluateRun(out.string(), Dataset()), "is not a finite number");

    WriteText(tum, "# timestamp tx ty tz qx qy qz qw\n");
    ExpectError(EvaluateRun(out.string(), Dataset()), tum + ": no poses");

    WriteText(tum, "100 0 0 0 0 0 0 1\n100.2 1 0 0 0 0 0 1\n100.4 2 0 0 0 0 0 1\n");
    ExpectError(EvaluateRun(out.string(), Dataset()), "only 0 poses");
    ExpectError(EvaluateRun(out.string(), Dataset()), "groundtruth.tum");

    ExpectError(EvaluateRun((*root_ / "nowhere").string(), Dataset()), "nowhere");
    ExpectError(EvaluateRun(out.string(), (*root_ / "no_dataset").string()), "no_dataset");
    fs::remove(tum);
    ExpectError(EvaluateRun(out.string(), Dataset()), "neither trajectory.tum nor odometry.tum");
    EvalOptions named;
    named.trajectory = (out / "missing.tum").string();
    ExpectError(EvaluateRun(out.string(), Dataset(), named), "missing.tum");

    // A mesh against a dataset with no true mesh: an error naming it, unless mesh is off.
    const fs::path with_mesh = Out("real_run");
    WriteRun(with_mesh, true);
    ExpectError(EvaluateRun(with_mesh.string(), (*root_ / "real").string()),
                "groundtruth_mesh.ply");
    EvalOptions no_mesh;
    no_mesh.mesh = false;
    EXPECT_TRUE(EvaluateRun(with_mesh.string(), (*root_ / "real").string(), no_mesh).ok());

    // A truncated mesh.
    const std::string ply = (with_mesh / "mesh.ply").string();
    const std::string bytes = ReadText(ply);
    WriteText(ply, bytes.substr(0, bytes.size() - 30));
    ExpectError(EvaluateRun(with_mesh.string(), Dataset()), "mesh.ply");
}

}  // namespace
}  // namespace sonarmap::engine
