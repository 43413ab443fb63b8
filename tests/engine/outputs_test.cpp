// loops.csv (engine/outputs.hpp): the loop edge's standard deviations come from the inverse of
// its information, and a candidate never registered leaves them empty.
#include "engine/outputs.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "io/csv.hpp"

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

TEST(LoopsCsvTest, WritesTheLoopEdgesLargestStandardDeviations) {
    std::vector<frontend::Keyframe> keyframes(40);
    for (size_t k = 0; k < keyframes.size(); ++k) keyframes[k].scan_index = 10 * k;

    // Verified: sigmas 0.02 / 0.30 / 0.05 m and 0.5 / 0.2 / 2.0 deg on the axes, with a
    // correlation between x and yaw that makes neither block diagonal.
    backend::LoopCandidate verified;
    verified.query = 35;
    verified.target = 2;
    verified.accepted = true;
    verified.reason = "accepted";
    verified.iterations = 12;
    Eigen::Matrix<double, 6, 1> sigma;
    sigma << 0.02, 0.30, 0.05, 0.5 * kPi / 180, 0.2 * kPi / 180, 2.0 * kPi / 180;
    Eigen::Matrix<double, 6, 6> covariance = sigma.cwiseProduct(sigma).asDiagonal();
    covariance(0, 5) = covariance(5, 0) = 0.5 * sigma(0) * sigma(5);
    verified.information = covariance.inverse();

    // Rejected before registration: its information is the default identity, not a result.
    backend::LoopCandidate unregistered;
    unregistered.query = 36;
    unregistered.target = 3;
    unregistered.reason = "query keyframe has too few points";

    const std::string path =
        (fs::temp_directory_path() / ("sonarmap_loops_" + std::to_string(::getpid()) + ".csv"))
            .string();
    ASSERT_TRUE(WriteLoopsCsv(path, keyframes, {verified, unregistered}).ok());
    const Result<io::CsvTable> table = io::CsvTable::Read(path, {"sigma_m", "sigma_deg"});
    fs::remove(path);
    ASSERT_TRUE(table.ok()) << table.status().message();
    ASSERT_EQ(table->RowCount(), 2u);
    EXPECT_EQ(*table->GetInt(0, "query_scan"), 350);
    EXPECT_NEAR(*table->GetDouble(0, "sigma_m"), 0.30, 1e-6);
    EXPECT_NEAR(*table->GetDouble(0, "sigma_deg"), 2.0, 1e-6);
    EXPECT_EQ(*table->GetString(1, "sigma_m"), "");
    EXPECT_EQ(*table->GetString(1, "sigma_deg"), "");
}

}  // namespace
}  // namespace sonarmap::engine
