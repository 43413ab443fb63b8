#include "engine/pipeline.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <nlohmann/json.hpp>

#include "engine/config_json.hpp"
#include "engine/dataset_run.hpp"
#include "engine/mesh_metrics.hpp"
#include "engine/trajectory_metrics.hpp"
#include "io/dataset.hpp"
#include "sim/simulate.hpp"

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
    return fs::temp_directory_path() /
           ("sonarmap_pipeline_test_" + name + "_" + std::to_string(::getpid()));
}

// A 60 m cave dive, in and back out (the way out revisits the way in), with VIO and depth.
class PipelineTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new fs::path(TempDir("cave"));
        fs::remove_all(*dir_);
        sim::SimulateOptions options;
        options.scene = "cave_loop";
        options.seed = 1;
        options.length_m = 60.0;
        ASSERT_TRUE(sim::Simulate(options, dir_->string()).ok());
        // Offline, once for the suite: the dataset loop behind `sonarmap map`, with the volume.
        const auto dataset = io::Dataset::Open(dir_->string());
        ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
        PipelineConfig config = FusionConfig(*dataset);
        config.volume = true;
        config.volume_config.voxel_size_m = 0.2;  // fast
        auto pipeline = Pipeline::Create(config);
        ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
        offline_ = new Pipeline(std::move(pipeline).value());
        log_ = new std::vector<std::string>;
        offline_->SetLogCallback([](LogLevel, const std::string& m) { log_->push_back(m); });
        ASSERT_TRUE(RunDataset(*dataset, offline_).ok());
        online_mesh_vertices_ = offline_->ExtractMesh().vertices.size();
        ASSERT_TRUE(offline_->Finish().ok());
    }
    static void TearDownTestSuite() {
        fs::remove_all(*dir_);
        delete dir_;
        delete offline_;
        delete log_;
    }
    static PipelineConfig FusionConfig(const io::Dataset& dataset) {
        PipelineConfig config;
        config.mode = MapMode::kFusion;
        config.depth = true;
        config.volume = false;  // the trajectory does not depend on the volume
        return ConfigForDataset(dataset, config);
    }
    // FusionConfig with the volume at 0.2 m (fast), stored and fused once at Finish() as by
    // `sonarmap map`.
    static PipelineConfig DeferredVolumeConfig(const io::Dataset& dataset) {
        PipelineConfig config = FusionConfig(dataset);
        config.volume = true;
        config.volume_config.voxel_size_m = 0.2;
        config.defer_volume = true;
        return config;
    }
    // The BackgroundGraphGivesTheSameTrajectoryLoopsAndMap test at one queue length, with or
    // without a CurrentPose() query after every scan.
    void ExpectBackgroundGraphLikeOffline(int queue, bool query_every_scan);

    static fs::path* dir_;
    static Pipeline* offline_;
    static std::vector<std::string>* log_;
    static size_t online_mesh_vertices_;  // before Finish()
};

fs::path* PipelineTest::dir_ = nullptr;
Pipeline* PipelineTest::offline_ = nullptr;
std::vector<std::string>* PipelineTest::log_ = nullptr;
size_t PipelineTest::online_mesh_vertices_ = 0;

// One sample of the live stream: what arrives when.
struct Event {
    double arrival_s = 0.0;
    enum Kind { kPrior, kDepth, kGyro, kScan } kind = kPrior;
    size_t index = 0;
};

