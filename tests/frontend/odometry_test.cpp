// Odometry end to end on short simulated runs, and its bad inputs.
#include "frontend/odometry.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "engine/odometry_run.hpp"
#include "engine/sensor_aiding.hpp"
#include "engine/trajectory_metrics.hpp"
#include "frontend/preprocess.hpp"
#include "io/dataset.hpp"
#include "sim/simulate.hpp"

namespace sonarmap::frontend {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
    // Unique per process: ctest runs the tests of this file in parallel processes.
    const fs::path dir = fs::temp_directory_path() /
                         ("sonarmap_frontend_test_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

// One short cave run (80 s, 400 scans, ~22 m) shared by the tests of this suite. Long enough
// for 10 and 20 m RTE segments: a 40 s run (~14 m) has only one or two 10 m segments, and
// its RTE moved by +-0.2 points with changes that improved every long run.
class OdometryRunTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new fs::path(TempDir("run"));
        sim::SimulateOptions options;
        options.scene = "cave_loop";
        options.seed = 1;
        options.duration_s = 80.0;
        const auto summary = sim::Simulate(options, (*dir_ / "cave").string());
        ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    }
    static void TearDownTestSuite() {
        fs::remove_all(*dir_);
        delete dir_;
    }

    static engine::TrajectoryMetrics Evaluate(const OdometryConfig& config,
                                              engine::OdometryRunSummary* summary = nullptr) {
        const Result<io::Dataset> dataset = io::Dataset::Open((*dir_ / "cave").string());
        EXPECT_TRUE(dataset.ok()) << dataset.status().ToString();
        const Result<engine::OdometryRunResult> run = engine::RunOdometry(*dataset, config);
        EXPECT_TRUE(run.ok()) << run.status().ToString();
        EXPECT_EQ(run->T_world_sonar.size(), dataset->ScanCount());
        EXPECT_GT(run->summary.keyframes, 3u);
        if (summary != nullptr) *summary = run->summary;
        const Result<Trajectory> gt = dataset->LoadGroundTruth();
        const auto metrics = engine::EvaluateTrajectory(run->T_world_sonar, *gt);
        EXPECT_TRUE(metrics.ok()) << metrics.status().ToString();
        EXPECT_GT(metrics->path_length_m, 12.0);
        EXPECT_GT(metrics->rte_segments, 0u);
        return *metrics;
    }

    // One step of RunWithOverturningVio: the scan's index, the step, the VIO increment it was
    // given (none for the first scan) and the previous step's pose.
    struct VioStep {
        size_t index = 0;
        OdometryStep step;
        std::optional<Eigen::Isometry3d> vio_increment;
        Eigen::Isometry3d previous_pose = Eigen::Isometry3d::Identity();
    };

    // The cave run's first `scans` scans through an odometry of `config`, with a VIO that
    // turns `extra_rad` a scan more than the truth about the sonar's z.
    static std::vector<VioStep> RunWithOverturningVio(const OdometryConfig& config, size_t scans,
                                                      double extra_rad) {
        std::vector<VioStep> steps;
        const Result<io::Dataset> dataset = io::Dataset::Open((*dir_ / "cave").string());
        EXPECT_TRUE(dataset.ok()) << dataset.status().ToString();
        if (!dataset.ok()) return steps;
        const Result<Trajectory> truth = dataset->LoadGroundTruth();
        EXPECT_TRUE(truth.ok()) << truth.status().ToString();
        if (!truth.ok()) return steps;
        const Eigen::Isometry3d extra_turn(Eigen::AngleAxisd(extra_rad, Eigen::Vector3d::UnitZ()));
        Odometry odometry(config, dataset->info().sensor);
        std::optional<Eigen::Isometry3d> previous_truth;
        Eigen::Isometry3d previous_pose = Eigen::Isometry3d::Identity();
        for (size_t i = 0; i < scans; ++i) {
            const Result<Scan> scan = dataset->LoadScan(i);
            EXPECT_TRUE(scan.ok()) << scan.status().ToString();
            const std::optional<Eigen::Isometry3d> pose =
                scan.ok() ? truth->Interpolate(scan->stamp_s, 0.1) : std::nullopt;
            EXPECT_TRUE(pose.has_value()) << i;
            if (!pose) return steps;
            ScanAiding aiding;
            if (previous_truth) {
                aiding.vio_increment = previous_truth->inverse() * *pose * extra_turn;
            }
            previous_truth = pose;
            const Result<OdometryStep> step = odometry.Register(*scan, aiding);
            EXPECT_TRUE(step.ok()) << step.status().ToString();
            if (!step.ok()) return steps;
            steps.push_back(VioStep{i, *step, aiding.vio_increment, previous_pose});
            previous_pose = step->T_world_sonar;
        }
        return steps;
    }

    static fs::path* dir_;
};

fs::path* OdometryRunTest::dir_ = nullptr;

TEST_F(OdometryRunTest, SonarOnlyStaysUnderTheDriftTarget) {
    OdometryConfig config;
    const engine::TrajectoryMetrics m = Evaluate(config);
    EXPECT_LT(m.rte_percent, 1.5);
}

TEST_F(OdometryRunTest, SonarWithVioPriorBeatsTheVioPriorAlone) {
    OdometryConfig config;
    config.prior.kind = PriorKind::kVio;
    const engine::TrajectoryMetrics fused = Evaluate(config);
    config.use_sonar = false;
    const engine::TrajectoryMetrics vio = Evaluate(config);
    EXPECT_LT(fused.rte_percent, 0.75);
    EXPECT_LT(fused.rte_percent, vio.rte_percent);
}

// Sonar-only with depth: Eq. (3c) re-levels the local world from depth along the path, and
// holds z without the tilt Eq. (3)'s residual builds up against a tilted map.
TEST_F(OdometryRunTest, SonarOnlyWithDepthIsLevelledByIt) {
    OdometryConfig config;
    config.depth.enabled = true;
    engine::OdometryRunSummary summary;
    const engine::TrajectoryMetrics levelled = Evaluate(config, &summary);
    EXPECT_GT(summary.levelings, 30u);  // every 10 scans once 3 m are behind
    // Measured here: z RMSE 0.015 m levelled, 0.071 m with Eq. (3) (depth.level_gain 0);
    // RTE 0.69 / 0.52 %: on 22 m the tilt has not run away yet.
    EXPECT_LT(levelled.z_rmse_m, 0.03);
    EXPECT_LT(levelled.rte_percent, 1.5);
}

