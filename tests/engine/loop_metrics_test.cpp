// Accepted loops against the truth (engine/loop_metrics.hpp): a hand-made loops.csv over a
// known true path, whose every error is known, and the malformed files it must reject.
#include "engine/loop_metrics.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

// Scan i at t = 0.2 i s on a circle of radius 5 m, heading along it, 2 cm higher each scan.
Eigen::Isometry3d TruePose(int i) {
    const double a = 0.1 * i;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(a + kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                 Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d::UnitX()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 0.02 * i);
    return T;
}

class LoopMetricsTest : public ::testing::Test {
  protected:
    void SetUp() override {
        for (int i = 0; i < 80; ++i) {
            stamps_.push_back(0.2 * i);
            ASSERT_TRUE(truth_.Append(0.2 * i, TruePose(i)).ok());
        }
        path_ = (fs::temp_directory_path() /
                 ("sonarmap_loop_metrics_" + std::to_string(::getpid()) + ".csv"))
                    .string();
    }
    void TearDown() override { fs::remove(path_); }

    // A loops.csv row: query and target scans, accepted flag, and the relative pose written.
    static std::string Row(int query_scan, int target_scan, bool accepted,
                           const Eigen::Isometry3d& T) {
        const Eigen::Quaterniond q(T.rotation());
        const Eigen::Vector3d t = T.translation();
        std::string row = "1,0," + std::to_string(query_scan) + "," + std::to_string(target_scan) +
                          ",1.0," + (accepted ? "1" : "0") + ",why,0.9,0.9,0.01,10";
        for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) {
            row += "," + std::to_string(v);
        }
        return row + "\n";
    }
    static Eigen::Isometry3d TrueRelative(int query_scan, int target_scan) {
        return TruePose(target_scan).inverse() * TruePose(query_scan);
    }
    void Write(const std::string& rows) {
        std::ofstream out(path_);
        out << "query,target,query_scan,target_scan,distance_m,accepted,reason,inlier_ratio,"
               "overlap,constraint_ratio,iterations,tx,ty,tz,qx,qy,qz,qw\n"
            << rows;
    }

    std::vector<double> stamps_;
    Trajectory truth_;
    std::string path_;
};