TEST_F(PipelineTest, OnlineStreamGivesTheOfflineTrajectoryBitForBit) {
    const auto dataset = io::Dataset::Open(dir_->string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();

    ASSERT_NE(offline_, nullptr);
    const Pipeline& offline = *offline_;
    // Online (without the volume: the trajectory does not depend on it): every sensor delivers at
    // its own stamp, the sonar 0.1 s late (its processing), all merged in arrival order, as a
    // vehicle would call the pipeline.
    const auto priors = dataset->LoadPriorOdometry();
    const auto depth = dataset->LoadDepth();
    const auto gyro = dataset->LoadGyro();
    ASSERT_TRUE(priors.ok() && depth.ok() && gyro.ok());
    std::vector<Event> events;
    for (size_t i = 0; i < priors->size(); ++i) {
        events.push_back({(*priors)[i].stamp_s, Event::kPrior, i});
    }
    for (size_t i = 0; i < depth->size(); ++i) {
        events.push_back({(*depth)[i].stamp_s, Event::kDepth, i});
    }
    for (size_t i = 0; i < gyro->size(); ++i) {
        events.push_back({(*gyro)[i].stamp_s, Event::kGyro, i});
    }
    for (size_t i = 0; i < dataset->ScanCount(); ++i) {
        events.push_back({dataset->scans()[i].stamp_s + 0.1, Event::kScan, i});
    }
    std::stable_sort(events.begin(), events.end(),
                     [](const Event& a, const Event& b) { return a.arrival_s < b.arrival_s; });
    // With the volume deferred (PipelineConfig::defer_volume): nothing fused until Finish(),
    // then the map the offline pipeline has after its re-fusion at Finish().
    PipelineConfig online_config = DeferredVolumeConfig(*dataset);
    auto online = Pipeline::Create(online_config);
    ASSERT_TRUE(online.ok());
    int loops_seen = 0;
    for (const Event& e : events) {
        if (e.kind == Event::kPrior) {
            ASSERT_TRUE(
                online->PushPrior((*priors)[e.index].stamp_s, (*priors)[e.index].pose).ok());
        } else if (e.kind == Event::kDepth) {
            ASSERT_TRUE(
                online->PushDepth((*depth)[e.index].stamp_s, (*depth)[e.index].depth_m).ok());
        } else if (e.kind == Event::kGyro) {
            ASSERT_TRUE(
                online->PushGyro((*gyro)[e.index].stamp_s, (*gyro)[e.index].rate_rad_s).ok());
        } else {
            auto scan = dataset->LoadScan(e.index);
            ASSERT_TRUE(scan.ok());
            const auto step = online->PushScan(std::move(scan).value());
            ASSERT_TRUE(step.ok()) << step.status().ToString();
            EXPECT_EQ(step->scan_index, e.index);
            loops_seen += step->loops_accepted;
            // The pose reported now is the one CurrentPose() gives.
            EXPECT_TRUE(online->CurrentPose()->isApprox(step->T_world_sonar, 0.0));
        }
    }
    EXPECT_TRUE(online->ExtractMesh().vertices.empty()) << "deferred: nothing fused yet";
    ASSERT_TRUE(online->Finish().ok());
    ASSERT_EQ(offline.Summary().volume_rebuilds, 1u);
    const TriangleMesh offline_mesh = offline_->ExtractMesh();
    const TriangleMesh online_mesh = online->ExtractMesh();
    ASSERT_GT(offline_mesh.vertices.size(), 1000u);
    ASSERT_EQ(online_mesh.vertices.size(), offline_mesh.vertices.size());
    ASSERT_EQ(online_mesh.triangles.size(), offline_mesh.triangles.size());
    for (size_t i = 0; i < online_mesh.vertices.size(); ++i) {
        ASSERT_EQ(online_mesh.vertices[i], offline_mesh.vertices[i]) << "vertex " << i;
    }
    EXPECT_EQ(online->Summary().integrated_scans, offline.Summary().integrated_scans);
    // The dataset's VIO gaps are turned by its gyro, online as offline.
    EXPECT_GT(offline.Summary().odometry.gyro_scans, 0u);
    EXPECT_EQ(online->Summary().odometry.gyro_scans, offline.Summary().odometry.gyro_scans);

    EXPECT_GT(loops_seen, 0) << "the way out must close loops with the way in";
    EXPECT_EQ(online->Summary().loops_accepted, offline.Summary().loops_accepted);
    EXPECT_EQ(online->keyframes().size(), offline.keyframes().size());
    const Trajectory a = offline.CorrectedTrajectory();
    const Trajectory b = online->CorrectedTrajectory();
    ASSERT_EQ(a.size(), dataset->ScanCount());
    ASSERT_EQ(b.size(), a.size());
    double worst_m = 0.0;
    for (size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].stamp_s, b[i].stamp_s);
        worst_m =
            std::max(worst_m, (a[i].pose.matrix() - b[i].pose.matrix()).cwiseAbs().maxCoeff());
    }
    EXPECT_EQ(worst_m, 0.0) << "online and offline differ by up to " << worst_m;
    // The loops moved the trajectory: corrected and odometry differ somewhere.
    const Trajectory& odometry = online->OdometryTrajectory();
    EXPECT_GT(
        (odometry.poses().back().pose.translation() - b.poses().back().pose.translation()).norm(),
        1e-4);
}