// Sonar-only registration runs on the cv_ settings (RegistrationConfig), the VIO-aided one on
// the plain ones: capping cv_max_iterations at 1 caps the constant-velocity run only.
TEST_F(OdometryRunTest, SonarOnlyRegistersWithTheConstantVelocitySettings) {
    const Result<io::Dataset> dataset = io::Dataset::Open((*dir_ / "cave").string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    OdometryConfig config;
    config.registration.cv_max_iterations = 1;
    const auto sonar_only = engine::RunOdometry(*dataset, config);
    ASSERT_TRUE(sonar_only.ok()) << sonar_only.status().ToString();
    EXPECT_GT(sonar_only->summary.registered, 300u);
    EXPECT_DOUBLE_EQ(sonar_only->summary.mean_iterations, 1.0);
    config.prior.kind = PriorKind::kVio;
    const auto aided = engine::RunOdometry(*dataset, config);
    ASSERT_TRUE(aided.ok()) << aided.status().ToString();
    EXPECT_GT(aided->summary.mean_iterations, 2.0);
}

// A VIO run's gap scans register with the cv_ settings too (cv_keys_in_vio_gaps): the run's own
// scans, the true increments as the VIO, a 4 s gap in the middle. With max_iterations 1 and
// cv_max_iterations 60, only the gap scans may take more than one step, and only when the key
// is on.
TEST_F(OdometryRunTest, VioGapScansRegisterWithTheConstantVelocitySettings) {
    const Result<io::Dataset> dataset = io::Dataset::Open((*dir_ / "cave").string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    const Result<Trajectory> truth = dataset->LoadGroundTruth();
    ASSERT_TRUE(truth.ok()) << truth.status().ToString();
    const size_t gap_begin = 150, gap_end = 170;
    auto run = [&](bool cv_keys_in_gaps, int* gap_multi_step, int* aided_multi_step) {
        OdometryConfig config;
        config.prior.kind = PriorKind::kVio;
        config.registration.max_iterations = 1;
        config.registration.cv_max_iterations = 60;
        config.registration.cv_keys_in_vio_gaps = cv_keys_in_gaps;
        std::optional<Eigen::Isometry3d> previous;
        Odometry odometry(config, dataset->info().sensor);
        *gap_multi_step = *aided_multi_step = 0;
        for (size_t i = 0; i < 200; ++i) {
            const Result<Scan> scan = dataset->LoadScan(i);
            ASSERT_TRUE(scan.ok()) << scan.status().ToString();
            const std::optional<Eigen::Isometry3d> pose = truth->Interpolate(scan->stamp_s, 0.1);
            ASSERT_TRUE(pose.has_value()) << i;
            ScanAiding aiding;
            const bool in_gap = i >= gap_begin && i < gap_end;
            if (previous && !in_gap) aiding.vio_increment = previous->inverse() * *pose;
            previous = pose;
            const Result<OdometryStep> step = odometry.Register(*scan, aiding);
            ASSERT_TRUE(step.ok()) << step.status().ToString();
            ASSERT_EQ(step->fallback, in_gap) << i;
            if (step->iterations > 1) ++(in_gap ? *gap_multi_step : *aided_multi_step);
        }
    };
    int gap_multi_step = 0, aided_multi_step = 0;
    run(true, &gap_multi_step, &aided_multi_step);
    EXPECT_GE(gap_multi_step, 10);  // of the 20 gap scans
    EXPECT_EQ(aided_multi_step, 0);
    run(false, &gap_multi_step, &aided_multi_step);
    EXPECT_EQ(gap_multi_step, 0);
    EXPECT_EQ(aided_multi_step, 0);
}

// prior.vio_startup_scans: the first scans of a VIO-aided run are the VIO's prediction, chained
// exactly and unregistered (not counted as skipped); from then on they register. The VIO here
// turns 0.5 deg a scan more than the truth, so a registered scan would differ.
TEST_F(OdometryRunTest, VioStartupScansFollowTheVioUnregistered) {
    for (const int startup : {0, 5}) {
        OdometryConfig config;
        config.prior.kind = PriorKind::kVio;
        config.prior.vio_startup_scans = startup;
        const std::vector<VioStep> steps = RunWithOverturningVio(config, 8, 0.5 * M_PI / 180.0);
        ASSERT_EQ(steps.size(), 8u);
        for (const VioStep& at : steps) {
            const size_t i = at.index;
            const bool expect_startup = i >= 1 && static_cast<int>(i) < startup;
            EXPECT_EQ(at.step.startup, expect_startup) << startup << " " << i;
            EXPECT_FALSE(at.step.skipped) << startup << " " << i;
            if (i == 0) continue;
            EXPECT_EQ(at.step.registered, !expect_startup) << startup << " " << i;
            const Eigen::Isometry3d chained = at.previous_pose * *at.vio_increment;
            const Eigen::Isometry3d& T = at.step.T_world_sonar;
            const double off_m = (T.translation() - chained.translation()).norm();
            const double off_rad =
                Eigen::AngleAxisd(chained.linear().transpose() * T.linear()).angle();
            if (expect_startup) {
                EXPECT_LT(off_m, 1e-9) << i;
                EXPECT_LT(off_rad, 1e-9) << i;
            } else {
                EXPECT_GT(off_m + off_rad, 1e-6) << "registered: not the prediction itself " << i;
            }
        }
    }
    OdometryConfig bad;
    bad.prior.vio_startup_scans = -1;
    std::string why;
    EXPECT_FALSE(bad.IsValid(&why));
    EXPECT_NE(why.find("prior.vio_startup_scans"), std::string::npos) << why;
}

// prior.vio_startup_rotation_scans / _weight: over a run's first scans the VIO's rotation holds
// the registration with the start-up weight, and after them with vio_rotation_weight. The VIO
// here turns 0.5 deg a scan more than the truth: with a start-up weight far above the scan's
// own evidence the first scans turn as the VIO does; with the start-up off, or after it, the
// registration takes most of the extra turn back out.
TEST_F(OdometryRunTest, TheFirstScansHoldTheVioRotationWithTheStartupWeight) {
    const double extra_rad = 0.5 * M_PI / 180.0;
    for (const int startup : {0, 4}) {
        OdometryConfig config;
        config.prior.kind = PriorKind::kVio;
        config.prior.vio_startup_rotation_scans = startup;
        config.prior.vio_startup_rotation_weight = 1e12;
        const std::vector<VioStep> steps = RunWithOverturningVio(config, 8, extra_rad);
        ASSERT_EQ(steps.size(), 8u);
        for (const VioStep& at : steps) {
            if (at.index == 0) continue;
            ASSERT_TRUE(at.step.registered) << startup << " " << at.index;
            // The registered turn against the VIO's, both from the previous pose.
            const Eigen::Matrix3d turn =
                at.previous_pose.linear().transpose() * at.step.T_world_sonar.linear();
            const double off_rad =
                Eigen::AngleAxisd(at.vio_increment->linear().transpose() * turn).angle();
            if (static_cast<int>(at.index) < startup) {
                EXPECT_LT(off_rad, 0.02 * extra_rad) << "held to the VIO " << at.index;
            } else {
                EXPECT_GT(off_rad, 0.5 * extra_rad)
                    << "the scan's own turn " << startup << " " << at.index;
            }
        }
    }
    // The start-up never loosens the hold: with vio_rotation_weight above the start-up weight
    // the first scans keep the stiffer one.
    OdometryConfig stiff;
    stiff.prior.kind = PriorKind::kVio;
    stiff.prior.vio_rotation_weight = 1e12;
    stiff.prior.vio_startup_rotation_scans = 4;
    stiff.prior.vio_startup_rotation_weight = 0.0;
    const std::vector<VioStep> held = RunWithOverturningVio(stiff, 4, extra_rad);
    ASSERT_EQ(held.size(), 4u);
    for (const VioStep& at : held) {
        if (at.index == 0) continue;
        const Eigen::Matrix3d turn =
            at.previous_pose.linear().transpose() * at.step.T_world_sonar.linear();
        EXPECT_LT(Eigen::AngleAxisd(at.vio_increment->linear().transpose() * turn).angle(),
                  0.02 * extra_rad)
            << at.index;
    }
    for (const auto& [scans, weight] :
         {std::pair<int, double>{-1, 1e5}, {150, -1.0}, {150, std::nan("")}}) {
        OdometryConfig bad;
        bad.prior.vio_startup_rotation_scans = scans;
        bad.prior.vio_startup_rotation_weight = weight;
        std::string why;
        EXPECT_FALSE(bad.IsValid(&why)) << scans << " " << weight;
        EXPECT_NE(why.find(scans < 0 ? "prior.vio_startup_rotation_scans"
                                     : "prior.vio_startup_rotation_weight"),
                  std::string::npos)
            << why;
    }
}

// Eq. (10b, 10c) on the cave run: a VIO whose translations are 5 % long (the true increments,
// their translations stretched). The registration removes most of that from each scan, but not
// all of it. The learnt correction approaches 1 / 1.05, and once it has (the run's second half,
// ~11 m) the odometry's chord over that half is nearer the truth's length than without it.
TEST_F(OdometryRunTest, TheVioScaleIsLearntFromTheRegistration) {
    const Result<io::Dataset> dataset = io::Dataset::Open((*dir_ / "cave").string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    const Result<Trajectory> truth = dataset->LoadGroundTruth();
    ASSERT_TRUE(truth.ok()) << truth.status().ToString();
    const double vio_scale = 1.05;
    const size_t n = dataset->ScanCount(), half = n / 2;
    // The learnt scale, and the error in % of the second half's chord, of a run with this window.
    auto run = [&](double window_m, double* scale, double* chord_error_percent) {
        OdometryConfig config;
        config.prior.kind = PriorKind::kVio;
        config.prior.vio_scale_window_m = window_m;
        Odometry odometry(config, dataset->info().sensor);
        std::optional<Eigen::Isometry3d> previous_truth;
        Eigen::Vector3d estimate_half = Eigen::Vector3d::Zero(),
                        truth_half = Eigen::Vector3d::Zero();
        for (size_t i = 0; i < n; ++i) {
            const Result<Scan> scan = dataset->LoadScan(i);
            ASSERT_TRUE(scan.ok()) << scan.status().ToString();
            const std::optional<Eigen::Isometry3d> pose = truth->Interpolate(scan->stamp_s, 0.1);
            ASSERT_TRUE(pose.has_value()) << i;
            ScanAiding aiding;
            if (previous_truth) {
                Eigen::Isometry3d increment = previous_truth->inverse() * *pose;
                increment.translation() *= vio_scale;
                aiding.vio_increment = increment;
            }
            previous_truth = pose;
            const double scale_before = odometry.VioScale();
            const Result<OdometryStep> step = odometry.Register(*scan, aiding);
            ASSERT_TRUE(step.ok()) << step.status().ToString();
            // The step reports the correction its prediction used, learnt from earlier scans.
            ASSERT_DOUBLE_EQ(step->vio_scale, scale_before) << i;
            if (i == half) {
                estimate_half = step->T_world_sonar.translation();
                truth_half = pose->translation();
            } else if (i + 1 == n) {
                const double true_m = (pose->translation() - truth_half).norm();
                ASSERT_GT(true_m, 8.0);
                *chord_error_percent =
                    100.0 *
                    ((step->T_world_sonar.translation() - estimate_half).norm() / true_m - 1.0);
            }
        }
        *scale = odometry.VioScale();
    };
    double off_scale = 0.0, off_error = 0.0, on_scale = 0.0, on_error = 0.0;
    run(0.0, &off_scale, &off_error);
    run(10.0, &on_scale, &on_error);
    EXPECT_DOUBLE_EQ(off_scale, 1.0);
    EXPECT_NEAR(on_scale * vio_scale, 1.0, 0.01) << on_scale;
    // Measured here: the second half's chord 0.62 % long without, -0.01 % with (c = 0.958).
    EXPECT_GT(off_error, 0.3);  // the share of the 5 % that ICP keeps
    EXPECT_LT(std::abs(on_error), 0.5 * off_error);

    // The keys' bad values are refused by name.
    const auto refused = [](const OdometryConfig& config, const std::string& key) {
        std::string why;
        EXPECT_FALSE(config.IsValid(&why)) << key;
        EXPECT_NE(why.find(key), std::string::npos) << why;
    };
    OdometryConfig bad;
    bad.prior.vio_scale_window_m = -1.0;
    refused(bad, "prior.vio_scale_window_m");
    bad = OdometryConfig{};
    bad.prior.vio_scale_min_step_m = 0.0;
    refused(bad, "prior.vio_scale_min_step_m");
    bad = OdometryConfig{};
    bad.prior.vio_scale_max_error = 0.5;
    refused(bad, "prior.vio_scale_max_error");
    bad.prior.vio_scale_max_error = std::numeric_limits<double>::quiet_NaN();
    refused(bad, "prior.vio_scale_max_error");
}

// The gyro through a VIO gap: the simulated dataset's gyro.csv, integrated by the engine's
// SensorAiding, gives the rotation of the gap's scans (prior.gyro_in_vio_gaps), Eq. (8) the
// translation. Without the sonar the pose is the prediction itself, so the test sees it alone:
// over a 3 s gap (the simulated VIO's are 1-4 s) in a turn the gyro's rotation stays within
// its noise and bias, constant velocity's does not. The gyro is not used where the VIO gives an
// increment, nor without the key, nor in a run without the VIO unless prior.gyro_without_vio.
TEST_F(OdometryRunTest, TheGyroTurnsTheScansOfAVioGap) {
    const Result<io::Dataset> dataset = io::Dataset::Open((*dir_ / "cave").string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    const Result<Trajectory> truth = dataset->LoadGroundTruth();
    ASSERT_TRUE(truth.ok()) << truth.status().ToString();
    const Result<std::vector<io::GyroSample>> gyro = dataset->LoadGyro();
    ASSERT_TRUE(gyro.ok()) << gyro.status().ToString();
    const size_t gap_begin = 200, gap_end = 215, n = 216;
    // Rotation error over the gap (from the scan before it to its end) against the truth,
    // deg; counts the scans using the gyro.
    auto run = [&](PriorKind kind, bool in_gaps, bool without_vio, int* gyro_scans) {
        OdometryConfig config;
        config.prior.kind = kind;
        config.prior.gyro_in_vio_gaps = in_gaps;
        config.prior.gyro_without_vio = without_vio;
        config.use_sonar = false;
        engine::SensorAiding sensors(config.prior, Eigen::Isometry3d::Identity(), 0.0);
        size_t next_gyro = 0;
        const std::optional<Eigen::Isometry3d> first =
            truth->Interpolate(dataset->scans()[0].stamp_s, 0.1);
        EXPECT_TRUE(first.has_value());
        Odometry odometry(config, dataset->info().sensor, first.value_or(Eigen::Isometry3d()));
        std::optional<Eigen::Isometry3d> previous_truth;
        std::optional<double> previous_stamp;
        Eigen::Isometry3d last = Eigen::Isometry3d::Identity();
        Eigen::Isometry3d before_gap = last, truth_before_gap = last;
        *gyro_scans = 0;
        for (size_t i = 0; i < n; ++i) {
            const double stamp = dataset->scans()[i].stamp_s;
            while (next_gyro < gyro->size() &&
                   (next_gyro == 0 || (*gyro)[next_gyro - 1].stamp_s < stamp)) {
                EXPECT_TRUE(
                    sensors.PushGyro((*gyro)[next_gyro].stamp_s, (*gyro)[next_gyro].rate_rad_s)
                        .ok());
                ++next_gyro;
            }
            const Result<Scan> scan = dataset->LoadScan(i);
            EXPECT_TRUE(scan.ok()) << scan.status().ToString();
            const std::optional<Eigen::Isometry3d> pose = truth->Interpolate(stamp, 0.1);
            EXPECT_TRUE(pose.has_value()) << i;
            ScanAiding aiding = sensors.ForScan(stamp, previous_stamp, false, false);
            const bool in_gap = i >= gap_begin && i < gap_end;
            if (kind == PriorKind::kVio && previous_truth && !in_gap) {
                aiding.vio_increment = previous_truth->inverse() * *pose;
            }
            EXPECT_EQ(aiding.gyro_rotation.has_value(), i > 0) << i;
            const Result<OdometryStep> step = odometry.Register(*scan, aiding);
            EXPECT_TRUE(step.ok()) << step.status().ToString();
            if (step->used_gyro) ++*gyro_scans;
            EXPECT_FALSE(step->used_gyro && step->used_vio) << i;
            previous_truth = pose;
            previous_stamp = stamp;
            last = step->T_world_sonar;
            if (i + 1 == gap_begin) {
                before_gap = last;
                truth_before_gap = *pose;
            }
            sensors.Forget(stamp);
        }
        const Eigen::Matrix3d turn = (before_gap.inverse() * last).linear();
        const Eigen::Matrix3d true_turn = (truth_before_gap.inverse() * *previous_truth).linear();
        return Eigen::AngleAxisd(true_turn.transpose() * turn).angle() * 180.0 / M_PI;
    };
    int gyro_scans = 0;
    const double gyro_deg = run(PriorKind::kVio, true, false, &gyro_scans);
    EXPECT_EQ(gyro_scans, static_cast<int>(gap_end - gap_begin));
    // 3 s of a 0.05 deg/s-per-axis bias (~0.26 deg expected) and 0.014 deg/s/sqrt(Hz) noise;
    // measured 0.23 deg, where constant velocity is off by 11 deg.
    EXPECT_LT(gyro_deg, 0.4);
    const double cv_deg = run(PriorKind::kVio, false, false, &gyro_scans);
    EXPECT_EQ(gyro_scans, 0);
    EXPECT_GT(cv_deg, 10.0 * gyro_deg) << "the gap's turn is not constant";
    run(PriorKind::kConstantVelocity, true, false, &gyro_scans);
    EXPECT_EQ(gyro_scans, 0) << "sonar-only stays sonar-only";
    const double sonar_gyro_deg = run(PriorKind::kConstantVelocity, false, true, &gyro_scans);
    EXPECT_EQ(gyro_scans, static_cast<int>(n - 1));
    EXPECT_LT(sonar_gyro_deg, 0.4);  // the same 3 s, the gyro alone from the first scan on
    OdometryConfig bad;
    bad.prior.gyro_rotation_weight = -1.0;
    std::string why;
    EXPECT_FALSE(bad.IsValid(&why));
    // A gyro rotation that is not one is refused, naming the scan.
    Odometry odometry(OdometryConfig{}, dataset->info().sensor);
    const Result<Scan> scan = dataset->LoadScan(0);
    ASSERT_TRUE(scan.ok()) << scan.status().ToString();
    ScanAiding nan_aiding;
    nan_aiding.gyro_rotation = Eigen::Matrix3d::Constant(std::nan(""));
    const Result<OdometryStep> refused = odometry.Register(*scan, nan_aiding);
    EXPECT_EQ(refused.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(refused.status().message().find("scan 0: the gyro rotation is not a finite rotation"),
              std::string::npos)
        << refused.status().ToString();
    ScanAiding scaled;
    scaled.gyro_rotation = 2.0 * Eigen::Matrix3d::Identity();
    EXPECT_FALSE(odometry.Register(*scan, scaled).ok());
}

TEST_F(OdometryRunTest, VioPriorOnADatasetWithoutOneIsAnError) {
    // The same scans with the prior removed from dataset.yaml.
    const fs::path copy = *dir_ / "no_prior";
    fs::remove_all(copy);
    fs::copy(*dir_ / "cave", copy, fs::copy_options::recursive);
    std::ifstream in(copy / "dataset.yaml");
    std::string yaml, line;
    bool skipping = false;
    while (std::getline(in, line)) {
        if (line.rfind("prior_odometry:", 0) == 0)
            skipping = true;
        else if (!line.empty() && line[0] != ' ')
            skipping = false;
        if (!skipping) yaml += line + "\n";
    }
    in.close();
    std::ofstream(copy / "dataset.yaml") << yaml;
    const Result<io::Dataset> dataset = io::Dataset::Open(copy.string());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    ASSERT_FALSE(dataset->info().prior_odometry.has_value());
    OdometryConfig config;
    config.prior.kind = PriorKind::kVio;
    const auto run = engine::RunOdometry(*dataset, config);
    ASSERT_FALSE(run.ok());
    EXPECT_EQ(run.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(run.status().message().find("prior"), std::string::npos);
}

// The direction table Odometry keeps (PixelDirections) changes nothing but the speed.
TEST(PreprocessTest, TabulatedDirectionsGiveTheSamePointsBitForBit) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    Scan scan;
    scan.range = RangeImage(sensor.width, sensor.height);
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            // A tilted wall with a hole: returns, gaps and depth edges.
            const bool hole = std::abs(px - 100) < 10 && std::abs(py - 30) < 6;
            scan.range.at(px, py) = hole ? 0.0f : static_cast<float>(4.0 + 0.02 * px + 0.05 * py);
        }
    }
    const PreprocessConfig config;
    const std::vector<Eigen::Vector3d> plain = Preprocess(scan, sensor, config);
    const std::vector<Eigen::Vector3d> table =
        Preprocess(scan, sensor, PixelDirections(sensor), config);
    ASSERT_GT(plain.size(), 10000u);
    ASSERT_EQ(plain.size(), table.size());
    for (size_t i = 0; i < plain.size(); ++i) ASSERT_EQ(plain[i], table[i]) << "point " << i;
    // A table of another sensor's size is not used.
    const std::vector<Eigen::Vector3d> wrong(7, Eigen::Vector3d::UnitX());
    EXPECT_EQ(Preprocess(scan, sensor, wrong, config), plain);
}

// The rows are preprocessed in parallel and joined: the points still come in pixel order, row
// by row, each where SensorModel::PixelToPoint puts its pixel. A smooth wall, so every return
// passes the neighbourhood test; the footprint test off.
TEST(PreprocessTest, PointsComeInPixelOrder) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    Scan scan;
    scan.range = RangeImage(sensor.width, sensor.height);
    std::vector<Eigen::Vector3d> expected;
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            const bool silent = (px * 7 + py * 3) % 29 == 0;  // scattered no-returns
            const float r = silent ? 0.0f : static_cast<float>(5.0 + 0.01 * px + 0.02 * py);
            scan.range.at(px, py) = r;
            if (!silent) expected.push_back(sensor.PixelToPoint(px, py, r));
        }
    }
    PreprocessConfig config;
    config.column_fit_rows = 0;
    const std::vector<Eigen::Vector3d> points = Preprocess(scan, sensor, config);
    ASSERT_EQ(points.size(), expected.size());
    for (size_t i = 0; i < points.size(); ++i) {
        ASSERT_NEAR((points[i] - expected[i]).norm(), 0.0, 1e-12) << "point " << i;
    }
}

