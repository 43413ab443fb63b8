#include "engine/loop_graph.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/config_json.hpp"
#include "engine/graph_worker.hpp"
#include "engine/odometry_run.hpp"
#include "engine/pipeline_config.hpp"
#include "engine/trajectory_metrics.hpp"
#include "sim/simulate.hpp"

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;

// A 60 m cave dive, in and back out: the way out revisits the way in. Its VIO-prior odometry
// and that closed by the default graph are made once, for the test below.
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
        const auto dataset = io::Dataset::Open(dir_->string());
        ASSERT_TRUE(dataset.ok());
        frontend::OdometryConfig odometry_config;
        odometry_config.prior.kind = frontend::PriorKind::kVio;
        auto odometry = RunOdometry(*dataset, odometry_config);
        ASSERT_TRUE(odometry.ok()) << odometry.status().ToString();
        odometry_ = new OdometryRunResult(std::move(odometry).value());
        auto graph = CloseLoops(*odometry_, nullptr, 0.0, LoopGraphConfig{});
        ASSERT_TRUE(graph.ok()) << graph.status().ToString();
        graph_ = new LoopGraphResult(std::move(graph).value());
    }
    static void TearDownTestSuite() {
        fs::remove_all(*dir_);
        delete dir_;
        delete odometry_;
        delete graph_;
    }
    void SetUp() override {
        ASSERT_NE(odometry_, nullptr);
        ASSERT_NE(graph_, nullptr);
    }
    static fs::path* dir_;
    static OdometryRunResult* odometry_;
    static LoopGraphResult* graph_;
};

fs::path* LoopGraphTest::dir_ = nullptr;
OdometryRunResult* LoopGraphTest::odometry_ = nullptr;
LoopGraphResult* LoopGraphTest::graph_ = nullptr;

// Pruning (engine/loop_graph.hpp) with a limit no real residual meets: after the final
// optimisation only, the loops come out one by one (one more optimisation each), each
// rejected saying why; the rest stay accepted. After every optimisation, the count and the
// candidates agree.
// (Called by the test below: ctest runs each test in a process of its own, and the 60 m dive
// and its odometry cost ~45 s of the suite's CPU.)
void ExpectPrunedLoopsSaySo(const OdometryRunResult* odometry, const LoopGraphResult* plain) {
    ASSERT_GE(plain->accepted, 2);

    LoopGraphConfig config;  // keyframes not gravity-aligned: the no-gravity limit holds
    config.prune_residual_deg_no_gravity = 1e-9;
    config.prune_online = false;
    const auto pruned = CloseLoops(*odometry, nullptr, 0.0, config);
    ASSERT_TRUE(pruned.ok()) << pruned.status().ToString();
    EXPECT_GT(pruned->pruned, 0);
    EXPECT_EQ(pruned->accepted + pruned->pruned, plain->accepted);
    EXPECT_EQ(pruned->optimizations, plain->optimizations + pruned->pruned);
    ASSERT_EQ(pruned->candidates.size(), plain->candidates.size());
    int said = 0;
    for (size_t i = 0; i < pruned->candidates.size(); ++i) {
        const backend::LoopCandidate& c = pruned->candidates[i];
        if (c.pruned) {
            ++said;
            EXPECT_EQ(c.reason.rfind("pruned: the optimised graph misses it by ", 0), 0u)
                << c.reason;
            EXPECT_FALSE(c.accepted);
            EXPECT_TRUE(plain->candidates[i].accepted) << "only accepted loops are pruned";
        } else {
            EXPECT_EQ(c.accepted, plain->candidates[i].accepted) << i;
        }
    }
    EXPECT_EQ(said, pruned->pruned);
    // The pruning order (what Pipeline::Finish logs) names each pruned loop once.
    ASSERT_EQ(pruned->pruned_loops.size(), static_cast<size_t>(pruned->pruned));
    std::vector<size_t> order = pruned->pruned_loops;
    std::sort(order.begin(), order.end());
    EXPECT_EQ(std::unique(order.begin(), order.end()), order.end());
    for (const size_t i : order) {
        ASSERT_LT(i, pruned->candidates.size());
        EXPECT_TRUE(pruned->candidates[i].pruned) << i;
    }

    config.prune_online = true;
    const auto online = CloseLoops(*odometry, nullptr, 0.0, config);
    ASSERT_TRUE(online.ok()) << online.status().ToString();
    EXPECT_GT(online->pruned, 0);
    int online_said = 0, online_accepted = 0;
    for (const backend::LoopCandidate& c : online->candidates) {
        online_said += c.pruned ? 1 : 0;
        online_accepted += c.accepted ? 1 : 0;
    }
    EXPECT_EQ(online_said, online->pruned);
    EXPECT_EQ(online_accepted, online->accepted);
}

