// Known answers of engine/trajectory_metrics.hpp (docs/metrics.md): hand-made trajectory pairs
// whose ATE, RTE, end-point and z errors follow in closed form from how they were made.
#include "engine/trajectory_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace sonarmap::engine {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d Pose(const Eigen::Vector3d& t, double yaw_rad = 0.0) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = t;
    return T;
}

// A straight line along x, one pose a metre, `metres` + 1 poses at 5 Hz, facing along it.
Trajectory Line(int metres) {
    Trajectory t;
    for (int i = 0; i <= metres; ++i) {
        EXPECT_TRUE(t.Append(0.2 * i, Pose(Eigen::Vector3d(i, 0.0, 0.0))).ok());
    }
    return t;
}

// `sides` sides of a 10 m square in the xy plane, a pose every 0.5 m, heading along the path,
// at z = -5 (below the surface).
Trajectory Square(int sides) {
    Trajectory t;
    const int per_side = 20;
    for (int k = 0; k <= sides * per_side; ++k) {
        const int side = std::min(k / per_side, 3);
        const double u = 0.5 * (k - side * per_side);
        const Eigen::Vector2d corners[4] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
        const Eigen::Vector2d dirs[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
        const Eigen::Vector2d xy = corners[side] + u * dirs[side];
        EXPECT_TRUE(
            t.Append(0.1 * k, Pose(Eigen::Vector3d(xy.x(), xy.y(), -5.0), side * kPi / 2)).ok());
    }
    return t;
}

// Each pose of `truth` passed through `f` (same stamps).
Trajectory Map(const Trajectory& truth,
               const std::function<Eigen::Isometry3d(size_t, const Eigen::Isometry3d&)>& f) {
    Trajectory out;
    for (size_t i = 0; i < truth.size(); ++i) {
        EXPECT_TRUE(out.Append(truth[i].stamp_s, f(i, truth[i].pose)).ok());
    }
    return out;
}

TEST(TrajectoryMetricsTest, IdenticalTrajectoriesScoreZero) {
    const Trajectory truth = Square(4);
    const auto m = EvaluateTrajectory(truth, truth);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_EQ(m->matched_poses, truth.size());
    EXPECT_NEAR(m->path_length_m, 40.0, 1e-9);
    EXPECT_NEAR(m->ate_rmse_m, 0.0, 1e-9);
    EXPECT_NEAR(m->ate_anchored_rmse_m, 0.0, 1e-12);
    EXPECT_NEAR(m->rte_percent, 0.0, 1e-9);
    EXPECT_NEAR(m->end_point_error_m, 0.0, 1e-12);
    EXPECT_NEAR(m->z_rmse_m, 0.0, 1e-12);
}

// The estimate's world is the truth's moved by a constant rigid transform G (a tilt and a
// shift): neither ATE (aligned or anchored), RTE nor the end point can see it, and both
// alignments recover G^-1. z RMSE does see the tilt: dz_i = (R_G d_i).z - d_i.z, d_i = p_i - p_0.
TEST(TrajectoryMetricsTest, ConstantRigidOffsetIsInvisibleExceptToZ) {
    const Trajectory truth = Square(4);
    Eigen::Isometry3d G = Eigen::Isometry3d::Identity();
    G.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    G.translation() = Eigen::Vector3d(5.0, -3.0, 2.0);
    const Trajectory estimate =
        Map(truth, [&](size_t, const Eigen::Isometry3d& T) { return G * T; });

    const auto m = EvaluateTrajectory(estimate, truth);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_NEAR(m->ate_rmse_m, 0.0, 1e-9);
    EXPECT_NEAR(m->ate_anchored_rmse_m, 0.0, 1e-9);
    EXPECT_NEAR(m->rte_percent, 0.0, 1e-9);
    EXPECT_NEAR(m->end_point_error_m, 0.0, 1e-9);
    EXPECT_TRUE(m->T_truth_estimate_aligned.isApprox(G.inverse(), 1e-9));
    EXPECT_TRUE(m->T_truth_estimate_anchored.isApprox(G.inverse(), 1e-9));

    double z2 = 0.0;
    const Eigen::Vector3d p0 = truth[0].pose.translation();
    for (size_t i = 0; i < truth.size(); ++i) {
        const Eigen::Vector3d d = truth[i].pose.translation() - p0;
        const double dz = (G.linear() * d).z() - d.z();
        z2 += dz * dz;
    }
    EXPECT_GT(std::sqrt(z2 / truth.size()), 0.5);  // the tilt is large enough to matter
    EXPECT_NEAR(m->z_rmse_m, std::sqrt(z2 / truth.size()), 1e-9);
}

// Positions exact, but the first pose's heading off by delta: the SE(3) alignment (positions
// only) sees nothing; anchoring at the first pose turns the whole path by -delta about p_0, so
//   anchored residual_i = 2 sin(delta / 2) |d_i,xy|,   end point = 2 sin(delta / 2) |d_N,xy|.
// Three sides of the square end 10 m from the start.
TEST(TrajectoryMetricsTest, WrongFirstHeadingShowsOnlyWhenAnchored) {
    const Trajectory truth = Square(3);
    const double delta = 0.05;
    const Trajectory estimate = Map(truth, [&](size_t i, const Eigen::Isometry3d& T) {
        if (i > 0) return T;
        Eigen::Isometry3d wrong = T;
        wrong.linear() = Eigen::AngleAxisd(delta, Eigen::Vector3d::UnitZ()) * T.linear();
        return wrong;
    });
    const auto m = EvaluateTrajectory(estimate, truth);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_NEAR(m->ate_rmse_m, 0.0, 1e-9);

    const double chord = 2.0 * std::sin(delta / 2.0);
    double d2 = 0.0;
    const Eigen::Vector3d p0 = truth[0].pose.translation();
    for (size_t i = 0; i < truth.size(); ++i) {
        d2 += (truth[i].pose.translation() - p0).head<2>().squaredNorm();
    }
    EXPECT_NEAR(m->ate_anchored_rmse_m, chord * std::sqrt(d2 / truth.size()), 1e-9);
    EXPECT_NEAR(m->end_point_error_m, chord * 10.0, 1e-9);
    EXPECT_NEAR(m->z_rmse_m, 0.0, 1e-9);

    // RTE: only the segments starting at pose 0 see the heading; from (0, 0) they end at
    // (10, 0), (10, 10) and (0, 10) for L = 10, 20, 30 m, so e = chord * {10/10, 10 sqrt(2)/20,
    // 10/30}. Starts: 41 (L = 10), 21 (L = 20), 1 (L = 30) poses 0.5 m apart.
    EXPECT_NEAR(m->path_length_m, 30.0, 1e-9);
    ASSERT_EQ(m->rte_segments, 63u);
    const double sum = chord * (1.0 + std::sqrt(2.0) / 2.0 + 1.0 / 3.0);
    EXPECT_NEAR(m->rte_percent, 100.0 * sum / 63.0, 1e-9);
    ASSERT_EQ(m->rte_percent_by_length.size(), 10u);
    EXPECT_NEAR(m->rte_percent_by_length[0], 100.0 * chord / 41.0, 1e-9);
    EXPECT_NEAR(m->rte_percent_by_length[1], 100.0 * chord * std::sqrt(2.0) / 2.0 / 21.0, 1e-9);
    EXPECT_NEAR(m->rte_percent_by_length[2], 100.0 * chord / 3.0, 1e-9);
    EXPECT_EQ(m->rte_segments_by_length[0], 41u);
    EXPECT_EQ(m->rte_segments_by_length[1], 21u);
    EXPECT_EQ(m->rte_segments_by_length[2], 1u);
    EXPECT_EQ(m->rte_segments_by_length[3], 0u);
}

// A 100 m line whose estimate drifts sideways by c per metre travelled: y_est = c s.
//   RTE: every segment of length L drifts c L, so e = c, RTE = 100 c % at every length; the
//        starts for L = 10 k are 101 - 10 k, 460 segments in all.
//   anchored ATE = c sqrt(mean s^2) = c sqrt(3350) (s = 0..100), end point = 100 c.
//   aligned ATE: the estimate is a straight line stretched by sqrt(1 + c^2); the best rigid fit
//        lays it on the truth centred, leaving (i - 50)(sqrt(1 + c^2) - 1) along it:
//        RMSE = (sqrt(1 + c^2) - 1) sqrt(850).
TEST(TrajectoryMetricsTest, LinearSideDriftGivesKnownRteAndAte) {
    const Trajectory truth = Line(100);
    const double c = 0.02;
    const Trajectory estimate = Map(truth, [&](size_t, const Eigen::Isometry3d& T) {
        Eigen::Isometry3d drifted = T;
        drifted.translation().y() += c * T.translation().x();
        return drifted;
    });
    const auto m = EvaluateTrajectory(estimate, truth);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_EQ(m->rte_segments, 460u);
    EXPECT_NEAR(m->rte_percent, 100.0 * c, 1e-9);
    for (int k = 0; k < 10; ++k) {
        EXPECT_NEAR(m->rte_percent_by_length[k], 100.0 * c, 1e-9) << "L = " << 10 * (k + 1);
        EXPECT_EQ(m->rte_segments_by_length[k], static_cast<size_t>(101 - 10 * (k + 1)));
    }
    EXPECT_NEAR(m->ate_anchored_rmse_m, c * std::sqrt(3350.0), 1e-9);
    EXPECT_NEAR(m->end_point_error_m, 100.0 * c, 1e-9);
    EXPECT_NEAR(m->ate_rmse_m, (std::sqrt(1.0 + c * c) - 1.0) * std::sqrt(850.0), 1e-7);
    EXPECT_NEAR(m->z_rmse_m, 0.0, 1e-12);

    // Every 10th start: 11 - k starts for L = 10 k, 55 in all; the same drift per segment.
    const auto strided = EvaluateTrajectory(estimate, truth, 1e-3, 10);
    ASSERT_TRUE(strided.ok());
    EXPECT_EQ(strided->rte_segments, 55u);
    EXPECT_NEAR(strided->rte_percent, 100.0 * c, 1e-9);
}

// z: a constant offset (the estimate's world starts elsewhere) is removed; a drift of k per
// metre is not: z RMSE = k sqrt(mean s^2) = k sqrt(3350). The anchored ATE sees the same drift.
TEST(TrajectoryMetricsTest, ZOffsetIsRemovedAndZDriftIsNot) {
    const Trajectory truth = Line(100);
    const double k = 0.01;
    const Trajectory estimate = Map(truth, [&](size_t, const Eigen::Isometry3d& T) {
        Eigen::Isometry3d shifted = T;
        shifted.translation().z() += 2.0 + k * T.translation().x();
        return shifted;
    });
    const auto m = EvaluateTrajectory(estimate, truth);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_NEAR(m->z_rmse_m, k * std::sqrt(3350.0), 1e-9);
    EXPECT_NEAR(m->ate_anchored_rmse_m, k * std::sqrt(3350.0), 1e-9);
    EXPECT_NEAR(m->end_point_error_m, 100.0 * k, 1e-9);

    const Trajectory offset = Map(truth, [&](size_t, const Eigen::Isometry3d& T) {
        return Pose(T.translation() + Eigen::Vector3d(0.0, 0.0, 2.0));
    });
    const auto o = EvaluateTrajectory(offset, truth);
    ASSERT_TRUE(o.ok());
    EXPECT_NEAR(o->z_rmse_m, 0.0, 1e-12);
    EXPECT_NEAR(o->ate_anchored_rmse_m, 0.0, 1e-12);
    EXPECT_NEAR(o->ate_rmse_m, 0.0, 1e-9);
}

// Matching is by stamp: a pose 0.5 ms off still matches, poses outside the truth do not count,
// and trajectories that do not overlap in time are an error, not a zero.
TEST(TrajectoryMetricsTest, MatchesByStampAndRejectsNoOverlap) {
    const Trajectory truth = Line(20);  // stamps 0 .. 4 s
    Trajectory estimate;
    for (size_t i = 0; i < truth.size(); i += 2) {  // every other pose, slightly late
        ASSERT_TRUE(estimate.Append(truth[i].stamp_s + 5e-4, truth[i].pose).ok());
    }
    ASSERT_TRUE(estimate.Append(100.0, Pose(Eigen::Vector3d(50, 50, 50))).ok());  // unmatched
    const auto m = EvaluateTrajectory(estimate, truth);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_EQ(m->matched_poses, 11u);
    EXPECT_NEAR(m->ate_rmse_m, 0.0, 1e-9);
    EXPECT_NEAR(m->path_length_m, 20.0, 1e-9);

    // Tighter than the offset: nothing matches.
    EXPECT_FALSE(EvaluateTrajectory(estimate, truth, 1e-4).ok());
    Trajectory later;
    for (size_t i = 0; i < truth.size(); ++i) {
        ASSERT_TRUE(later.Append(truth[i].stamp_s + 1000.0, truth[i].pose).ok());
    }
    const auto none = EvaluateTrajectory(later, truth);
    ASSERT_FALSE(none.ok());
    EXPECT_NE(none.status().message().find("only 0 poses"), std::string::npos)
        << none.status().message();
}

}  // namespace
}  // namespace sonarmap::engine
