#include "sim/simulate.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/dataset.hpp"

namespace sonarmap::sim {
namespace {

namespace fs = std::filesystem;

class SimulateTest : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = fs::temp_directory_path() /
                ("sonarmap_simulate_test_" + std::to_string(::getpid()) + "_" +
                 ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(root_);
        fs::create_directories(root_);
    }
    void TearDown() override { fs::remove_all(root_); }

    static std::string Read(const fs::path& path) {
        std::ifstream in(path, std::ios::binary);
        std::ostringstream bytes;
        bytes << in.rdbuf();
        return bytes.str();
    }

    fs::path root_;
};

SimulateOptions Short(const std::string& scene, std::uint64_t seed) {
    SimulateOptions options;
    options.scene = scene;
    options.seed = seed;
    options.duration_s = 4.0;
    return options;
}

TEST_F(SimulateTest, SameSeedGivesByteIdenticalDatasets) {
    const auto a = Simulate(Short("cave_loop", 5), (root_ / "a").string());
    const auto b = Simulate(Short("cave_loop", 5), (root_ / "b").string());
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    size_t files = 0;
    for (const auto& entry : fs::recursive_directory_iterator(root_ / "a")) {
        if (!entry.is_regular_file()) continue;
        const fs::path relative = fs::relative(entry.path(), root_ / "a");
        ASSERT_TRUE(fs::exists(root_ / "b" / relative)) << relative;
        EXPECT_EQ(Read(entry.path()), Read(root_ / "b" / relative)) << relative;
        ++files;
    }
    EXPECT_GT(files, 2u * a->scans);  // scans, labels and the rest

    const auto c = Simulate(Short("cave_loop", 6), (root_ / "c").string());
    ASSERT_TRUE(c.ok());
    EXPECT_NE(Read(root_ / "a/scans/000003.png"), Read(root_ / "c/scans/000003.png"));
}

TEST_F(SimulateTest, WritesADatasetTheReaderAccepts) {
    const auto summary = Simulate(Short("pier", 1), (root_ / "pier").string());
    ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    EXPECT_EQ(summary->scans, 19u);  // 4 s at 5 Hz, the first ping at 0.2 s
    const auto dataset = io::Dataset::Open((root_ / "pier").string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    EXPECT_EQ(dataset->ScanCount(), summary->scans);
    const auto scan = dataset->LoadScan(3);
    ASSERT_TRUE(scan.ok()) << scan.status().ToString();
    EXPECT_EQ(scan->range.width, 256);
    EXPECT_GT(scan->range.ValidCount(), 1000);
    const auto labels = dataset->LoadLabels(3);
    ASSERT_TRUE(labels.ok());
    // Labels and ranges agree: no-return pixels are labelled none and only those.
    for (size_t i = 0; i < labels->data.size(); ++i) {
        ASSERT_EQ(labels->data[i] == 0, scan->range.range_m[i] == 0.0f) << i;
    }
    const auto truth = dataset->LoadGroundTruth();
    ASSERT_TRUE(truth.ok());
    EXPECT_EQ(truth->size(), summary->scans);
    EXPECT_DOUBLE_EQ((*truth)[3].stamp_s, dataset->scans()[3].stamp_s);
    const auto prior = dataset->LoadPriorOdometry();
    ASSERT_TRUE(prior.ok());
    EXPECT_GT(prior->size(), 100u);
    const auto depth = dataset->LoadDepth();
    ASSERT_TRUE(depth.ok());
    EXPECT_GT(depth->size(), 30u);
    EXPECT_TRUE(dataset->info().prior_odometry.has_value());
    EXPECT_EQ(dataset->info().metadata.at("scene"), "pier");
}

TEST_F(SimulateTest, BadOptionsAreErrors) {
    SimulateOptions options = Short("atlantis", 1);
    const auto unknown = Simulate(options, (root_ / "x").string());
    ASSERT_FALSE(unknown.ok());
    EXPECT_NE(unknown.status().message().find("cave_loop"), std::string::npos)
        << "the error lists the valid scenes: " << unknown.status().message();
    options = Short("cave_loop", 1);
    options.duration_s = -1.0;
    EXPECT_FALSE(Simulate(options, (root_ / "y").string()).ok());
    options = Short("cave_loop", 1);
    options.sensor.range_max_m = -3.0;
    EXPECT_FALSE(Simulate(options, (root_ / "z").string()).ok());
    EXPECT_FALSE(fs::exists(root_ / "x" / "dataset.yaml"));
}

}  // namespace
}  // namespace sonarmap::sim