TEST_F(LoopGraphTest, ClosesTheRevisitWithTrueLoopsCorrectsEveryScanAndPrunes) {
    const auto dataset = io::Dataset::Open(dir_->string());
    ASSERT_TRUE(dataset.ok());
    const auto truth = dataset->LoadGroundTruth();
    ASSERT_TRUE(truth.ok());
    const OdometryRunResult* odometry = odometry_;
    const LoopGraphResult* graph = graph_;
    EXPECT_GT(graph->accepted, 0) << "the way out must close loops with the way in";
    // Without gravity the angle limit is off (LoopGraphConfig::prune_residual_deg_no_gravity):
    // 52 -> 17 keeps 1.6 deg of roll here, and it is a true loop.
    EXPECT_EQ(graph->pruned, 0) << "true loops on a clean cave fit the optimised graph";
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

    // The same steps by hand: with the VIO's gravity-aligned keyframes the search for keyframe q
    // runs when keyframe q + QueryWindow() is added, and SearchDeferred does the last ones.
    LoopGraphConfig config;
    config.loops.gravity_aligned_keyframes = true;
    const int window = config.loops.QueryWindow();
    ASSERT_GT(window, 0);
    auto by_hand = LoopGraph::Create(config);
    ASSERT_TRUE(by_hand.ok());
    std::vector<frontend::Keyframe> so_far;
    for (const frontend::Keyframe& keyframe : keyframes) {
        so_far.push_back(keyframe);
        const auto update = by_hand->AddKeyframe(so_far);
        ASSERT_TRUE(update.ok()) << update.status().ToString();
        for (const backend::LoopCandidate& c : update->candidates) {
            EXPECT_EQ(c.query, update->keyframe - window);
        }
    }
    const int n = static_cast<int>(keyframes.size());
    const size_t before = by_hand->candidates().size();
    const auto deferred = by_hand->SearchDeferred(keyframes);
    ASSERT_TRUE(deferred.ok()) << deferred.status().ToString();
    EXPECT_EQ(by_hand->candidates().size(), before + deferred->candidates.size());
    for (const backend::LoopCandidate& c : deferred->candidates) EXPECT_GE(c.query, n - window);
    // Searched once: nothing is deferred any more.
    const auto again = by_hand->SearchDeferred(keyframes);
    ASSERT_TRUE(again.ok());
    EXPECT_TRUE(again->candidates.empty());
    EXPECT_GT(by_hand->accepted(), 0);
    so_far.pop_back();
    EXPECT_FALSE(by_hand->SearchDeferred(so_far).ok())
        << "the keyframes given must be the ones added";

    ExpectPrunedLoopsSaySo(odometry, graph);
}

TEST(LoopGraphConfigTest, BadConfigurationsAreErrors) {
    OdometryRunResult empty;
    EXPECT_FALSE(CloseLoops(empty, nullptr, 0.0, LoopGraphConfig{}).ok());
    LoopGraphConfig config;
    config.loops.min_keyframe_gap = 5;  // not above the submap window of 10
    const auto status = CloseLoops(empty, nullptr, 0.0, config).status();
    EXPECT_NE(status.message().find("min_keyframe_gap"), std::string::npos);
    for (double bad : {-0.01, std::numeric_limits<double>::infinity(), std::nan("")}) {
        LoopGraphConfig tilt;
        tilt.tilt_sigma_deg = bad;
        const auto graph = LoopGraph::Create(tilt);
        ASSERT_FALSE(graph.ok()) << bad;
        EXPECT_NE(graph.status().message().find("tilt_sigma_deg"), std::string::npos);
        for (double LoopGraphConfig::*limit :
             {&LoopGraphConfig::prune_residual_deg, &LoopGraphConfig::prune_residual_deg_no_gravity,
              &LoopGraphConfig::prune_residual_m}) {
            LoopGraphConfig prune;
            prune.*limit = bad;
            const auto pruning = LoopGraph::Create(prune);
            ASSERT_FALSE(pruning.ok()) << bad;
            EXPECT_NE(pruning.status().message().find(
                          "prune_residual_deg, prune_residual_deg_no_gravity and prune_residual_m"),
                      std::string::npos);
        }
    }
}

// Three keyframes 1 m apart along x, level in the odometry; the depth sensor puts the second
// and third 0.5 m lower. With every sigma at its default (3 cm odometry, 3 cm depth) the drop
// is shared out: minimising z1^2 + (z2 - z1)^2 + (z1 + 0.5)^2 + (z2 + 0.5)^2 gives z1 = -0.3.
// When the first edge bridged ten unaided scans and those loosen it, the drop goes there.
double SecondKeyframeZ(int unaided_scans_of_second, double sigma_m_per_unaided) {
    LoopGraphConfig config;
    config.loops_enabled = false;
    config.depth_factors = true;
    config.odometry_sigma_m_per_unaided = sigma_m_per_unaided;
    config.odometry_sigma_deg_per_unaided = 10.0 * sigma_m_per_unaided;
    Result<LoopGraph> graph = LoopGraph::Create(config);
    EXPECT_TRUE(graph.ok()) << graph.status().ToString();
    std::vector<frontend::Keyframe> keyframes;
    const double depth_z[] = {0.0, -0.5, -0.5};
    for (int k = 0; k < 3; ++k) {
        frontend::Keyframe keyframe;
        keyframe.scan_index = 10 * k;
        keyframe.stamp_s = 2.0 * k;
        keyframe.T_world_sonar.translation() = Eigen::Vector3d(k, 0.0, 0.0);
        keyframe.unaided_scans = k == 1 ? unaided_scans_of_second : 0;
        keyframes.push_back(keyframe);
        EXPECT_TRUE(graph->AddKeyframe(keyframes, depth_z[k]).ok());
    }
    EXPECT_TRUE(graph->Optimize().ok());
    return graph->T_world_keyframe()[1].translation().z();
}