TEST_F(PipelineTest, VolumeFollowsTheOptimisedKeyframesAndSaveWritesTheMapOutputs) {
    ASSERT_NE(offline_, nullptr);
    Pipeline* pipeline = offline_;
    const auto dataset = io::Dataset::Open(dir_->string());
    ASSERT_TRUE(dataset.ok());
    EXPECT_GT(online_mesh_vertices_, 0u) << "the online mesh is usable";
    const PipelineSummary summary = pipeline->Summary();
    ASSERT_GT(summary.loops_accepted, 0);
    // The loop stage's time splits into verification and the search around it.
    EXPECT_GT(summary.verify_s, 0.0);
    EXPECT_LE(summary.verify_s, summary.search_verify_s);
    EXPECT_EQ(summary.volume_rebuilds, 1u) << "moved once, at Finish()";
    EXPECT_EQ(summary.integrated_scans, dataset->ScanCount());
    EXPECT_FALSE(log_->empty()) << "accepted loops are logged";

    // Every submap sits at its keyframe's optimised pose.
    const volume::SonarVolume* volume = pipeline->volume();
    ASSERT_NE(volume, nullptr);
    const std::vector<Eigen::Isometry3d> keyframes = pipeline->KeyframePoses();
    ASSERT_EQ(volume->SubmapIds().size(), keyframes.size());
    for (const int id : volume->SubmapIds()) {
        const auto anchor = volume->SubmapPose(id);
        ASSERT_TRUE(anchor.ok());
        EXPECT_LE((anchor->translation() - keyframes[id].translation()).norm(), 0.1 * 0.2);
    }

    const fs::path out = TempDir("save");
    fs::remove_all(out);
    ASSERT_TRUE(pipeline->Save(out.string()).ok());
    for (const char* file : {"trajectory.tum", "odometry.tum", "keyframes.csv", "loops.csv",
                             "mesh.ply", "map.vdb", "report.json", "odometry_config.yaml"}) {
        EXPECT_TRUE(fs::exists(out / file)) << file;
    }
    std::ifstream report_file(out / "report.json");
    const nlohmann::json report = nlohmann::json::parse(report_file, nullptr, false);
    ASSERT_FALSE(report.is_discarded()) << "report.json parses";
    EXPECT_DOUBLE_EQ(report["timings_s"]["verification"].get<double>(), summary.verify_s);
    // The odometry's counts; Eq. (3c) levels sonar-only runs only, never this fusion one.
    EXPECT_EQ(report["odometry"]["registered"].get<size_t>(), summary.odometry.registered);
    EXPECT_EQ(report["odometry"]["vio_fallbacks"].get<size_t>(), summary.odometry.fallbacks);
    EXPECT_EQ(report["odometry"]["gyro_scans"].get<size_t>(), summary.odometry.gyro_scans);
    EXPECT_EQ(report["odometry"]["depth_levelings"].get<size_t>(), 0u);
    EXPECT_DOUBLE_EQ(report["odometry"]["final_vio_scale"].get<double>(),
                     summary.odometry.final_vio_scale);
    // The VIO's heading drift rate: not estimated by default (graph.vio_rotation_sigma_deg 0).
    EXPECT_EQ(summary.vio_yaw_rate_bias_rad_s, 0.0);
    EXPECT_DOUBLE_EQ(report["vio_yaw_rate_bias_deg_per_min"].get<double>(),
                     summary.vio_yaw_rate_bias_rad_s * 180.0 / M_PI * 60.0);
    // No span factors by default (graph.odometry_span_keyframes 0).
    EXPECT_EQ(summary.odometry_span_sigma_rad, 0.0);
    EXPECT_DOUBLE_EQ(report["odometry_span_sigma_deg"].get<double>(),
                     summary.odometry_span_sigma_rad * 180.0 / M_PI);
    EXPECT_DOUBLE_EQ(report["timings_s"]["loop_search"].get<double>(), summary.search_s());
    // The run's graph and loop closure settings, as a graph config would set them.
    EXPECT_EQ(report["config"]["graph"], GraphConfigJson(pipeline->config().graph));
    EXPECT_EQ(report["config"]["graph"]["loop_closure"]["submap_window"].get<int>(),
              pipeline->config().graph.loops.submap_window);
    EXPECT_EQ(report["config"]["voxel_size_m"].get<double>(),
              pipeline->config().volume_config.voxel_size_m);
    // The odometry's settings (the fusion run's, depth included) load back with --config.
    const frontend::OdometryConfig odometry = pipeline->config().EffectiveOdometry();
    EXPECT_EQ(report["config"]["odometry"], OdometryConfigJson(odometry));
    const Result<frontend::OdometryConfig> reloaded =
        frontend::LoadOdometryConfig((out / "odometry_config.yaml").string());
    ASSERT_TRUE(reloaded.ok()) << reloaded.status().ToString();
    EXPECT_EQ(frontend::OdometryConfigEntries(*reloaded),
              frontend::OdometryConfigEntries(odometry));

    // map.vdb left to finish after Save returns (as `sonarmap map` does): once waited for, it
    // holds the same map as the one Save waited for.
    const fs::path pending_out = TempDir("save_pending");
    fs::remove_all(pending_out);
    std::future<Status> map_vdb_written;
    ASSERT_TRUE(pipeline->Save(pending_out.string(), {}, &map_vdb_written).ok());
    ASSERT_TRUE(map_vdb_written.valid()) << "the volume is on: a map.vdb is being written";
    const Status written = map_vdb_written.get();
    ASSERT_TRUE(written.ok()) << written.ToString();
    const auto waited = volume::SonarVolume::Load((out / "map.vdb").string());
    const auto pending = volume::SonarVolume::Load((pending_out / "map.vdb").string());
    ASSERT_TRUE(waited.ok()) << waited.status().ToString();
    ASSERT_TRUE(pending.ok()) << pending.status().ToString();
    EXPECT_GT(waited->Stats().tsdf_voxels, 0u);
    EXPECT_EQ(pending->Stats().tsdf_voxels, waited->Stats().tsdf_voxels);
    EXPECT_EQ(pending->Stats().occupancy_leaves, waited->Stats().occupancy_leaves);
    EXPECT_EQ(pending->Stats().grid_memory_bytes, waited->Stats().grid_memory_bytes);
    EXPECT_EQ(fs::file_size(pending_out / "mesh.ply"), fs::file_size(out / "mesh.ply"));
    fs::remove_all(pending_out);
    fs::remove_all(out);
}