// A slanted plane m . p = 4 m (m = (1, 0, 0.9): 3-11 m away, ~0.08 m of range a row), above a
// depth step to a surface 3 m farther in the top 10 rows. Every 5th pixel of every 5th row from
// 15 to 55 (`off_axis`) reports the plane's range 1.5 rows towards its nearer side instead of
// its axis's, as a footprint's off-axis echo does (preprocess.hpp); the rest are exact. (Below
// row 55, at the sides, the plane's range grows by ~0.3 m a row, and a neighbour 1 row away on
// the far side falls outside the tolerance: such a return is not judged, preprocess.hpp.)
struct FootprintScan {
    Scan scan;
    size_t returns = 0, off_axis = 0;
};
FootprintScan SlantedPlaneWithOffAxisEchoes(const SensorModel& sensor) {
    const Eigen::Vector3d m(1.0, 0.0, 0.9);
    const auto plane_range = [&](double px, double py) {
        return 4.0 / m.dot(sensor.Direction(px, py));
    };
    FootprintScan out;
    out.scan.range = RangeImage(sensor.width, sensor.height);
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            double r = plane_range(px, py) + (py < 10 ? 3.0 : 0.0);
            if (px % 5 == 0 && py % 5 == 0 && py >= 15 && py <= 55) {
                r = std::min(plane_range(px, py - 1.5), plane_range(px, py + 1.5));
                ++out.off_axis;
            }
            out.scan.range.at(px, py) = static_cast<float>(r);
            ++out.returns;
        }
    }
    return out;
}