TEST(LoopGraphUnaidedTest, AnEdgeAcrossUnaidedScansTakesTheCorrection) {
    EXPECT_NEAR(SecondKeyframeZ(0, 0.03), -0.3, 0.01);  // no unaided scan: shared out
    EXPECT_NEAR(SecondKeyframeZ(10, 0.0), -0.3, 0.01);  // the default: not loosened
    EXPECT_LT(SecondKeyframeZ(10, 0.03), -0.48);        // 0.33 m: the depth wins there
}

// Ten keyframes 1 m apart along x, level in the odometry; the depth sensor says the path sinks
// 5 cm a metre. The graph meets the depth partly by pitching the keyframes (cheap under the
// 0.2 deg + 0.1 deg/m rotation sigma); a gravity-aligned keyframe's tilt factor holds its
// pitch (LoopGraphConfig::tilt_sigma_deg). Returns the largest tilt after the optimisation, deg.
double LargestTiltDeg(double tilt_sigma_deg, bool gravity_aligned, int unaided_scans) {
    LoopGraphConfig config;
    config.loops_enabled = false;
    config.depth_factors = true;
    config.tilt_sigma_deg = tilt_sigma_deg;
    config.loops.gravity_aligned_keyframes = gravity_aligned;
    Result<LoopGraph> graph = LoopGraph::Create(config);
    EXPECT_TRUE(graph.ok()) << graph.status().ToString();
    std::vector<frontend::Keyframe> keyframes;
    for (int k = 0; k < 10; ++k) {
        frontend::Keyframe keyframe;
        keyframe.scan_index = 10 * k;
        keyframe.stamp_s = 2.0 * k;
        keyframe.T_world_sonar.translation() = Eigen::Vector3d(k, 0.0, 0.0);
        keyframe.unaided_scans = k > 0 ? unaided_scans : 0;
        keyframes.push_back(keyframe);
        EXPECT_TRUE(graph->AddKeyframe(keyframes, -0.05 * k).ok());
    }
    EXPECT_TRUE(graph->Optimize().ok());
    double largest = 0.0;
    for (const Eigen::Isometry3d& T : graph->T_world_keyframe()) {
        const Eigen::Vector3d up = T.linear().transpose().col(2);
        largest = std::max(largest, std::acos(std::min(1.0, up.z())) * 180.0 / M_PI);
    }
    return largest;
}

TEST(LoopGraphTiltTest, GravityAlignedKeyframesKeepTheirTilt) {
    const double free_tilt = LargestTiltDeg(0.0, true, 0);
    EXPECT_GT(free_tilt, 0.2);                             // the graph pitches the path down
    EXPECT_LT(LargestTiltDeg(0.02, true, 0), 0.02);        // held at the odometry's
    EXPECT_EQ(LargestTiltDeg(0.02, false, 0), free_tilt);  // sonar-only: no gravity, no factor
    EXPECT_EQ(LargestTiltDeg(0.02, true, 3), free_tilt);   // keyframes after VIO gaps: none
}

// Ten keyframes 1 m and 2 s apart. The odometry turns `odometry_turn_deg` an edge, the VIO
// `vio_turn_deg` (keyframe 5's edge spans a VIO gap: no VIO rotation). Returns each edge's turn
// about z after the optimisation, deg, and checks that the odometry's translation is kept.
std::vector<double> EdgeTurnsDeg(const LoopGraphConfig& base, double odometry_turn_deg,
                                 double vio_turn_deg, double* yaw_rate_bias_deg_s = nullptr) {
    LoopGraphConfig config = base;
    config.loops_enabled = false;
    Result<LoopGraph> graph = LoopGraph::Create(config);
    EXPECT_TRUE(graph.ok()) << graph.status().ToString();
    const auto turn = [](double deg) {
        return Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    };
    std::vector<frontend::Keyframe> keyframes;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int k = 0; k < 10; ++k) {
        frontend::Keyframe keyframe;
        keyframe.scan_index = 10 * k;
        keyframe.stamp_s = 2.0 * k;
        if (k > 0) {
            T = T * Eigen::Translation3d(1.0, 0.0, 0.0);
            T.linear() = T.linear() * turn(odometry_turn_deg);
            if (k != 5) keyframe.vio_rotation_from_previous = turn(vio_turn_deg);
        }
        keyframe.T_world_sonar = T;
        keyframes.push_back(keyframe);
        EXPECT_TRUE(graph->AddKeyframe(keyframes, std::nullopt).ok());
    }
    EXPECT_TRUE(graph->Optimize().ok());
    if (yaw_rate_bias_deg_s != nullptr) {
        *yaw_rate_bias_deg_s = graph->YawRateBias() * 180.0 / M_PI;
    }
    // What the pipeline's summary and report.json take it from.
    EXPECT_EQ(CountsOf(*graph).vio_yaw_rate_bias_rad_s, graph->YawRateBias());
    std::vector<double> turns;
    const auto& poses = graph->T_world_keyframe();
    for (size_t k = 1; k < poses.size(); ++k) {
        const Eigen::Isometry3d T_rel = poses[k - 1].inverse() * poses[k];
        const Eigen::AngleAxisd rotation(T_rel.linear());
        turns.push_back(rotation.angle() * rotation.axis().z() * 180.0 / M_PI);
        EXPECT_NEAR(T_rel.translation().x(), 1.0, 1e-3) << "the odometry's translation, edge " << k;
        EXPECT_NEAR(T_rel.translation().y(), 0.0, 1e-3) << "edge " << k;
    }
    return turns;
}