// PipelineConfig::volume_scan_stride: the odometry and the graph see every scan; the volume
// fuses each keyframe (the anchor of its submap) and every stride-th scan after it, and the map
// stays as accurate and nearly as complete as with every scan.
TEST_F(PipelineTest, VolumeScanStrideFusesTheKeyframesAndEveryNthScan) {
    ASSERT_NE(offline_, nullptr);
    const auto dataset = io::Dataset::Open(dir_->string());
    ASSERT_TRUE(dataset.ok());
    constexpr int kStride = 3;
    PipelineConfig config = DeferredVolumeConfig(*dataset);
    config.volume_scan_stride = kStride;
    auto strided = Pipeline::Create(config);
    ASSERT_TRUE(strided.ok()) << strided.status().ToString();
    ASSERT_TRUE(RunDataset(*dataset, &*strided).ok());
    ASSERT_TRUE(strided->Finish().ok());

    // The fused scans are exactly the keyframes and every kStride-th scan after each.
    const std::vector<frontend::Keyframe>& keyframes = strided->keyframes();
    ASSERT_FALSE(keyframes.empty());
    ASSERT_EQ(keyframes.front().scan_index, 0);
    size_t expected = 0;
    size_t k = 0;
    for (size_t i = 0; i < dataset->ScanCount(); ++i) {
        while (k + 1 < keyframes.size() && static_cast<size_t>(keyframes[k + 1].scan_index) <= i) {
            ++k;
        }
        if ((i - static_cast<size_t>(keyframes[k].scan_index)) % kStride == 0) ++expected;
    }
    const PipelineSummary summary = strided->Summary();
    EXPECT_EQ(summary.integrated_scans, expected);
    EXPECT_EQ(summary.integrated_scans + summary.strided_out_scans, dataset->ScanCount());
    EXPECT_LT(summary.integrated_scans, dataset->ScanCount() / 2);
    // Every keyframe still anchors its submap, at its optimised pose.
    const std::vector<Eigen::Isometry3d> poses = strided->KeyframePoses();
    ASSERT_EQ(strided->volume()->SubmapIds().size(), keyframes.size());
    for (const int id : strided->volume()->SubmapIds()) {
        const auto anchor = strided->volume()->SubmapPose(id);
        ASSERT_TRUE(anchor.ok());
        EXPECT_LE((anchor->translation() - poses[id].translation()).norm(), 0.1 * 0.2);
    }
    // The trajectory does not depend on the volume.
    EXPECT_EQ(strided->Summary().loops_accepted, offline_->Summary().loops_accepted);
    const Trajectory a = offline_->CorrectedTrajectory();
    const Trajectory b = strided->CorrectedTrajectory();
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(a[i].pose.isApprox(b[i].pose, 0.0));

    // The map against the truth (both meshes moved by the trajectory's SE(3) alignment), every
    // scan against every kStride-th.
    const auto truth = dataset->LoadGroundTruth();
    ASSERT_TRUE(truth.ok());
    const auto metrics = EvaluateTrajectory(a, *truth);
    ASSERT_TRUE(metrics.ok());
    const auto in_truth = [&](TriangleMesh mesh) {
        for (auto& v : mesh.vertices) {
            v = (metrics->T_truth_estimate_aligned * v.cast<double>()).cast<float>();
        }
        return mesh;
    };
    const auto all = EvaluateMesh(in_truth(offline_->ExtractMesh()), *dataset, *truth);
    const auto some = EvaluateMesh(in_truth(strided->ExtractMesh()), *dataset, *truth);
    ASSERT_TRUE(all.ok() && some.ok()) << all.status().ToString() << some.status().ToString();
    EXPECT_LE(some->mean_distance_m, all->mean_distance_m * 1.1 + 0.005);
    EXPECT_GE(some->completeness, all->completeness - 0.03);
}