// The footprint test drops exactly the off-axis echoes: not their neighbours, whose fits they
// enter, and not the returns beside the depth step, which have too few neighbours on their
// surface to judge. Without it every return is kept.
TEST(PreprocessTest, TheFootprintTestDropsTheEchoesFromOffTheAxis) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const FootprintScan input = SlantedPlaneWithOffAxisEchoes(sensor);
    ASSERT_GT(input.off_axis, 400u);
    PreprocessConfig config;
    config.column_fit_rows = 0;
    const size_t all = Preprocess(input.scan, sensor, config).size();
    EXPECT_GT(all, input.returns - 10) << "the isolated-pixel test keeps (nearly) every return";
    config.column_fit_rows = 2;
    config.column_fit_reangle_rows = 0.0;  // the points where they were, to find them below
    const std::vector<Eigen::Vector3d> kept = Preprocess(input.scan, sensor, config);
    EXPECT_EQ(kept.size(), all - input.off_axis);
    // None of the kept points is an off-axis one: each lies on its plane or the far surface.
    const Eigen::Vector3d m(1.0, 0.0, 0.9);
    for (const Eigen::Vector3d& p : kept) {
        const double on_plane = std::abs(m.dot(p) - 4.0);
        const double on_far = std::abs(m.dot(p) - 4.0 * (p.norm() / (p.norm() - 3.0)));
        double px = 0.0, py = 0.0;
        sensor.PointToPixel(p, &px, &py);
        ASSERT_LT(std::min(on_plane, on_far), 1e-4) << "pixel " << px << ", " << py;
    }
    // A wide tolerance lets them through again.
    config.column_fit_tolerance_rows = 3.0;
    EXPECT_EQ(Preprocess(input.scan, sensor, config).size(), all);
}