// VIO rotation factors beside the odometry edges (LoopGraphConfig::vio_rotation_sigma_deg).
TEST(LoopGraphVioRotationTest, TheVioRotationIsWeighedAgainstTheOdometry) {
    LoopGraphConfig off;
    for (const double t : EdgeTurnsDeg(off, 0.0, 1.0)) EXPECT_NEAR(t, 0.0, 1e-6) << "off";
    // 0.05 deg against the odometry's 0.2 + 0.1 deg/m: 1 / 0.05^2 over 1 / 0.05^2 + 1 / 0.3^2.
    LoopGraphConfig on;
    on.vio_rotation_sigma_deg = 0.05;
    const double share = 400.0 / (400.0 + 1.0 / (0.3 * 0.3));
    const std::vector<double> turns = EdgeTurnsDeg(on, 0.0, 1.0);
    ASSERT_EQ(turns.size(), 9u);
    for (size_t e = 0; e < turns.size(); ++e) {
        const int keyframe = static_cast<int>(e) + 1;
        EXPECT_NEAR(turns[e], keyframe == 5 ? 0.0 : share, 2e-3) << "keyframe " << keyframe;
    }
    // Bad values are refused by name.
    for (const double bad : {-0.1, std::numeric_limits<double>::quiet_NaN()}) {
        for (double LoopGraphConfig::*key :
             {&LoopGraphConfig::vio_rotation_sigma_deg,
              &LoopGraphConfig::vio_rotation_sigma_deg_per_sqrt_s,
              &LoopGraphConfig::vio_yaw_rate_bias_sigma_deg_per_min}) {
            LoopGraphConfig config;
            config.*key = bad;
            std::string why;
            EXPECT_FALSE(config.IsValid(&why));
            EXPECT_NE(why.find("vio_rotation_sigma_deg"), std::string::npos) << why;
        }
    }
}

// The VIO turns 0.5 deg more than the odometry on every 2 s edge: a steady heading drift of
// 0.25 deg/s. Estimated (vio_yaw_rate_bias_sigma_deg_per_min), the drift is taken out and the
// edges keep the odometry's turn; held at 0, the VIO's wins.
TEST(LoopGraphVioRotationTest, ASteadyVioHeadingDriftIsEstimatedAndTakenOut) {
    LoopGraphConfig fixed;
    fixed.vio_rotation_sigma_deg = 0.05;
    double bias_deg_s = 1.0;
    const std::vector<double> held = EdgeTurnsDeg(fixed, 1.0, 1.5, &bias_deg_s);
    for (size_t e = 0; e < held.size(); ++e) {
        if (e + 1 == 5) continue;  // keyframe 5's edge: the odometry's alone
        EXPECT_GT(held[e], 1.45) << "no drift term: the VIO's turn, keyframe " << e + 1;
    }
    EXPECT_EQ(bias_deg_s, 0.0);
    LoopGraphConfig estimated = fixed;
    estimated.vio_yaw_rate_bias_sigma_deg_per_min = 60.0;  // 1 deg/s: hardly a pull
    const std::vector<double> turns = EdgeTurnsDeg(estimated, 1.0, 1.5, &bias_deg_s);
    EXPECT_NEAR(bias_deg_s, 0.25, 0.01);
    for (const double t : turns) EXPECT_NEAR(t, 1.0, 0.01) << "the drift is taken out";
}

