// The benchmark report from a hand-made results.json (bench/harness/report.hpp): the false-loop
// cells, the table over seeds, the choice of length-scaling points, each with known figures, and
// which error plots are drawn. Also a suite run's spec through spec.json
// (bench/harness/suite.hpp).
#include "bench/harness/report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bench/harness/suite.hpp"

namespace sonarmap::bench {
namespace {

using nlohmann::json;

json MakeRun(const std::string& dataset, const std::string& scene, int seed,
             const std::string& mode, double end_point_m, const std::string& variant = "default",
             const std::string& group = "accuracy") {
    const std::string id =
        dataset + "/" + mode + (variant == "default" ? std::string() : "/" + variant);
    json r;
    r["spec"] = {{"id", id},     {"group", group}, {"dataset", dataset}, {"scene", scene},
                 {"seed", seed}, {"mode", mode},   {"variant", variant}, {"voxel_m", 0.10},
                 {"peer", ""},   {"length_m", 0.0}};
    r["ok"] = true;
    r["process"] = {{"peak_rss_kb", 1024 * 100}, {"load_average_start", 1.0}};
    r["code"] = {{"git_commit", "abcdef0123456789"}, {"git_dirty", false}};
    r["result"] = {{"scans", 1000},
                   {"scans_per_s", 10.0},
                   {"real_time_factor", 2.0},
                   {"map_wall_s", 100.0},
                   {"loops_accepted", 0},
                   {"stages_s", json::object()},
                   {"trajectory",
                    {{"end_point_error_m", end_point_m},
                     {"ate_rmse_m", end_point_m / 2},
                     {"rte_percent", 1.0},
                     {"path_length_m", 300.0}}}};
    return r;
}

json WithLoops(json r, int accepted, int false_loops) {
    r["result"]["loops_accepted"] = accepted;
    r["result"]["loop_truth"] = {{"accepted", accepted}, {"false", false_loops}};
    return r;
}

json Results(const std::vector<json>& runs) {
    return {{"suite", "full"},
            {"machine", {{"cpu_model", "test"}, {"cores", 2}, {"memory_gb", 1.0}}},
            {"runs", json(runs)}};
}

TEST(ReportTest, LoopsShowHowManyAreFalseAndSumOverSeeds) {
    const json results = Results({
        WithLoops(MakeRun("cave_s1", "cave_loop", 1, "fusion_pgo", 1.0), 5, 1),
        WithLoops(MakeRun("cave_s2", "cave_loop", 2, "fusion_pgo", 3.0), 7, 0),
        MakeRun("cave_s1", "cave_loop", 1, "fusion_odom", 4.0),
        MakeRun("cave_s2", "cave_loop", 2, "fusion_odom", 8.0),
        MakeRun("pier_s1", "pier", 1, "sonar_pgo", 2.0),  // loops never scored
        MakeRun("pier_s2", "pier", 2, "sonar_pgo", 2.0),
    });
    const std::string md = ReportMarkdown(results);
    // Accuracy table: accepted (false) for PGO runs, "?" where not scored, plain for odometry.
    EXPECT_NE(md.find("| cave_s1 | Fusion PGO | 300.0 | 1.000 | 0.500 | 1.00 | 5 (1) |"),
              std::string::npos)
        << md;
    EXPECT_NE(md.find("| pier_s1 | Sonar PGO | 300.0 | 2.000 | 1.000 | 1.00 | 0 (?) |"),
              std::string::npos)
        << md;
    EXPECT_NE(md.find("| cave_s1 | Fusion Odom | 300.0 | 4.000 | 2.000 | 1.00 | 0 |"),
              std::string::npos)
        << md;
    // Over the seeds: mean (range), loops summed with their false count.
    EXPECT_NE(md.find("## Over the seeds"), std::string::npos) << md;
    EXPECT_NE(md.find("| cave | Fusion PGO | 1,2 | 2.000 (1.000-3.000) | 1.000 (0.500-1.500) | "
                      "1.00 (1.00-1.00) | 12 (1) |"),
              std::string::npos)
        << md;
    EXPECT_NE(md.find("| cave | Fusion Odom | 1,2 | 6.000 (4.000-8.000) |"), std::string::npos)
        << md;
    EXPECT_NE(md.find("| pier | Sonar PGO | 1,2 | 2.000 (2.000-2.000) | 1.000 (1.000-1.000) | "
                      "1.00 (1.00-1.00) | 0 (?) |"),
              std::string::npos)
        << md;
}

TEST(ReportTest, NoSeedTableWithOneSeed) {
    const json results =
        Results({WithLoops(MakeRun("cave_s1", "cave_loop", 1, "fusion_pgo", 1.0), 5, 0)});
    EXPECT_EQ(ReportMarkdown(results).find("## Over the seeds"), std::string::npos);
}

TEST(ReportTest, LengthScalingUsesTheScalingGroupsOwnRuns) {
    json x1 = MakeRun("cave300_s1", "cave_loop", 1, "fusion_pgo", 0.1, "length", "scaling");
    json x2 = MakeRun("cave600_s1", "cave_loop", 1, "fusion_pgo", 0.1, "length", "scaling");
    json other = MakeRun("cave700_s1", "cave_loop", 1, "fusion_pgo", 0.1);  // an accuracy run
    x1["result"]["trajectory"]["path_length_m"] = 300.0;
    x2["result"]["trajectory"]["path_length_m"] = 600.0;
    other["result"]["trajectory"]["path_length_m"] = 700.0;
    x1["result"]["map_wall_s"] = 100.0;
    x2["result"]["map_wall_s"] = 200.0;     // linear: b = 1
    other["result"]["map_wall_s"] = 900.0;  // would bend the fit
    const std::string md = ReportMarkdown(Results({x1, x2, other}));
    EXPECT_NE(md.find("| cave300_s1/fusion_pgo/length | 300.0 | 100.0 |"), std::string::npos) << md;
    EXPECT_NE(md.find("| cave600_s1/fusion_pgo/length | 600.0 | 200.0 |"), std::string::npos) << md;
    EXPECT_EQ(md.find("| cave700_s1/fusion_pgo | 700.0 |"), std::string::npos) << md;
    EXPECT_NE(md.find("**b = 1.00**"), std::string::npos) << md;

    // With one scaling run, the accuracy runs of the same scene fill in.
    const std::string fallback = ReportMarkdown(Results({x1, other}));
    EXPECT_NE(fallback.find("| cave700_s1/fusion_pgo | 700.0 | 900.0 |"), std::string::npos)
        << fallback;
}

TEST(ReportTest, SpeedTableSplitsLoopSearchFromVerificationWhereRecorded) {
    json split = MakeRun("cave_s1", "cave_loop", 1, "fusion_pgo", 0.1);
    split["result"]["stages_s"] = {
        {"loop_search_and_verification", 2.0}, {"loop_search", 0.5}, {"verification", 1.5}};
    json old = MakeRun("pier_s1", "pier", 1, "fusion_pgo", 0.1);  // made before the split
    old["result"]["stages_s"] = {{"loop_search_and_verification", 3.0}};
    const std::string md = ReportMarkdown(Results({split, old}));
    EXPECT_NE(md.find("of it: search | of it: verification |"), std::string::npos) << md;
    // 1000 scans: ms per scan = 1e3 * s / 1000.
    EXPECT_NE(md.find("| cave_s1/fusion_pgo | 1000 | - | - | 2.00 | 0.50 | 1.50 |"),
              std::string::npos)
        << md;
    EXPECT_NE(md.find("| pier_s1/fusion_pgo | 1000 | - | - | 3.00 | - | - |"), std::string::npos)
        << md;
}

TEST(ReportTest, OneErrorPlotPerSceneFromItsFirstSeed) {
    std::vector<json> runs;
    for (const char* scene : {"cave300", "cave700", "cavern", "pier", "container"}) {
        for (int seed = 1; seed <= 2; ++seed) {
            json r = MakeRun(std::string(scene) + "_s" + std::to_string(seed), scene, seed,
                             "fusion_pgo", 0.1);
            r["result"]["error_curve"] = {{0.0, 0.0}, {100.0, 0.5}, {200.0, 0.2}};
            runs.push_back(r);
        }
    }
    const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                      ("sonarmap_report_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    const Result<std::vector<std::string>> plots = WritePlots(Results(runs), dir.string());
    ASSERT_TRUE(plots.ok()) << plots.status().ToString();
    std::vector<std::string> errors;
    for (const std::string& p : *plots) {
        if (p.rfind("error_", 0) == 0) errors.push_back(p);
        EXPECT_TRUE(std::filesystem::is_regular_file(dir / p)) << p;
    }
    const std::vector<std::string> expected = {"error_cave300_s1.png", "error_cave700_s1.png",
                                               "error_cavern_s1.png", "error_pier_s1.png",
                                               "error_container_s1.png"};
    EXPECT_EQ(errors, expected);
    std::filesystem::remove_all(dir);
}

// The shape prior's ablation: in both suites, off only there, through the spec file, and a spec
// written before the key existed reads as a run without it.
TEST(SuiteTest, TheShapePriorAblationTurnsOnlyItOff) {
    for (const char* name : {"quick", "full"}) {
        Suite suite;
        ASSERT_TRUE(MakeSuite(name, &suite));
        int found = 0;
        for (const RunSpec& r : suite.runs) {
            json j = RunSpecJson(r);
            RunSpec back;
            ASSERT_TRUE(RunSpecFromJson(j, &back)) << j.dump();
            EXPECT_EQ(back.shape_prior, r.shape_prior) << r.id;
            if (r.variant != "no_shape_prior") {
                EXPECT_TRUE(r.shape_prior) << r.id;
                continue;
            }
            ++found;
            EXPECT_FALSE(r.shape_prior);
            EXPECT_TRUE(r.raycast_validation && r.occupancy_gating && r.use_cones) << r.id;
            EXPECT_EQ(r.id, r.dataset_key + "/fusion_pgo/no_shape_prior");
            j.erase("shape_prior");
            ASSERT_TRUE(RunSpecFromJson(j, &back));
            EXPECT_FALSE(back.shape_prior);
        }
        EXPECT_EQ(found, std::string(name) == "quick" ? 1 : 2) << name;
    }
}

// The ablation with the VIO's learnt scale: in both suites, its window in the run's spec.json
// and back, and a spec written before the key existed reads as a run without it.
TEST(SuiteTest, TheVioScaleAblationKeepsItsWindowThroughTheSpecFile) {
    for (const char* name : {"quick", "full"}) {
        Suite suite;
        ASSERT_TRUE(MakeSuite(name, &suite));
        int found = 0;
        for (const RunSpec& r : suite.runs) {
            if (r.variant != "vio_scale") {
                EXPECT_EQ(r.vio_scale_window_m, 0.0) << r.id;
                continue;
            }
            ++found;
            EXPECT_EQ(r.group, Group::kAblation) << r.id;
            EXPECT_EQ(r.mode, Mode::kFusionPgo) << r.id;
            EXPECT_EQ(r.vio_scale_window_m, 50.0) << r.id;
            EXPECT_EQ(r.id, r.dataset_key + "/fusion_pgo/vio_scale");
            json j = RunSpecJson(r);
            RunSpec back;
            ASSERT_TRUE(RunSpecFromJson(j, &back)) << j.dump();
            EXPECT_EQ(back.vio_scale_window_m, 50.0);
            EXPECT_EQ(back.id, r.id);
            j.erase("vio_scale_window_m");
            ASSERT_TRUE(RunSpecFromJson(j, &back)) << j.dump();
            EXPECT_EQ(back.vio_scale_window_m, 0.0);
        }
        EXPECT_EQ(found, std::string(name) == "quick" ? 1 : 2) << name;  // full: two datasets
    }
}

}  // namespace
}  // namespace sonarmap::bench