// The plane m . p = 4 with every echo from up to +-0.3 rows off its pixel's axis (a fixed
// pseudo-random offset per pixel).
Scan PlaneWithScatteredEchoes(const SensorModel& sensor, const Eigen::Vector3d& m) {
    Scan scan;
    scan.range = RangeImage(sensor.width, sensor.height);
    std::uint64_t state = 12345;
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            const double rows_off = 0.6 * (static_cast<double>(state >> 11) * 0x1p-53 - 0.5);
            scan.range.at(px, py) =
                static_cast<float>(4.0 / m.dot(sensor.Direction(px, py + rows_off)));
        }
    }
    return scan;
}

// Re-angling puts echoes that came from a little off their beam's axis back near the surface,
// at the pitch where their column's fit meets their range. Every echo of a slanted plane here
// comes from up to +-0.3 rows off its axis (within the test's tolerance: all are kept); placed on
// the axis they scatter off the plane, re-angled they scatter less. The offset is capped.
TEST(PreprocessTest, ReanglingPutsTheEchoesFromOffTheAxisBackNearTheSurface) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Eigen::Vector3d m(1.0, 0.0, 0.9);
    const Scan scan = PlaneWithScatteredEchoes(sensor, m);
    const auto rms_off_plane = [&](const PreprocessConfig& config, size_t* kept) {
        const std::vector<Eigen::Vector3d> points = Preprocess(scan, sensor, config);
        double sum = 0.0;
        for (const Eigen::Vector3d& p : points) sum += std::pow((m.dot(p) - 4.0) / m.norm(), 2);
        *kept = points.size();
        return std::sqrt(sum / static_cast<double>(points.size()));
    };
    PreprocessConfig config;
    config.column_fit_rows = 0;
    size_t all = 0, kept = 0;
    rms_off_plane(config, &all);
    config.column_fit_rows = 2;
    config.column_fit_reangle_rows = 0.0;
    const double on_axis = rms_off_plane(config, &kept);
    EXPECT_EQ(kept, all) << "0.3 rows is within the tolerance: every return is kept";
    config.column_fit_reangle_rows = 0.5;
    config.column_fit_reangle_max_m_per_row = 1.0;  // the plane's range changes 0.04-0.13 m a row
    const double reangled = rms_off_plane(config, &kept);
    EXPECT_EQ(kept, all);
    config.column_fit_reangle_rows = 0.05;
    const double capped = rms_off_plane(config, &kept);
    EXPECT_GT(on_axis, 0.004) << "on the axis, the echoes scatter off the plane";
    EXPECT_LT(reangled, 0.6 * on_axis);
    EXPECT_LT(capped, on_axis);
    EXPECT_GT(capped, reangled);
    // Grazed surfaces are left on the axis: with no slope allowed, nothing moves.
    config.column_fit_reangle_rows = 0.5;
    config.column_fit_reangle_max_m_per_row = 0.0;
    EXPECT_EQ(rms_off_plane(config, &kept), on_axis);
    // The default limit re-angles only where the plane is seen less obliquely.
    config.column_fit_reangle_max_m_per_row = PreprocessConfig{}.column_fit_reangle_max_m_per_row;
    const double limited = rms_off_plane(config, &kept);
    EXPECT_LT(limited, on_axis);
    EXPECT_GT(limited, reangled);
    // The direction table gives the same re-angled points (rows blended) as the sensor's angles.
    config.column_fit_reangle_rows = 0.5;
    config.column_fit_reangle_max_m_per_row = 1.0;
    const std::vector<Eigen::Vector3d> from_angles = Preprocess(scan, sensor, config);
    const std::vector<Eigen::Vector3d> from_table =
        Preprocess(scan, sensor, PixelDirections(sensor), config);
    ASSERT_EQ(from_table.size(), from_angles.size());
    double worst_m = 0.0;
    for (size_t i = 0; i < from_table.size(); ++i) {
        worst_m = std::max(worst_m, (from_table[i] - from_angles[i]).norm());
    }
    EXPECT_LT(worst_m, 1e-5);
    std::printf(
        "rms off the plane: on the axis %.4f m, re-angled %.4f m, capped %.4f m, "
        "limited %.4f m\n",
        on_axis, reangled, capped, limited);
}

// A column whose range does not change (a surface met head-on, here a sphere about the sonar)
// with column_fit_noise_m 0 says nothing about where its echoes came from: they stay on their
// axes, finite, instead of 0 / 0.
TEST(PreprocessTest, ReanglingLeavesAHeadOnSurfaceOnTheAxisWithoutNoise) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    Scan scan;
    scan.range = RangeImage(sensor.width, sensor.height);
    for (float& r : scan.range.range_m) r = 6.0f;
    PreprocessConfig config;
    config.column_fit_rows = 2;
    config.column_fit_noise_m = 0.0;
    config.column_fit_reangle_rows = 0.5;
    for (const bool tabulated : {false, true}) {
        const std::vector<Eigen::Vector3d> points =
            tabulated ? Preprocess(scan, sensor, PixelDirections(sensor), config)
                      : Preprocess(scan, sensor, config);
        ASSERT_EQ(points.size(), scan.range.range_m.size());
        for (size_t i = 0; i < points.size(); ++i) {
            const int px = static_cast<int>(i % sensor.width);
            const int py = static_cast<int>(i / sensor.width);
            ASSERT_TRUE(points[i].allFinite()) << "pixel " << px << ", " << py;
            ASSERT_LT((points[i] - sensor.PixelToPoint(px, py, 6.0)).norm(), 1e-9);
        }
    }
}

