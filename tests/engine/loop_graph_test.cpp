#include "engine/loop_graph.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "engine/odometry_run.hpp"
#include "engine/trajectory_metrics.hpp"
#include "sim/simulate.hpp"

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;

// A 60 m cave dive, in and back out: the way out revisits the way in.
class LoopGraphTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new fs::path(fs::temp_directory_path() /
                            ("sonarmap_loop_graph_test_" + std::to_string(::getpid())));
        fs::remove_all(*dir_);
        sim::SimulateOptions options;
        options.scene = "cave_loop";
        options.seed = 1;
        options.length_m = 60.0;
        ASSERT_TRUE(sim::Simulate(options, dir_->string()).ok());
    }
    static void TearDownTestSuite() {
        fs::remove_all(*dir_);
        delete dir_;
    }
    static fs::path* dir_;
};

fs::path* LoopGraphTest::dir_ = nullptr;

TEST_F(LoopGraphTest, ClosesTheRevisitWithTrueLoopsAndCorrectsEveryScan) {
    const auto dataset = io::Dataset::Open(dir_->string());
    ASSERT_TRUE(dataset.ok());
    const auto truth = dataset->LoadGroundTruth();
    ASSERT_TRUE(truth.ok());
    frontend::OdometryConfig odometry_config;
    odometry_config.prior.kind = frontend::PriorKind::kVio;
    const auto odometry = RunOdometry(*dataset, odometry_config);
    ASSERT_TRUE(odometry.ok()) << odometry.status().ToString();

    const auto graph = CloseLoops(*odometry, nullptr, 0.0, LoopGraphConfig{});
    ASSERT_TRUE(graph.ok()) << graph.status().ToString();
    EXPECT_GT(graph->accepted, 0) << "the way out must close loops with the way in";
    EXPECT_EQ(graph->optimizations, graph->accepted + 1);
    // Every accepted loop is a true one in translation (the relative pose of the two
    // keyframes' true poses within 0.1 m; the bar for a false loop is 0.5 m).
    const auto& keyframes = odometry->keyframes;
    for (const backend::LoopCandidate& loop : graph->candidates) {
        if (!loop.accepted) continue;
        const Eigen::Isometry3d T_target = *truth->Interpolate(keyframes[loop.target].stamp_s);
        const Eigen::Isometry3d T_query = *truth->Interpolate(keyframes[loop.query].stamp_s);
        const Eigen::Isometry3d error =
            (T_target.inverse() * T_query).inverse() * loop.T_target_query;
        EXPECT_LT(error.translation().norm(), 0.1) << loop.query << " -> " << loop.target;
        EXPECT_GE(loop.query - loop.target, LoopGraphConfig{}.loops.min_keyframe_gap);
    }
    // One corrected pose per scan, at the scan stamps; the map's poses stay near the truth.
    ASSERT_EQ(graph->T_world_sonar.size(), odometry->T_world_sonar.size());
    for (size_t i = 0; i < graph->T_world_sonar.size(); i += 97) {
        EXPECT_DOUBLE_EQ(graph->T_world_sonar[i].stamp_s, odometry->T_world_sonar[i].stamp_s);
    }
    const auto metrics = EvaluateTrajectory(graph->T_world_sonar, *truth);
    ASSERT_TRUE(metrics.ok());
    EXPECT_LT(metrics->ate_rmse_m, 0.3);
}

TEST(LoopGraphConfigTest, BadConfigurationsAreErrors) {
    OdometryRunResult empty;
    EXPECT_FALSE(CloseLoops(empty, nullptr, 0.0, LoopGraphConfig{}).ok());
    LoopGraphConfig config;
    config.loops.min_keyframe_gap = 5;  // not above the submap window of 10
    const auto status = CloseLoops(empty, nullptr, 0.0, config).status();
    EXPECT_NE(status.message().find("min_keyframe_gap"), std::string::npos);
}

}  // namespace
}  // namespace sonarmap::engine