// PipelineConfig::background_graph: the graph runs alongside the odometry, and the results are
// the ones of the pipeline without it, bit for bit, whether each keyframe waits for the previous
// keyframe's update (queue 1) or the graph may fall behind (the default queue). With a pose
// query after every scan, as an online caller makes, each keyframe's update has finished before
// the next scan comes: its submap's later scans must still be fused at its correction.
TEST_F(PipelineTest, BackgroundGraphGivesTheSameTrajectoryLoopsAndMap) {
    const int queue = PipelineConfig{}.background_graph_queue;
    for (const auto& [q, query] : {std::pair{1, false}, {queue, false}, {queue, true}}) {
        SCOPED_TRACE("background_graph_queue " + std::to_string(q) +
                     (query ? ", a query after every scan" : ""));
        ExpectBackgroundGraphLikeOffline(q, query);
    }
}

void PipelineTest::ExpectBackgroundGraphLikeOffline(int queue, bool query_every_scan) {
    ASSERT_NE(offline_, nullptr);
    const auto dataset = io::Dataset::Open(dir_->string());
    ASSERT_TRUE(dataset.ok());
    PipelineConfig config = DeferredVolumeConfig(*dataset);
    config.background_graph = true;
    config.background_graph_queue = queue;
    auto background = Pipeline::Create(config);
    ASSERT_TRUE(background.ok()) << background.status().ToString();
    std::vector<std::string> log;
    background->SetLogCallback([&log](LogLevel, const std::string& m) { log.push_back(m); });
    Pipeline* pipeline = &*background;
    ASSERT_TRUE(RunDataset(*dataset, pipeline, [&](size_t, size_t, const PipelineStep&) {
                    if (query_every_scan) {
                        EXPECT_TRUE(pipeline->CurrentPose().has_value());
                    }
                }).ok());
    // Mid-run queries wait for the updates queued.
    EXPECT_EQ(background->KeyframePoses().size(), background->keyframes().size());
    ASSERT_TRUE(background->Finish().ok());

    EXPECT_EQ(background->Summary().loops_accepted, offline_->Summary().loops_accepted);
    EXPECT_EQ(background->LoopCandidates().size(), offline_->LoopCandidates().size());
    EXPECT_EQ(log.size(), log_->size()) << "every accepted loop logged, on this thread";
    const Trajectory a = offline_->CorrectedTrajectory();
    const Trajectory b = background->CorrectedTrajectory();
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        ASSERT_TRUE(a[i].pose.isApprox(b[i].pose, 0.0)) << "scan " << i;
    }
    EXPECT_EQ(background->Summary().integrated_scans, offline_->Summary().integrated_scans);
    const TriangleMesh mesh_a = offline_->ExtractMesh();
    const TriangleMesh mesh_b = background->ExtractMesh();
    ASSERT_EQ(mesh_a.vertices.size(), mesh_b.vertices.size());
    for (size_t i = 0; i < mesh_a.vertices.size(); ++i) {
        ASSERT_EQ(mesh_a.vertices[i], mesh_b.vertices[i]) << "vertex " << i;
    }

    config.update_volume_on_loop = true;  // needs the graph on the caller's thread
    std::string why;
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("background_graph"), std::string::npos) << why;
    config.update_volume_on_loop = false;
    config.background_graph_queue = 0;
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("background_graph_queue"), std::string::npos) << why;
}