// With the defaults, a sonar-only run re-angles its returns and a VIO run places every return
// on its axis, exactly as without the footprint test (fusion odometry is unchanged by it).
TEST(OdometryTest, ReanglingRunsOnlyInSonarOnlyRunsByDefault) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Scan scan = PlaneWithScatteredEchoes(sensor, Eigen::Vector3d(1.0, 0.0, 0.9));
    PreprocessConfig on_axis;
    on_axis.column_fit_rows = 0;
    OdometryConfig config;
    config.prior.kind = PriorKind::kVio;
    EXPECT_EQ(Preprocess(scan, sensor, PreprocessFor(config)), Preprocess(scan, sensor, on_axis));
    config.prior.kind = PriorKind::kConstantVelocity;
    const std::vector<Eigen::Vector3d> sonar_only = Preprocess(scan, sensor, PreprocessFor(config));
    PreprocessConfig tested_on_axis = PreprocessFor(config);
    tested_on_axis.column_fit_reangle_rows = 0.0;
    const std::vector<Eigen::Vector3d> kept = Preprocess(scan, sensor, tested_on_axis);
    ASSERT_EQ(sonar_only.size(), kept.size()) << "re-angling moves points, it drops none";
    size_t moved = 0;
    for (size_t i = 0; i < kept.size(); ++i) moved += (sonar_only[i] - kept[i]).norm() > 1e-4;
    EXPECT_GT(moved, kept.size() / 4);
    // Bad re-angling keys name themselves.
    for (const double rows : {-0.1, 9.0, std::numeric_limits<double>::quiet_NaN()}) {
        OdometryConfig bad;
        bad.preprocess.column_fit_reangle_rows = rows;
        std::string why;
        EXPECT_FALSE(bad.IsValid(&why)) << rows;
        EXPECT_NE(why.find("preprocess.column_fit_reangle_rows"), std::string::npos) << why;
    }
    OdometryConfig bad;
    bad.preprocess.column_fit_reangle_max_m_per_row = -1.0;
    std::string why;
    EXPECT_FALSE(bad.IsValid(&why));
    EXPECT_NE(why.find("preprocess.column_fit_reangle_max_m_per_row"), std::string::npos) << why;
}

// Odometry takes cv_column_fit_rows when sonar-only and column_fit_rows with the VIO prior.
TEST(OdometryTest, TheFootprintTestRunsWhereTheConfigSaysForEachPrior) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    FootprintScan input = SlantedPlaneWithOffAxisEchoes(sensor);
    input.scan.stamp_s = 1.0;
    const auto points_with = [&](PriorKind kind, int rows, int cv_rows) {
        OdometryConfig config;
        config.prior.kind = kind;
        config.preprocess.column_fit_rows = rows;
        config.preprocess.cv_column_fit_rows = cv_rows;
        Odometry odometry(config, sensor);
        const Result<OdometryStep> step = odometry.Register(input.scan);
        EXPECT_TRUE(step.ok()) << step.status().ToString();
        return step.ok() ? static_cast<size_t>(step->points) : 0u;
    };
    PreprocessConfig plain;
    plain.column_fit_rows = 0;
    const size_t all = Preprocess(input.scan, sensor, plain).size();
    const size_t tested = all - input.off_axis;
    EXPECT_EQ(points_with(PriorKind::kConstantVelocity, 0, 2), tested);
    EXPECT_EQ(points_with(PriorKind::kConstantVelocity, 2, 0), all);
    EXPECT_EQ(points_with(PriorKind::kVio, 0, 2), all);
    EXPECT_EQ(points_with(PriorKind::kVio, 2, 0), tested);
}

TEST(OdometryTest, EmptyAndNanScansAreSkippedWithFinitePoses) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    Odometry odometry(OdometryConfig{}, sensor);
    for (int i = 0; i < 4; ++i) {
        Scan scan;
        scan.index = i;
        scan.stamp_s = 0.2 * (i + 1);
        scan.range = RangeImage(sensor.width, sensor.height);
        if (i % 2 == 1) {
            for (float& r : scan.range.range_m) r = std::numeric_limits<float>::quiet_NaN();
        }
        const Result<OdometryStep> step = odometry.Register(scan);
        ASSERT_TRUE(step.ok()) << step.status().ToString();
        EXPECT_EQ(step->points, 0);
        EXPECT_FALSE(step->registered);
        EXPECT_TRUE(step->T_world_sonar.matrix().allFinite());
        if (i > 0) {
            EXPECT_TRUE(step->skipped);
        }
    }
    Scan late;
    late.stamp_s = 0.1;  // before the last scan
    EXPECT_FALSE(odometry.Register(late).ok());
}

// Scan i of a 5 Hz run (stamp 0.2 (i + 1) s) with no return at all.
Scan EmptyScanAt5Hz(const SensorModel& sensor, int i) {
    Scan scan;
    scan.index = i;
    scan.stamp_s = 0.2 * (i + 1);
    scan.range = RangeImage(sensor.width, sensor.height);
    return scan;
}

// A scan without an aid is predicted by Eq. (8) with Eq. (8c)'s roll-rate damping: the VIO
// turned the last step by w about the sonar's (x, y, z), and a gap scan without a gyro turns
// by ((1 - d_r) w_x, w_y, w_z), the default d_r and 0 alike.
TEST(OdometryTest, AGapScanIsPredictedWithTheRollRateDamped) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    const Eigen::Vector3d w(0.02, -0.01, 0.03);  // rad a scan
    Eigen::Isometry3d increment = Eigen::Isometry3d::Identity();
    increment.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    increment.translation() = Eigen::Vector3d(0.1, 0.0, 0.0);
    for (const double damping : {OdometryConfig{}.prior.cv_roll_rate_damping, 0.0}) {
        OdometryConfig config;
        config.prior.kind = PriorKind::kVio;
        config.use_sonar = false;  // the pose is the prediction
        config.prior.cv_roll_rate_damping = damping;
        Odometry odometry(config, sensor);
        std::vector<Eigen::Isometry3d> poses;
        for (int i = 0; i < 3; ++i) {
            ScanAiding aiding;
            if (i < 2) aiding.vio_increment = increment;
            const Result<OdometryStep> step = odometry.Register(EmptyScanAt5Hz(sensor, i), aiding);
            ASSERT_TRUE(step.ok()) << step.status().ToString();
            EXPECT_EQ(step->fallback, i == 2) << i;
            poses.push_back(step->T_world_sonar);
        }
        const Eigen::AngleAxisd turn((poses[1].inverse() * poses[2]).linear());
        const Eigen::Vector3d predicted = turn.angle() * turn.axis();
        EXPECT_LT((predicted - Eigen::Vector3d((1.0 - damping) * w.x(), w.y(), w.z())).norm(), 1e-9)
            << "d_r " << damping << ": " << predicted.transpose();
    }
    EXPECT_GT(OdometryConfig{}.prior.cv_roll_rate_damping, 0.0);
}