// 121 keyframes 1 m and 3 s apart on a straight line, heading 0. The odometry's heading error
// at keyframe k is odometry_deg(k), the VIO's vio_deg(k) (with_vio false: the keyframes carry
// no VIO rotation, as in sonar mode). Returns the largest heading error after the
// optimisation, deg, every keyframe's heading in `headings_deg`, and the span factors' sigma.
struct HeadingRun {
    double largest_error_deg = 0.0;
    std::vector<double> headings_deg;
    double span_sigma_deg = 0.0;
};
template <typename Odometry, typename Vio>
HeadingRun RunHeadings(const LoopGraphConfig& base, Odometry odometry_deg, Vio vio_deg,
                       bool with_vio = true) {
    LoopGraphConfig config = base;
    config.loops_enabled = false;
    config.vio_rotation_sigma_deg = 0.05;
    Result<LoopGraph> graph = LoopGraph::Create(config);
    EXPECT_TRUE(graph.ok()) << graph.status().ToString();
    const auto turn = [](double deg) {
        return Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    };
    std::vector<frontend::Keyframe> keyframes;
    for (int k = 0; k < 121; ++k) {
        frontend::Keyframe keyframe;
        keyframe.scan_index = 15 * k;
        keyframe.stamp_s = 3.0 * k;
        keyframe.T_world_sonar =
            Eigen::Translation3d(k, 0.0, 0.0) * Eigen::Isometry3d(turn(odometry_deg(k)));
        if (k > 0 && with_vio) {
            keyframe.vio_rotation_from_previous = turn(vio_deg(k) - vio_deg(k - 1));
        }
        keyframes.push_back(keyframe);
        EXPECT_TRUE(graph->AddKeyframe(keyframes, std::nullopt).ok());
    }
    EXPECT_TRUE(graph->Optimize().ok());
    HeadingRun run;
    for (const Eigen::Isometry3d& T : graph->T_world_keyframe()) {
        const Eigen::AngleAxisd rotation(T.linear());
        const double heading = rotation.angle() * rotation.axis().z() * 180.0 / M_PI;
        run.headings_deg.push_back(heading);
        run.largest_error_deg = std::max(run.largest_error_deg, std::abs(heading));
    }
    run.span_sigma_deg = graph->OdometrySpanSigma() * 180.0 / M_PI;
    EXPECT_EQ(CountsOf(*graph).odometry_span_sigma_rad, graph->OdometrySpanSigma());
    return run;
}

// A tunnel: the odometry's heading is off by 0.1 deg, alternately up and down (bounded, as the
// scan-to-map registration's is); the VIO's wanders smoothly out to 0.6 deg and back, a random
// walk's slow part.
double TunnelOdometryDeg(int k) { return k == 0 ? 0.0 : (k % 2 ? 0.1 : -0.1); }
double WanderingVioDeg(int k) { return 0.6 * std::sin(M_PI * k / 120.0); }

// Span factors (LoopGraphConfig::odometry_span_keyframes): in the tunnel the odometry's
// heading over every 30 keyframes holds the VIO's slow wander, which wins over the
// edges' 0.3 deg without them; the disagreement the VIO's own variance explains leaves the sigma
// at its floor.
TEST(LoopGraphSpanTest, TheOdometrysHeadingOverASpanHoldsTheViosWander) {
    const LoopGraphConfig edges_only;
    const HeadingRun without = RunHeadings(edges_only, TunnelOdometryDeg, WanderingVioDeg);
    EXPECT_GT(without.largest_error_deg, 0.5) << "the VIO's wander wins edge by edge";
    EXPECT_EQ(without.span_sigma_deg, 0.0) << "no span factors";
    LoopGraphConfig spans;
    spans.odometry_span_keyframes = 30;
    spans.odometry_span_sigma_min_deg = 0.15;
    const HeadingRun with = RunHeadings(spans, TunnelOdometryDeg, WanderingVioDeg);
    EXPECT_LT(with.largest_error_deg, 0.5 * without.largest_error_deg);
    EXPECT_DOUBLE_EQ(with.span_sigma_deg, 0.15) << "the floor";
    // Without the VIO's rotation (sonar mode) there is nothing to hold: no span factor, the
    // same graph as without them.
    EXPECT_EQ(RunHeadings(edges_only, TunnelOdometryDeg, WanderingVioDeg, false).headings_deg,
              RunHeadings(spans, TunnelOdometryDeg, WanderingVioDeg, false).headings_deg);
    for (const auto& [span, sigma] : std::vector<std::pair<int, double>>{
             {-1, 0.15}, {30, -0.1}, {30, std::numeric_limits<double>::quiet_NaN()}}) {
        LoopGraphConfig config;
        config.odometry_span_keyframes = span;
        config.odometry_span_sigma_min_deg = sigma;
        std::string why;
        EXPECT_FALSE(config.IsValid(&why)) << span << " " << sigma;
        EXPECT_NE(why.find("odometry_span_keyframes"), std::string::npos) << why;
    }
}

// Open water: the odometry's heading wanders 0.8 deg (period 40 keyframes) while the VIO's is
// right, plus a steady drift of 0.5 deg/min that the estimate must not count against the
// odometry. The sigma comes out near the odometry's error over 30 keyframes, and the spans do
// not pull the heading off the VIO's.
TEST(LoopGraphSpanTest, AnOdometryThatWandersGetsLooseSpans) {
    const auto wandering_odometry = [](int k) { return 0.8 * std::sin(2.0 * M_PI * k / 40.0); };
    const auto drifting_vio = [](int k) { return 0.5 / 60.0 * 3.0 * k; };
    LoopGraphConfig spans;
    spans.odometry_span_keyframes = 30;
    spans.odometry_span_sigma_min_deg = 0.15;
    spans.vio_yaw_rate_bias_sigma_deg_per_min = 1.0;
    const HeadingRun run = RunHeadings(spans, wandering_odometry, drifting_vio);
    // Over 30 keyframes the wander changes by 0.8 (sin(a) - sin(a - 3 pi / 2)) = 0.8 (sin(a) -
    // cos(a)), whose rms is 0.8.
    EXPECT_NEAR(run.span_sigma_deg, 0.8, 0.1);
    LoopGraphConfig edges_only = spans;
    edges_only.odometry_span_keyframes = 0;
    const HeadingRun without = RunHeadings(edges_only, wandering_odometry, drifting_vio);
    EXPECT_LT(run.largest_error_deg, 0.4);
    EXPECT_LT(run.largest_error_deg, without.largest_error_deg);
}