TEST_F(LoopMetricsTest, ScoresEachAcceptedLoopAndCountsTheFalseOnes) {
    // Exact; 0.3 m off in the target's x (true); 0.6 m off (false); 2.5 deg about z (false);
    // 1.5 deg (true); a rejected candidate 10 m off, which must not count.
    Eigen::Isometry3d shifted = TrueRelative(70, 3);
    shifted.translation().x() += 0.3;
    Eigen::Isometry3d far = TrueRelative(71, 4);
    far.translation() += Eigen::Vector3d(0.0, 0.6, 0.0);
    Eigen::Isometry3d turned = TrueRelative(72, 5);
    turned.linear() =
        turned.linear() *
        Eigen::AngleAxisd(2.5 * kPi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d slightly = TrueRelative(73, 6);
    slightly.linear() =
        Eigen::AngleAxisd(1.5 * kPi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() *
        slightly.linear();
    Eigen::Isometry3d rejected = TrueRelative(74, 7);
    rejected.translation().x() += 10.0;
    Write(Row(69, 2, true, TrueRelative(69, 2)) + Row(70, 3, true, shifted) +
          Row(71, 4, true, far) + Row(72, 5, true, turned) + Row(73, 6, true, slightly) +
          Row(74, 7, false, rejected));

    const Result<LoopMetrics> m = EvaluateLoops(path_, stamps_, truth_);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_EQ(m->candidates, 6u);
    EXPECT_EQ(m->accepted, 5u);
    EXPECT_EQ(m->false_loops, 2u);
    ASSERT_EQ(m->loops.size(), 5u);
    const double kTol = 1e-4;  // the CSV keeps 6 decimals
    EXPECT_NEAR(m->loops[0].translation_error_m, 0.0, kTol);
    EXPECT_NEAR(m->loops[0].rotation_error_deg, 0.0, 0.01);
    EXPECT_FALSE(m->loops[0].is_false);
    EXPECT_NEAR(m->loops[1].translation_error_m, 0.3, kTol);
    EXPECT_FALSE(m->loops[1].is_false);
    EXPECT_NEAR(m->loops[2].translation_error_m, 0.6, kTol);
    EXPECT_TRUE(m->loops[2].is_false);
    EXPECT_NEAR(m->loops[3].rotation_error_deg, 2.5, 0.01);
    EXPECT_NEAR(m->loops[3].translation_error_m, 0.0, kTol);
    EXPECT_TRUE(m->loops[3].is_false);
    EXPECT_NEAR(m->loops[4].rotation_error_deg, 1.5, 0.01);
    EXPECT_FALSE(m->loops[4].is_false);
    EXPECT_EQ(m->loops[2].query_scan, 71u);
    EXPECT_EQ(m->loops[2].target_scan, 4u);
    EXPECT_NEAR(m->max_translation_error_m, 0.6, kTol);
    EXPECT_NEAR(m->max_rotation_error_deg, 2.5, 0.01);
    EXPECT_NEAR(m->median_translation_error_m, 0.0, kTol);  // 0, 0.3, 0.6, 0, 0
    EXPECT_NEAR(m->median_rotation_error_deg, 0.0, 0.01);   // 0, 0, 0, 2.5, 1.5

    // Looser thresholds let both through.
    LoopErrorOptions loose;
    loose.false_translation_m = 1.0;
    loose.false_rotation_deg = 3.0;
    const Result<LoopMetrics> l = EvaluateLoops(path_, stamps_, truth_, loose);
    ASSERT_TRUE(l.ok());
    EXPECT_EQ(l->false_loops, 0u);
}

TEST_F(LoopMetricsTest, NoLoopsIsNoError) {
    Write("");
    const Result<LoopMetrics> m = EvaluateLoops(path_, stamps_, truth_);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_EQ(m->candidates, 0u);
    EXPECT_EQ(m->accepted, 0u);
    EXPECT_EQ(m->max_rotation_error_deg, 0.0);
}

TEST_F(LoopMetricsTest, MalformedFilesAreErrorsNamingTheLine) {
    const std::string good = Row(69, 2, true, TrueRelative(69, 2));
    struct Case {
        std::string rows, expect;
    };
    const std::vector<Case> cases = {
        {good + Row(80, 2, true, TrueRelative(69, 2)), "scan 80 is not in the dataset"},
        {good + Row(-1, 2, true, TrueRelative(69, 2)), "scan -1 is not in the dataset"},
        {good + "1,0,69,2,1.0,1,why,0.9,0.9,0.01,10,nan,0,0,0,0,0,1\n", "not a finite number"},
        {good + "1,0,69,2,1.0,1,why,0.9,0.9,0.01,10,0,0,0,0,0,0,0\n", "quaternion is zero"},
        {good + "1,0,69,2,1.0,yes,why,0.9,0.9,0.01,10,0,0,0,0,0,0,1\n", "not an integer"},
        {good + "1,0,69,2\n", "expected"},
    };
    for (const Case& c : cases) {
        Write(c.rows);
        const Result<LoopMetrics> m = EvaluateLoops(path_, stamps_, truth_);
        ASSERT_FALSE(m.ok()) << c.expect;
        EXPECT_NE(m.status().message().find(c.expect), std::string::npos) << m.status().message();
        EXPECT_NE(m.status().message().find(path_ + ":3:"), std::string::npos)
            << m.status().message();
    }
    // A stamp the truth does not cover.
    Write(good);
    std::vector<double> late = stamps_;
    late[69] = 100.0;
    const Result<LoopMetrics> m = EvaluateLoops(path_, late, truth_);
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.status().message().find("scan 69 has no ground-truth pose"), std::string::npos)
        << m.status().message();
    EXPECT_FALSE(EvaluateLoops(path_ + ".missing", stamps_, truth_).ok());
}

}  // namespace
}  // namespace sonarmap::engine