// Each keyframe counts the scans since the previous one that no aid measured: here the VIO
// prior is selected, every odd scan has no increment (a tracking gap: constant velocity), and
// keyframes come every 0.6 s.
TEST(OdometryTest, KeyframesCountTheUnaidedScansBehindThem) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    OdometryConfig config;
    config.prior.kind = PriorKind::kVio;
    config.use_sonar = false;  // the prior alone: no registration, so nothing is skipped
    config.keyframes.interval_s = 0.5;
    Odometry odometry(config, sensor);
    std::vector<int> expected;  // fallbacks since the previous keyframe, at each keyframe
    int since = 0, total = 0;
    for (int i = 0; i < 12; ++i) {
        const Scan scan = EmptyScanAt5Hz(sensor, i);
        ScanAiding aiding;
        if (i % 2 == 0) aiding.vio_increment = Eigen::Isometry3d(Eigen::Translation3d(0.1, 0, 0));
        const Result<OdometryStep> step = odometry.Register(scan, aiding);
        ASSERT_TRUE(step.ok()) << step.status().ToString();
        EXPECT_EQ(step->fallback, i % 2 == 1 && i > 0) << i;
        EXPECT_FALSE(step->skipped);
        since += step->fallback ? 1 : 0;
        total += step->fallback ? 1 : 0;
        if (step->keyframe) {
            expected.push_back(since);
            since = 0;
        }
    }
    ASSERT_EQ(odometry.keyframes().size(), expected.size());
    ASSERT_GT(expected.size(), 3u);
    int counted = 0;
    for (size_t k = 0; k < expected.size(); ++k) {
        EXPECT_EQ(odometry.keyframes()[k].unaided_scans, expected[k]) << "keyframe " << k;
        counted += odometry.keyframes()[k].unaided_scans;
    }
    EXPECT_EQ(odometry.keyframes()[0].unaided_scans, 0);
    EXPECT_GT(counted, 0);
    EXPECT_EQ(counted + since, total);
}

// Each keyframe carries the VIO's rotation from the previous one, chained from the scans'
// increments (here each turns 2 deg about z and 1 deg about x), and none when a scan between
// them had no increment (scan 7: a gap) or for the first keyframe.
TEST(OdometryTest, KeyframesCarryTheVioRotationFromThePreviousOne) {
    const SensorModel sensor = SensorModel::Sonar3D15Navigation();
    OdometryConfig config;
    config.prior.kind = PriorKind::kVio;
    config.use_sonar = false;
    config.keyframes.interval_s = 0.5;
    config.keyframes.rotation_deg = 90.0;  // by time only
    Odometry odometry(config, sensor);
    Eigen::Isometry3d increment = Eigen::Isometry3d::Identity();
    increment.translation() = Eigen::Vector3d(0.1, 0.0, 0.0);
    increment.linear() = (Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(1.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()))
                             .toRotationMatrix();
    std::vector<int> keyframe_scans;
    for (int i = 0; i < 16; ++i) {
        const Scan scan = EmptyScanAt5Hz(sensor, i);
        ScanAiding aiding;
        if (i != 7) aiding.vio_increment = increment;
        const Result<OdometryStep> step = odometry.Register(scan, aiding);
        ASSERT_TRUE(step.ok()) << step.status().ToString();
        if (step->keyframe) keyframe_scans.push_back(i);
    }
    const auto& keyframes = odometry.keyframes();
    ASSERT_EQ(keyframes.size(), keyframe_scans.size());
    ASSERT_GT(keyframes.size(), 4u);
    EXPECT_FALSE(keyframes[0].vio_rotation_from_previous.has_value());
    int with = 0, without = 0;
    for (size_t k = 1; k < keyframes.size(); ++k) {
        const int from = keyframe_scans[k - 1], to = keyframe_scans[k];
        if (from < 7 && 7 <= to) {
            EXPECT_FALSE(keyframes[k].vio_rotation_from_previous.has_value()) << "keyframe " << k;
            ++without;
            continue;
        }
        ASSERT_TRUE(keyframes[k].vio_rotation_from_previous.has_value()) << "keyframe " << k;
        Eigen::Matrix3d expected = Eigen::Matrix3d::Identity();
        for (int i = from + 1; i <= to; ++i) expected = expected * increment.linear();
        EXPECT_TRUE(keyframes[k].vio_rotation_from_previous->isApprox(expected, 1e-9))
            << "keyframe " << k << ": scans " << from + 1 << ".." << to;
        ++with;
    }
    EXPECT_EQ(without, 1);
    EXPECT_GT(with, 2);
}

// A re-levelling moves the whole world (Eq. 3c): the last keyframe's pose moves with it, so a
// sonar that has not moved in the new frame is not a new keyframe.
TEST(KeyframeSelectorTest, FollowsTheWorldWhenItIsMoved) {
    KeyframeConfig config;
    config.distance_m = 0.1;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(40.0, -12.0, -6.0);
    // 1 deg about the world's x axis and 5 cm down: the sonar moves by ~0.2 m in the world,
    // not at all in the moved world.
    Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
    C.linear() = Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
    C.translation() = Eigen::Vector3d(0.0, 0.0, -0.05);
    const Eigen::Isometry3d moved = C * T;
    ASSERT_GE((moved.translation() - T.translation()).norm(), 2.0 * config.distance_m);
    KeyframeSelector followed(config), stale(config);
    followed.Accept(T, 0.0);
    stale.Accept(T, 0.0);
    followed.Transform(C);
    EXPECT_FALSE(followed.IsKeyframe(moved, 0.1));
    EXPECT_TRUE(stale.IsKeyframe(moved, 0.1));  // measured across two frames: looks like travel
    EXPECT_TRUE(followed.IsKeyframe(moved, 0.1 + config.interval_s));  // time still counts
}

// The value a key is moved to by the round-trip test: changed, and still valid.
ConfigValue Moved(const ConfigValue& value) {
    if (const bool* b = std::get_if<bool>(&value)) return !*b;
    if (const int* i = std::get_if<int>(&value)) return *i + 1;
    const double v = std::get<double>(value);
    return v == 0.0 ? 0.3 : v * 0.9 + 1e-7;  // digits a fixed %g would round away
}

TEST(OdometryConfigTest, TheWrittenConfigReadsBackKeyByKey) {
    const fs::path dir = TempDir("written");
    const auto reload = [&](const OdometryConfig& config) {
        const fs::path file = dir / "config.yaml";
        std::ofstream(file) << OdometryConfigYaml(config);
        return LoadOdometryConfig(file.string());
    };
    const OdometryConfig defaults;
    const auto entries = OdometryConfigEntries(defaults);
    ASSERT_GT(entries.size(), 40u);
    const auto same = reload(defaults);
    ASSERT_TRUE(same.ok()) << same.status().ToString();
    EXPECT_EQ(OdometryConfigEntries(*same), entries);
    // Each key alone: written, read back, and only that member moved (a writer that read the
    // wrong member, or dropped digits, fails here).
    for (size_t k = 0; k < entries.size(); ++k) {
        std::string text = OdometryConfigYaml(defaults);
        const std::string& name = entries[k].first;
        const size_t dot = name.find('.');
        const std::string indent = dot == std::string::npos ? "\n" : "\n  ";
        const std::string member = name.substr(dot + 1);  // all of it without a section
        const std::string line = indent + member + ": " + ConfigValueText(entries[k].second);
        const ConfigValue moved = Moved(entries[k].second);
        // The member's line in its section (member names repeat across sections: find the
        // section's header first).
        const size_t section =
            dot == std::string::npos ? 0 : text.find("\n" + name.substr(0, dot) + ":\n");
        const size_t at = text.find(line + "\n", section);
        ASSERT_NE(at, std::string::npos) << name << " not written as" << line;
        text.replace(at, line.size(), indent + member + ": " + ConfigValueText(moved));
        const fs::path file = dir / "one.yaml";
        std::ofstream(file) << text;
        const auto loaded = LoadOdometryConfig(file.string());
        ASSERT_TRUE(loaded.ok()) << name << ": " << loaded.status().ToString();
        auto expected = entries;
        expected[k].second = moved;
        EXPECT_EQ(OdometryConfigEntries(*loaded), expected) << name;
    }
    fs::remove_all(dir);
}