// A folder of config files for one test, removed at its end.
class ConfigFiles {
  public:
    explicit ConfigFiles(const std::string& test)
        : dir_(fs::temp_directory_path() /
               ("sonarmap_" + test + "_" + std::to_string(::getpid()))) {
        fs::create_directories(dir_);
    }
    ~ConfigFiles() { fs::remove_all(dir_); }
    std::string Path(const std::string& name) const { return (dir_ / name).string(); }
    // Writes `text` into the file `name` and returns its path.
    std::string Write(const std::string& name, const std::string& text) const {
        std::ofstream(Path(name)) << text;
        return Path(name);
    }

  private:
    fs::path dir_;
};

// The loop closure's settings (backend::LoopClosureConfig) under `loop_closure:`, in a graph
// config and in a pipeline config's `graph:` section: every key read, bad ones named.
TEST(LoopGraphConfigTest, LoopClosureKeysAreReadAndChecked) {
    const ConfigFiles files("loop_config_test");
    const auto good = LoadGraphConfig(files.Write("good.yaml",
                                                  "loop_sigma_m: 0.1\n"
                                                  "loop_closure:\n"
                                                  "  search_radius_m: 5.5\n"
                                                  "  min_keyframe_gap: 12\n"
                                                  "  min_time_gap_s: 30\n"
                                                  "  submap_window: 4\n"
                                                  "  voxel_sizes_m: [0.4, 0.2, 0.1]\n"
                                                  "  min_inlier_ratio: 0.7\n"
                                                  "  hold_lone_loops_without_gravity: false\n"
                                                  "  no_gravity_cross_check: false\n"
                                                  "  cross_check_max_deg: 1.5\n"
                                                  "  cross_check_max_m: 0.2\n"
                                                  "  min_points: 100\n"
                                                  "  effective_points: 20\n"));
    ASSERT_TRUE(good.ok()) << good.status().ToString();
    const backend::LoopClosureConfig& loops = good->loops;
    EXPECT_DOUBLE_EQ(good->loop_sigma_m, 0.1);
    EXPECT_DOUBLE_EQ(loops.search_radius_m, 5.5);
    EXPECT_EQ(loops.min_keyframe_gap, 12);
    EXPECT_DOUBLE_EQ(loops.min_time_gap_s, 30.0);
    EXPECT_EQ(loops.submap_window, 4);
    EXPECT_EQ(loops.voxel_sizes_m, (std::vector<double>{0.4, 0.2, 0.1}));
    EXPECT_DOUBLE_EQ(loops.min_inlier_ratio, 0.7);
    EXPECT_FALSE(loops.hold_lone_loops_without_gravity);
    EXPECT_FALSE(loops.no_gravity_cross_check);
    EXPECT_DOUBLE_EQ(loops.cross_check_max_deg, 1.5);
    EXPECT_DOUBLE_EQ(loops.cross_check_max_m, 0.2);
    EXPECT_EQ(loops.min_points, 100);
    EXPECT_DOUBLE_EQ(loops.effective_points, 20.0);
    const backend::LoopClosureConfig defaults;
    EXPECT_DOUBLE_EQ(loops.min_overlap, defaults.min_overlap);  // keys not given keep theirs
    EXPECT_EQ(loops.max_candidates, defaults.max_candidates);

    // In a pipeline config, under graph:; the mode still decides gravity_aligned_keyframes.
    const auto pipeline = LoadPipelineConfig(
        files.Write("pipeline.yaml", "mode: fusion\ngraph:\n  loop_closure: {submap_window: 5}\n"));
    ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
    EXPECT_EQ(pipeline->EffectiveGraph().loops.submap_window, 5);
    EXPECT_TRUE(pipeline->EffectiveGraph().loops.gravity_aligned_keyframes);

    const auto message = [](const auto& result) { return result.status().message(); };
    const auto expect_error = [&](const std::string& name, const std::string& text,
                                  const std::string& says) {
        const auto loaded = LoadGraphConfig(files.Write(name, text));
        ASSERT_FALSE(loaded.ok()) << name;
        EXPECT_NE(message(loaded).find(name), std::string::npos) << message(loaded);
        EXPECT_NE(message(loaded).find(says), std::string::npos) << message(loaded);
    };
    expect_error("unknown.yaml", "loop_closure: {radius_m: 3}\n",
                 "unknown key 'graph.loop_closure.radius_m'");
    expect_error("word.yaml", "loop_closure:\n  submap_window: ten\n",
                 "line 2: key 'graph.loop_closure.submap_window': bad value 'ten'");
    expect_error("nan.yaml", "loop_closure: {min_overlap: .nan}\n",
                 "'graph.loop_closure.min_overlap': bad value");
    expect_error("nan_size.yaml", "loop_closure: {voxel_sizes_m: [0.5, .nan]}\n",
                 "'graph.loop_closure.voxel_sizes_m': bad value");
    expect_error("scalar_sizes.yaml", "loop_closure: {voxel_sizes_m: 0.5}\n",
                 "line 1: key 'graph.loop_closure.voxel_sizes_m': bad value '0.5', expected a "
                 "list of finite sizes");
    expect_error("empty_sizes.yaml", "loop_closure: {voxel_sizes_m: []}\n",
                 "voxel_sizes_m needs at least one size");
    expect_error("section.yaml", "loop_closure: 3\n", "'graph.loop_closure': expected a map");
    expect_error("zero_iterations.yaml", "loop_closure: {max_iterations: 0}\n",
                 "max_iterations must be at least 1");
    expect_error("no_candidates.yaml", "loop_closure: {max_candidates: 0}\n",
                 "max_candidates must be at least 1");
    expect_error("few_points.yaml", "loop_closure: {min_points: 2}\n",
                 "min_points must be at least 6");
    expect_error("inlier.yaml", "loop_closure: {inlier_distance_m: 0}\n",
                 "inlier_distance_m and overlap_distance_m must be positive");
    expect_error("correction.yaml", "loop_closure: {max_correction_deg: -1}\n",
                 "max_correction_deg must be positive");
    expect_error("ratio.yaml", "loop_closure: {min_constraint_ratio: 2}\n",
                 "min_constraint_ratio must be in [0, 1]");
    expect_error("time.yaml", "loop_closure: {min_time_gap_s: -5}\n",
                 "min_time_gap_s must be finite and not negative");
    expect_error("window.yaml", "loop_closure: {submap_window: 30}\n",
                 "min_keyframe_gap must exceed submap_window");
    expect_error("dense_region.yaml", "loop_closure: {dense_region_keyframes: -1}\n",
                 "dense_region_keyframes must not be negative");
    expect_error("dense_tolerance.yaml", "loop_closure: {dense_max_inconsistency_deg: 0}\n",
                 "dense_max_inconsistency_m and dense_max_inconsistency_deg must be positive");
    expect_error("query_window.yaml", "loop_closure: {query_window_keyframes: 30}\n",
                 "query_window_keyframes must be at least 0 and below min_keyframe_gap");
    expect_error("query_voxel.yaml", "loop_closure: {query_voxel_m: -0.1}\n",
                 "query_voxel_m must be finite and not negative");
    expect_error("degenerate.yaml", "loop_closure: {no_gravity_degenerate_ratio: 1.5}\n",
                 "no_gravity_degenerate_ratio must be in [0, 1)");
    expect_error("cross_check.yaml", "loop_closure: {cross_check_max_deg: 0}\n",
                 "cross_check_max_m and cross_check_max_deg must be finite and positive");
    expect_error("cross_check_flag.yaml", "loop_closure: {no_gravity_cross_check: maybe}\n",
                 "'graph.loop_closure.no_gravity_cross_check': bad value");
}

