// The background graph's worker (engine/graph_worker.hpp): updates finish in keyframe order
// with the corrections a graph fed on the caller's thread gives, an update that fails stops the
// later ones with an error that says so, and queued updates finish before the worker goes.
// Synthetic keyframes without points and the loop search off: the loop search itself, and the
// pipeline's results with and without the worker, are tested in pipeline_test.cpp.
#include "engine/graph_worker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace sonarmap::engine {
namespace {

// A keyframe every metre along a gently turning, climbing path.
std::vector<frontend::Keyframe> Keyframes(int count) {
    std::vector<frontend::Keyframe> keyframes(static_cast<size_t>(count));
    for (int k = 0; k < count; ++k) {
        frontend::Keyframe& keyframe = keyframes[static_cast<size_t>(k)];
        keyframe.scan_index = 15 * k;
        keyframe.stamp_s = 3.0 * k;
        keyframe.T_world_sonar.linear() =
            Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        keyframe.T_world_sonar.translation() = Eigen::Vector3d(k, 0.1 * k * k, -0.02 * k);
    }
    return keyframes;
}

LoopGraphConfig NoLoops() {
    LoopGraphConfig config;
    config.loops_enabled = false;
    config.depth_factors = true;
    return config;
}

std::string NameOf(int k) { return "keyframe scan " + std::to_string(k); }

TEST(GraphWorkerTest, FinishesEveryUpdateInOrderWithTheCorrectionsOfAGraphFedDirectly) {
    const std::vector<frontend::Keyframe> keyframes = Keyframes(40);
    // The reference: each keyframe added on this thread, C_k read right after.
    Result<LoopGraph> direct = LoopGraph::Create(NoLoops());
    ASSERT_TRUE(direct.ok()) << direct.status().ToString();
    std::vector<Eigen::Isometry3d> expected;
    std::vector<frontend::Keyframe> added;
    for (const frontend::Keyframe& keyframe : keyframes) {
        added.push_back(keyframe);
        ASSERT_TRUE(direct->AddKeyframe(added, -0.02 * keyframe.scan_index).ok());
        expected.push_back(direct->T_world_keyframe().back() * keyframe.T_world_sonar.inverse());
    }

    for (const size_t queue : {size_t{1}, size_t{4}, size_t{64}}) {
        SCOPED_TRACE("queue " + std::to_string(queue));
        Result<LoopGraph> graph = LoopGraph::Create(NoLoops());
        ASSERT_TRUE(graph.ok());
        GraphWorker worker(&*graph, queue);
        std::vector<GraphWorker::Done> done;
        for (int k = 0; k < 40; ++k) {
            const frontend::Keyframe& keyframe = keyframes[static_cast<size_t>(k)];
            worker.Submit(keyframe, -0.02 * keyframe.scan_index, NameOf(k));
            for (GraphWorker::Done& d : worker.TakeDone()) done.push_back(std::move(d));
        }
        EXPECT_EQ(worker.KeyframeCount(), 40u);
        worker.WaitIdle();
        for (GraphWorker::Done& d : worker.TakeDone()) done.push_back(std::move(d));
        EXPECT_TRUE(worker.TakeDone().empty()) << "each update is taken once";

        ASSERT_EQ(done.size(), 40u);
        for (int k = 0; k < 40; ++k) {
            const GraphWorker::Done& d = done[static_cast<size_t>(k)];
            ASSERT_TRUE(d.update.ok()) << d.update.status().ToString();
            EXPECT_EQ(d.keyframe, k);
            EXPECT_EQ(d.update->keyframe, k);
            EXPECT_EQ(d.name, NameOf(k));
            EXPECT_TRUE(d.correction.isApprox(expected[static_cast<size_t>(k)], 0.0)) << k;
        }
        // Once idle the graph and the worker's keyframes can be read.
        ASSERT_EQ(worker.keyframes().size(), 40u);
        EXPECT_EQ(worker.keyframes()[17].scan_index, keyframes[17].scan_index);
        ASSERT_EQ(graph->KeyframeCount(), 40u);
        EXPECT_TRUE(
            graph->T_world_keyframe().back().isApprox(direct->T_world_keyframe().back(), 0.0));
        EXPECT_GE(worker.wait_s(), 0.0);
    }
}

TEST(GraphWorkerTest, AFailedUpdateFailsTheLaterOnesSayingSo) {
    const std::vector<frontend::Keyframe> keyframes = Keyframes(6);
    Result<LoopGraph> graph = LoopGraph::Create(NoLoops());
    ASSERT_TRUE(graph.ok());
    GraphWorker worker(&*graph, 8);
    for (int k = 0; k < 6; ++k) {
        // Keyframe 2's depth is not a number: its depth factor is refused.
        const double z = k == 2 ? std::numeric_limits<double>::quiet_NaN() : -1.0;
        worker.Submit(keyframes[static_cast<size_t>(k)], z, NameOf(k));
    }
    worker.WaitIdle();
    const std::vector<GraphWorker::Done> done = worker.TakeDone();
    ASSERT_EQ(done.size(), 6u);
    EXPECT_TRUE(done[0].update.ok());
    EXPECT_TRUE(done[1].update.ok());
    ASSERT_FALSE(done[2].update.ok());
    const std::string why = done[2].update.status().message();
    EXPECT_NE(why.find("depth"), std::string::npos) << why;
    for (size_t k = 3; k < 6; ++k) {
        ASSERT_FALSE(done[k].update.ok()) << k;
        EXPECT_EQ(done[k].update.status().code(), done[2].update.status().code());
        const std::string later = done[k].update.status().message();
        EXPECT_NE(later.find("earlier keyframe's update failed"), std::string::npos) << later;
        EXPECT_NE(later.find(why), std::string::npos) << later;
        EXPECT_TRUE(done[k].correction.isApprox(Eigen::Isometry3d::Identity(), 0.0));
    }
}

TEST(GraphWorkerTest, QueuedUpdatesFinishBeforeTheWorkerGoes) {
    const std::vector<frontend::Keyframe> keyframes = Keyframes(30);
    Result<LoopGraph> graph = LoopGraph::Create(NoLoops());
    ASSERT_TRUE(graph.ok());
    {
        GraphWorker worker(&*graph, 64);
        for (int k = 0; k < 30; ++k) {
            worker.Submit(keyframes[static_cast<size_t>(k)], std::nullopt, NameOf(k));
        }
    }  // destroyed with updates still queued
    EXPECT_EQ(graph->KeyframeCount(), 30u);
}

TEST(GraphWorkerTest, CountsCopyTheGraphsCounters) {
    Result<LoopGraph> graph = LoopGraph::Create(NoLoops());
    ASSERT_TRUE(graph.ok());
    const std::vector<frontend::Keyframe> keyframes = Keyframes(3);
    std::vector<frontend::Keyframe> added;
    for (const frontend::Keyframe& keyframe : keyframes) {
        added.push_back(keyframe);
        ASSERT_TRUE(graph->AddKeyframe(added).ok());
    }
    ASSERT_TRUE(graph->Optimize().ok());
    const GraphCounts counts = CountsOf(*graph);
    EXPECT_EQ(counts.optimizations, graph->optimizations());
    EXPECT_EQ(counts.optimizations, 1);
    EXPECT_EQ(counts.loop_candidates, 0u);
    EXPECT_EQ(counts.loops_accepted, 0);
    EXPECT_DOUBLE_EQ(counts.optimize_s, graph->optimize_s());
    EXPECT_GT(counts.optimize_s, 0.0);
}

}  // namespace
}  // namespace sonarmap::engine