TEST(PipelineConfigTest, VolumeScanStrideBelowOneIsRefused) {
    PipelineConfig config;
    config.volume_scan_stride = 0;
    std::string why;
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("volume_scan_stride"), std::string::npos) << why;
    config.volume_scan_stride = 1;
    EXPECT_TRUE(config.IsValid(&why)) << why;
}

// A tiny synthetic stream for the error cases: a flat wall ahead.
Scan WallScan(double stamp_s, const SensorModel& sensor) {
    Scan scan;
    scan.stamp_s = stamp_s;
    scan.range = RangeImage(sensor.width, sensor.height);
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            const Eigen::Vector3d d = sensor.Direction(px, py);
            scan.range.at(px, py) = static_cast<float>(5.0 / d.x());
        }
    }
    return scan;
}

PipelineConfig SmallConfig() {
    PipelineConfig config;
    config.volume = false;
    return config;
}

TEST(PipelineErrorsTest, InvalidConfigurationIsRefusedBeforeAnyScan) {
    PipelineConfig config = SmallConfig();
    config.sensor.width = 0;
    auto pipeline = Pipeline::Create(config);
    ASSERT_FALSE(pipeline.ok());
    EXPECT_EQ(pipeline.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(pipeline.status().message().find("sensor"), std::string::npos);

    config = SmallConfig();
    config.graph.loops.min_keyframe_gap = 5;  // not above the submap window
    pipeline = Pipeline::Create(config);
    ASSERT_FALSE(pipeline.ok());
    EXPECT_NE(pipeline.status().message().find("min_keyframe_gap"), std::string::npos);

    config = SmallConfig();
    config.T_sonar_camera.matrix()(0, 3) = std::nan("");
    EXPECT_FALSE(Pipeline::Create(config).ok());
}

TEST(PipelineErrorsTest, BadSamplesAreClearErrorsAndLeaveThePipelineUsable) {
    const PipelineConfig config = SmallConfig();
    auto pipeline = Pipeline::Create(config);
    ASSERT_TRUE(pipeline.ok());
    EXPECT_FALSE(pipeline->CurrentPose().has_value());
    EXPECT_FALSE(pipeline->Finish().ok()) << "nothing to finish before a scan";

    Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
    nan_pose.translation().x() = std::nan("");
    Status status = pipeline->PushPrior(1.0, nan_pose);
    EXPECT_EQ(status.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(status.message().find("prior pose at 1.000000 s"), std::string::npos)
        << status.message();
    ASSERT_TRUE(pipeline->PushPrior(1.0, Eigen::Isometry3d::Identity()).ok());
    status = pipeline->PushPrior(0.5, Eigen::Isometry3d::Identity());
    EXPECT_NE(status.message().find("not after the previous"), std::string::npos);
    EXPECT_FALSE(pipeline->PushPrior(std::nan(""), Eigen::Isometry3d::Identity()).ok());
    EXPECT_FALSE(pipeline->PushDepth(2.0, std::numeric_limits<double>::infinity()).ok());
    ASSERT_TRUE(pipeline->PushDepth(2.0, 10.0).ok());
    EXPECT_FALSE(pipeline->PushDepth(2.0, 10.0).ok()) << "same stamp twice";
    // Finite but no depth, and a rate no gyro measures: refused, and the next good one is taken.
    for (const double depth_m : {1e308, 12500.0, -150.0}) {
        status = pipeline->PushDepth(2.5, depth_m);
        EXPECT_EQ(status.code(), ErrorCode::kInvalidArgument) << depth_m;
        EXPECT_NE(status.message().find("m is no depth (expected -100 to 12000 m"),
                  std::string::npos)
            << status.message();
    }
    EXPECT_TRUE(pipeline->PushDepth(2.5, 10900.0).ok()) << "the deepest sea is a depth";
    status = pipeline->PushGyro(2.0, Eigen::Vector3d(0.1, -250.0, 0.0));
    EXPECT_EQ(status.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(status.message().find("y rate -250 rad/s is beyond any gyro"), std::string::npos)
        << status.message();
    EXPECT_TRUE(pipeline->PushGyro(2.0, Eigen::Vector3d(0.1, -35.0, 0.0)).ok());

    // Scans: empty, wrong size, NaN range, NaN point, NaN stamp.
    Scan empty;
    empty.stamp_s = 1.0;
    auto step = pipeline->PushScan(empty);
    ASSERT_FALSE(step.ok());
    EXPECT_NE(step.status().message().find("scan 0 (t = 1.000000 s): empty"), std::string::npos)
        << step.status().message();
    Scan small;
    small.stamp_s = 1.0;
    small.range = RangeImage(16, 8);
    step = pipeline->PushScan(small);
    ASSERT_FALSE(step.ok());
    EXPECT_NE(step.status().message().find("16 x 8"), std::string::npos);
    Scan nan_range = WallScan(1.0, config.sensor);
    nan_range.range.at(3, 2) = std::nanf("");
    step = pipeline->PushScan(nan_range);
    ASSERT_FALSE(step.ok());
    EXPECT_NE(step.status().message().find("pixel (3, 2)"), std::string::npos);
    Scan nan_point;
    nan_point.stamp_s = 1.0;
    nan_point.points = {Eigen::Vector3f(1, 2, 3), Eigen::Vector3f(std::nanf(""), 0, 0)};
    step = pipeline->PushScan(nan_point);
    ASSERT_FALSE(step.ok());
    EXPECT_NE(step.status().message().find("point 1"), std::string::npos);
    EXPECT_FALSE(pipeline->PushScan(WallScan(std::nan(""), config.sensor)).ok());
    EXPECT_EQ(pipeline->ScanCount(), 0u) << "rejected scans leave no trace";

    // Good scans, then one out of order: the error names it and the previous stamp.
    ASSERT_TRUE(pipeline->PushScan(WallScan(1.0, config.sensor)).ok());
    ASSERT_TRUE(pipeline->PushScan(WallScan(1.2, config.sensor)).ok());
    step = pipeline->PushScan(WallScan(1.1, config.sensor));
    ASSERT_FALSE(step.ok());
    EXPECT_EQ(step.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(step.status().message().find("scan 2 (t = 1.100000 s)"), std::string::npos)
        << step.status().message();
    EXPECT_NE(step.status().message().find("1.200000"), std::string::npos);
    ASSERT_TRUE(pipeline->PushScan(WallScan(1.4, config.sensor)).ok());
    EXPECT_EQ(pipeline->ScanCount(), 3u);
    EXPECT_EQ(pipeline->CorrectedTrajectory().size(), 3u);

    // After Finish(): no more samples.
    ASSERT_TRUE(pipeline->Finish().ok());
    EXPECT_FALSE(pipeline->Finish().ok());
    step = pipeline->PushScan(WallScan(2.0, config.sensor));
    ASSERT_FALSE(step.ok());
    EXPECT_NE(step.status().message().find("after Finish()"), std::string::npos);
    EXPECT_FALSE(pipeline->PushPrior(3.0, Eigen::Isometry3d::Identity()).ok());
}

TEST(PipelineErrorsTest, FusionOnADatasetWithoutPriorIsAnError) {
    const fs::path dir = TempDir("noprior");
    fs::remove_all(dir);
    auto writer = io::DatasetWriter::Create(dir.string(), SensorModel{});
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->AddScan(WallScan(0.0, SensorModel{})).ok());
    ASSERT_TRUE(writer->Finish().ok());
    const auto dataset = io::Dataset::Open(dir.string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    PipelineConfig config = SmallConfig();
    config.mode = MapMode::kFusion;
    auto pipeline = Pipeline::Create(ConfigForDataset(*dataset, config));
    ASSERT_TRUE(pipeline.ok());
    const Status status = RunDataset(*dataset, &*pipeline);
    EXPECT_EQ(status.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(status.message().find("prior_odometry"), std::string::npos);
    fs::remove_all(dir);
}

// A prior that is there but holds no poses, or spans none of the scans, would run fusion as
// sonar-only with every scan a fallback: an error that says which file and which times. A
// prior over part of the dive runs (its gap is the fallbacks' count), and sonar mode ignores it.
TEST(PipelineErrorsTest, FusionWithAPriorThatSpansNoScanIsAnError) {
    const fs::path dir = TempDir("priorspan");
    const auto run = [&](const std::vector<double>& prior_stamps, MapMode mode) {
        fs::remove_all(dir);
        auto writer = io::DatasetWriter::Create(dir.string(), SensorModel{});
        EXPECT_TRUE(writer.ok());
        for (const double stamp_s : {1.0, 1.2, 1.4}) {
            EXPECT_TRUE(writer->AddScan(WallScan(stamp_s, SensorModel{})).ok());
        }
        Trajectory prior;
        for (const double stamp_s : prior_stamps) {
            EXPECT_TRUE(prior.Append(stamp_s, Eigen::Isometry3d::Identity()).ok());
        }
        writer->SetPriorOdometry(prior, Eigen::Isometry3d::Identity());
        EXPECT_TRUE(writer->Finish().ok());
        const auto dataset = io::Dataset::Open(dir.string());
        EXPECT_TRUE(dataset.ok()) << dataset.status().ToString();
        PipelineConfig config = SmallConfig();
        config.mode = mode;
        auto pipeline = Pipeline::Create(ConfigForDataset(*dataset, config));
        EXPECT_TRUE(pipeline.ok());
        return RunDataset(*dataset, &*pipeline);
    };
    Status status = run({}, MapMode::kFusion);
    EXPECT_EQ(status.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(status.message().find("prior_odometry.tum holds 0 pose(s)"), std::string::npos)
        << status.message();
    status = run({5.0, 5.1, 5.2}, MapMode::kFusion);
    EXPECT_EQ(status.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(status.message().find("spans 5.000000000 to 5.200000000 s, and no scan "
                                    "(1.000000000 to 1.400000000 s) lies in it"),
              std::string::npos)
        << status.message();
    EXPECT_TRUE(run({0.9, 1.1}, MapMode::kFusion).ok()) << "a prior over part of the dive runs";
    EXPECT_TRUE(run({}, MapMode::kSonar).ok()) << "sonar mode does not read the prior";
    fs::remove_all(dir);
}

}  // namespace
}  // namespace sonarmap::engine