// report.json's "config.graph" (GraphConfigJson) is a graph config: each key, changed on its
// own, loads back (LoadGraphConfig) to the changed value, and nothing else moves.
TEST(LoopGraphConfigTest, TheReportsGraphSettingsLoadBackKeyByKey) {
    const ConfigFiles files("config_json_test");
    const nlohmann::json defaults = GraphConfigJson(LoopGraphConfig{});
    // A valid value other than the default: numbers moved, booleans flipped.
    const auto changed = [](const nlohmann::json& v) -> nlohmann::json {
        if (v.is_boolean()) return !v.get<bool>();
        if (v.is_number_integer()) return v.get<int>() + 1;
        if (v.is_array()) {
            nlohmann::json out = nlohmann::json::array();
            for (const auto& x : v) out.push_back(0.9 * x.get<double>());
            return out;
        }
        const double x = v.get<double>();
        return x > 0.0 ? 0.9 * x : 0.1;
    };
    std::vector<std::pair<std::string, std::string>> keys;  // (section, key)
    for (const auto& [key, value] : defaults.items()) {
        if (key != "loop_closure") keys.emplace_back("", key);
    }
    for (const auto& [key, value] : defaults["loop_closure"].items()) {
        keys.emplace_back("loop_closure", key);
    }
    EXPECT_EQ(keys.size(), 20u + 39u) << "every graph and loop closure setting is reported";
    for (const auto& [section, key] : keys) {
        nlohmann::json edited = defaults;
        nlohmann::json& slot = section.empty() ? edited[key] : edited[section][key];
        slot = changed(slot);
        const std::string file = files.Write(key + ".json", edited.dump());
        const Result<LoopGraphConfig> loaded = LoadGraphConfig(file);
        ASSERT_TRUE(loaded.ok()) << key << ": " << loaded.status().ToString();
        EXPECT_EQ(GraphConfigJson(*loaded), edited) << key;
    }
}