TEST(OdometryConfigTest, BadConfigFilesNameTheFileAndTheKey) {
    const fs::path dir = TempDir("config");
    auto load = [&](const std::string& name, const std::string& text) {
        std::ofstream(dir / name) << text;
        return LoadOdometryConfig((dir / name).string());
    };
    const auto good = load("good.yaml", "map:\n  voxel_size_m: 0.2\ndepth:\n  enabled: true\n");
    ASSERT_TRUE(good.ok()) << good.status().ToString();
    EXPECT_DOUBLE_EQ(good->map.voxel_size_m, 0.2);
    EXPECT_TRUE(good->depth.enabled);

    const auto unknown = load("unknown.yaml", "map:\n  voxel_size: 0.2\n");
    ASSERT_FALSE(unknown.ok());
    EXPECT_NE(unknown.status().message().find("unknown.yaml"), std::string::npos);
    EXPECT_NE(unknown.status().message().find("map.voxel_size"), std::string::npos);

    const auto type = load("type.yaml", "registration:\n  max_iterations: many\n");
    ASSERT_FALSE(type.ok());
    EXPECT_NE(type.status().message().find(
                  "line 2: key 'registration.max_iterations': bad value 'many', expected an "
                  "integer"),
              std::string::npos)
        << type.status().message();
    const auto list = load("list.yaml", "map:\n  voxel_size_m: [0.1, 0.2]\n");
    ASSERT_FALSE(list.ok());
    EXPECT_NE(list.status().message().find(
                  "key 'map.voxel_size_m': bad value (a list or a map), expected a number"),
              std::string::npos)
        << list.status().message();

    const auto range = load("range.yaml", "map:\n  voxel_size_m: -1\n");
    ASSERT_FALSE(range.ok());
    EXPECT_NE(range.status().message().find("range.yaml"), std::string::npos);
    EXPECT_NE(range.status().message().find("map.voxel_size_m"), std::string::npos);

    OdometryConfig config;
    std::string why;
    EXPECT_TRUE(config.IsValid(&why));
    config.threshold.initial_threshold_m = std::nan("");
    EXPECT_FALSE(config.IsValid(&why));
    EXPECT_NE(why.find("initial_threshold_m"), std::string::npos);
    for (const double damping : {-0.1, 1.5, std::nan("")}) {
        OdometryConfig damped;
        damped.prior.cv_tilt_rate_damping = damping;
        EXPECT_FALSE(damped.IsValid(&why)) << damping;
        EXPECT_NE(why.find("cv_tilt_rate_damping"), std::string::npos);
        OdometryConfig roll;
        roll.prior.cv_roll_rate_damping = damping;
        EXPECT_FALSE(roll.IsValid(&why)) << damping;
        EXPECT_NE(why.find("cv_roll_rate_damping"), std::string::npos);
    }
    for (const char* text : {"{[1, 2]: 3}\n", "prior: {[a]: 1}\n"}) {  // keys that are lists
        const auto complex = load("complex.yaml", text);
        ASSERT_FALSE(complex.ok()) << text;
        EXPECT_NE(complex.status().message().find("complex.yaml: line 1: a key must be a plain"),
                  std::string::npos)
            << complex.status().message();
    }
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"cv_max_iterations", "0"},
                                     {"cv_convergence_step", "0"},
                                     {"cv_convergence_step", "1"},  // above coarse_step
                                     {"cv_max_extrapolation", "0.5"},
                                     {"cv_max_extrapolation", "nan"}}) {
        const auto bad = load("cv.yaml", "registration:\n  " + key + ": " + value + "\n");
        ASSERT_FALSE(bad.ok()) << key << " " << value;
        EXPECT_NE(bad.status().message().find("registration." + key), std::string::npos)
            << bad.status().message();
    }
    // Each prior weight, bad in a file, is refused by its own key (not by its family). YAML
    // spells NaN and infinity .nan and .inf.
    for (const char* key : {"gravity_weight", "vio_translation_weight", "vio_rotation_weight",
                            "vio_startup_rotation_weight", "cv_translation_weight",
                            "cv_rotation_weight", "gyro_rotation_weight"}) {
        for (const char* value : {"-1", ".nan", ".inf"}) {
            const auto bad =
                load("weight.yaml", std::string("prior:\n  ") + key + ": " + value + "\n");
            ASSERT_FALSE(bad.ok()) << key << " " << value;
            EXPECT_NE(bad.status().message().find(std::string("prior.") + key + " must be >= 0"),
                      std::string::npos)
                << bad.status().message();
        }
    }
    // A key twice in one map: which value wins would be the parser's accident.
    const auto twice = load("twice.yaml", "depth:\n  weight: 20\n  weight: 5\n");
    ASSERT_FALSE(twice.ok());
    EXPECT_NE(twice.status().message().find(
                  "twice.yaml: line 3: key 'depth.weight' appears twice (first on line 2)"),
              std::string::npos)
        << twice.status().message();
    const auto sections = load("sections.yaml", "map: {voxel_size_m: 0.2}\nmap: {}\n");
    ASSERT_FALSE(sections.ok());
    EXPECT_NE(sections.status().message().find("line 2: key 'map' appears twice"),
              std::string::npos)
        << sections.status().message();
    const auto cv = load("cv.yaml", "registration:\n  cv_converge_on_remaining: false\n");
    ASSERT_TRUE(cv.ok()) << cv.status().ToString();
    EXPECT_FALSE(cv->registration.cv_converge_on_remaining);
    const auto tilt = load("tilt.yaml", "prior:\n  cv_tilt_rate_damping: 1\n");
    ASSERT_TRUE(tilt.ok()) << tilt.status().ToString();
    EXPECT_DOUBLE_EQ(tilt->prior.cv_tilt_rate_damping, 1.0);
    const auto roll = load("roll.yaml", "prior:\n  cv_roll_rate_damping: 0\n");
    ASSERT_TRUE(roll.ok()) << roll.status().ToString();
    EXPECT_DOUBLE_EQ(roll->prior.cv_roll_rate_damping, 0.0);
    EXPECT_DOUBLE_EQ(OdometryConfig{}.prior.cv_roll_rate_damping, 0.5);  // config.hpp's default
    const auto startup =
        load("startup.yaml",
             "prior:\n  vio_startup_rotation_scans: 20\n  vio_startup_rotation_weight: 3e5\n");
    ASSERT_TRUE(startup.ok()) << startup.status().ToString();
    EXPECT_EQ(startup->prior.vio_startup_rotation_scans, 20);
    EXPECT_DOUBLE_EQ(startup->prior.vio_startup_rotation_weight, 3e5);
    EXPECT_EQ(OdometryConfig{}.prior.vio_startup_rotation_scans, 150);  // config.hpp's defaults
    EXPECT_DOUBLE_EQ(OdometryConfig{}.prior.vio_startup_rotation_weight, 1e5);
    const auto level = load("level.yaml",
                            "depth:\n  level_gain: 0.25\n  level_window_m: 12\n"
                            "  level_every_scans: 4\n  level_min_lever_m: 1.5\n");
    ASSERT_TRUE(level.ok()) << level.status().ToString();
    EXPECT_DOUBLE_EQ(level->depth.leveling.gain, 0.25);
    EXPECT_DOUBLE_EQ(level->depth.leveling.window_m, 12.0);
    EXPECT_EQ(level->depth.leveling.every_scans, 4);
    EXPECT_DOUBLE_EQ(level->depth.leveling.min_lever_m, 1.5);
    const auto bad_level = load("bad_level.yaml", "depth:\n  level_sigma_m: 0\n");
    ASSERT_FALSE(bad_level.ok());
    EXPECT_NE(bad_level.status().message().find("depth.level_sigma_m"), std::string::npos)
        << bad_level.status().message();
    fs::remove_all(dir);
}

}  // namespace
}  // namespace sonarmap::frontend