TEST(LoopGraphConfigTest, GraphConfigFilesAreReadKeyByKey) {
    const ConfigFiles files("graph_config_test");
    const auto good = LoadGraphConfig(files.Write("good.yaml",
                                                  "odometry_sigma_m: 0.01\n"
                                                  "odometry_sigma_deg_per_unaided: 0.2\n"
                                                  "loop_information_from_icp: false\n"));
    ASSERT_TRUE(good.ok()) << good.status().ToString();
    EXPECT_DOUBLE_EQ(good->odometry_sigma_m, 0.01);
    EXPECT_DOUBLE_EQ(good->odometry_sigma_deg_per_unaided, 0.2);
    EXPECT_FALSE(good->loop_information_from_icp);
    EXPECT_DOUBLE_EQ(good->odometry_sigma_per_m, LoopGraphConfig{}.odometry_sigma_per_m);

    // The same keys as the `graph:` section of a pipeline config.
    const auto pipeline =
        LoadPipelineConfig(files.Write("pipeline.yaml", "graph:\n  loop_sigma_m: 0.2\n"));
    ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
    EXPECT_DOUBLE_EQ(pipeline->graph.loop_sigma_m, 0.2);

    const auto message = [](const auto& result) { return result.status().message(); };
    const auto unknown = LoadGraphConfig(files.Write("unknown.yaml", "odometry_sigma: 0.01\n"));
    ASSERT_FALSE(unknown.ok());
    EXPECT_NE(message(unknown).find("unknown.yaml"), std::string::npos) << message(unknown);
    EXPECT_NE(message(unknown).find("'graph.odometry_sigma'"), std::string::npos);
    const auto text = LoadGraphConfig(files.Write("text.yaml", "loop_sigma_deg: wide\n"));
    ASSERT_FALSE(text.ok());
    EXPECT_NE(message(text).find("line 1: key 'graph.loop_sigma_deg': bad value 'wide'"),
              std::string::npos)
        << message(text);
    const auto sensor = LoadPipelineConfig(files.Write("sensor.yaml", "sensor:\n  width: [256]\n"));
    ASSERT_FALSE(sensor.ok());
    EXPECT_NE(message(sensor).find("line 2: key 'sensor.width': bad value (a list or a map)"),
              std::string::npos)
        << message(sensor);
    for (const auto& [yaml, says] :
         {std::pair<std::string, std::string>{"loop_sigma_m: 0.2\nloop_sigma_m: 0.3\n",
                                              "line 2: key 'graph.loop_sigma_m' appears twice "
                                              "(first on line 1)"},
          {"loop_closure:\n  submap_window: 5\n  submap_window: 8\n",
           "line 3: key 'graph.loop_closure.submap_window' appears twice"}}) {
        const auto twice = LoadGraphConfig(files.Write("twice.yaml", yaml));
        ASSERT_FALSE(twice.ok()) << yaml;
        EXPECT_NE(message(twice).find(says), std::string::npos) << message(twice);
    }
    const auto pipeline_twice =
        LoadPipelineConfig(files.Write("pipeline_twice.yaml", "mode: sonar\nmode: fusion\n"));
    ASSERT_FALSE(pipeline_twice.ok());
    EXPECT_NE(message(pipeline_twice).find("line 2: key 'mode' appears twice"), std::string::npos)
        << message(pipeline_twice);
    const auto nan = LoadGraphConfig(files.Write("nan.yaml", "depth_sigma_m: .nan\n"));
    EXPECT_FALSE(nan.ok());
    const auto negative =
        LoadGraphConfig(files.Write("negative.yaml", "odometry_sigma_m_per_unaided: -0.1\n"));
    ASSERT_FALSE(negative.ok());
    EXPECT_NE(message(negative).find("per unaided scan"), std::string::npos) << message(negative);
    const auto grazing = LoadGraphConfig(
        files.Write("grazing.yaml", "loop_closure: {surface_max_incidence_deg: 0}\n"));
    ASSERT_FALSE(grazing.ok());
    EXPECT_NE(message(grazing).find("surface_max_incidence_deg must be in (0, 90]"),
              std::string::npos)
        << message(grazing);
    EXPECT_EQ(LoadGraphConfig(files.Path("missing.yaml")).status().code(), ErrorCode::kNotFound);
    const auto complex = LoadGraphConfig(files.Write("complex.yaml", "{[1, 2]: 3}\n"));
    ASSERT_FALSE(complex.ok());
    EXPECT_NE(message(complex).find("complex.yaml: line 1: a key must be a plain name"),
              std::string::npos)
        << message(complex);
    const auto nested = LoadPipelineConfig(files.Write("nested.yaml", "graph: {[a]: 1}\n"));
    ASSERT_FALSE(nested.ok());
    EXPECT_NE(message(nested).find("nested.yaml: line 1: a key must be a plain name"),
              std::string::npos)
        << message(nested);
    const auto list = LoadGraphConfig(files.Write("list.yaml", "- 1\n"));
    ASSERT_FALSE(list.ok());
    EXPECT_NE(message(list).find("the pose graph config must be a YAML map"), std::string::npos);
    const auto section = LoadPipelineConfig(files.Write("section.yaml", "graph: 3\n"));
    ASSERT_FALSE(section.ok());
    EXPECT_NE(message(section).find("'graph': expected a map"), std::string::npos);
}

}  // namespace
}  // namespace sonarmap::engine
