#include "backend/pose_graph.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

namespace sonarmap::backend {
namespace {

Eigen::Isometry3d Pose(const Eigen::Vector3d& p, double yaw_rad) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = p;
    return T;
}

// A closed circle of `n` poses (radius 10 m), the true trajectory.
std::vector<Eigen::Isometry3d> Circle(int n) {
    std::vector<Eigen::Isometry3d> poses;
    for (int i = 0; i < n; ++i) {
        const double a = 2.0 * M_PI * i / n;
        poses.push_back(Pose({10.0 * std::sin(a), 10.0 - 10.0 * std::cos(a), 0.0}, a));
    }
    return poses;
}

// Odometry edges with a yaw bias per step (the drift a loop must remove); nodes initialised
// by chaining them.
void AddDriftingOdometry(const std::vector<Eigen::Isometry3d>& truth, double yaw_bias_rad,
                         const Matrix6d& information, PoseGraph* graph) {
    Eigen::Isometry3d estimate = truth[0];
    graph->AddNode(estimate);
    for (size_t i = 1; i < truth.size(); ++i) {
        const Eigen::Isometry3d T_rel =
            truth[i - 1].inverse() * truth[i] * Pose({0, 0, 0}, yaw_bias_rad);
        estimate = estimate * T_rel;
        const int id = graph->AddNode(estimate);
        ASSERT_TRUE(graph->AddOdometryEdge(id - 1, id, T_rel, information).ok());
    }
}

double MaxError(const PoseGraph& graph, const std::vector<Eigen::Isometry3d>& truth) {
    double worst = 0.0;
    for (size_t i = 0; i < truth.size(); ++i) {
        worst = std::max(
            worst,
            (graph.NodePose(static_cast<int>(i)).translation() - truth[i].translation()).norm());
    }
    return worst;
}

TEST(PoseGraphTest, KnownLoopCorrectsDrift) {
    const auto truth = Circle(60);
    PoseGraph graph;
    const Matrix6d info = InformationFromSigmas(0.05, 0.01);
    AddDriftingOdometry(truth, 0.004, info, &graph);
    const double before = MaxError(graph, truth);
    const double end_before = (graph.NodePose(59).translation() - truth[59].translation()).norm();
    EXPECT_GT(before, 2.0);
    // The last pose sees the first: the true relative pose.
    ASSERT_TRUE(graph.AddLoopEdge(59, 0, truth[59].inverse() * truth[0], info).ok());
    const auto summary = graph.Optimize({});
    ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    EXPECT_LT(summary->final_cost, summary->initial_cost) << summary->report;
    // A biased chain bends into another circle: one loop cannot undo the shape everywhere,
    // but it removes most of the error and nearly all of it where the loop closes.
    const double after = MaxError(graph, truth);
    const double end_after = (graph.NodePose(59).translation() - truth[59].translation()).norm();
    EXPECT_LT(after, before / 4.0);
    EXPECT_LT(end_after, end_before / 10.0) << end_before << " -> " << end_after;
    // The first pose is held fixed.
    EXPECT_LT((graph.NodePose(0).translation() - truth[0].translation()).norm(), 1e-12);
}

TEST(PoseGraphTest, RobustLossDownWeightsAWrongLoop) {
    const auto truth = Circle(60);
    const Matrix6d info = InformationFromSigmas(0.05, 0.01);
    const auto solve = [&](double loss_scale, PoseGraph* graph) {
        AddDriftingOdometry(truth, 0.004, info, graph);
        for (int a : {59, 45, 30}) {
            const int b = a == 59 ? 0 : a - 28;
            ASSERT_TRUE(graph->AddLoopEdge(a, b, truth[a].inverse() * truth[b], info).ok());
        }
        // A false loop: 15 and 50 claimed 1 m apart, really ~14 m.
        ASSERT_TRUE(graph->AddLoopEdge(15, 50, Pose({1.0, 0.0, 0.0}, 0.3), info).ok());
        PoseGraphOptions options;
        options.loop_loss_scale = loss_scale;
        ASSERT_TRUE(graph->Optimize(options).ok());
    };
    PoseGraph robust, plain;
    solve(3.0, &robust);
    solve(1e6, &plain);  // Cauchy with a huge scale is a plain quadratic
    const double robust_error = MaxError(robust, truth);
    const double plain_error = MaxError(plain, truth);
    EXPECT_LT(robust_error, 0.5);
    EXPECT_GT(plain_error, 3.0 * robust_error);
    // After the robust solve the good loops fit, the false one stands out.
    for (size_t i = 0; i < 3; ++i) EXPECT_LT(robust.LoopResidualSigmas(i), 20.0);
    EXPECT_GT(robust.LoopResidualSigmas(3), 100.0);
}

// A loop only 3 deg / 0.3 m off, among three good ones of the same revisit: too near for the
// robust loss to drop it, but the optimised graph cannot fit it and the good ones at once.
// WorstLoopOver names it, and once it is out the good loops fit and nothing scores over.
TEST(PoseGraphTest, TheLoopTheGraphMissesIsNamedAndTakenOut) {
    const auto truth = Circle(60);
    const Matrix6d info = InformationFromSigmas(0.05, 0.01);
    PoseGraph graph;
    AddDriftingOdometry(truth, 0.004, info, &graph);
    for (int a : {59, 58, 57}) {
        const int b = 59 - a;
        ASSERT_TRUE(graph.AddLoopEdge(a, b, truth[a].inverse() * truth[b], info).ok());
    }
    const Eigen::Isometry3d off = Pose({0.3, 0.0, 0.0}, 3.0 * M_PI / 180.0);
    ASSERT_TRUE(graph.AddLoopEdge(56, 3, truth[56].inverse() * truth[3] * off, info).ok());
    ASSERT_TRUE(graph.Optimize(PoseGraphOptions{}).ok());
    EXPECT_GT(graph.LoopEdgeResidual(3).rotation_deg, 0.75);
    EXPECT_EQ(graph.WorstLoopOver(0.75, 0.0), std::optional<size_t>(3));
    EXPECT_EQ(graph.WorstLoopOver(0.0, 0.0), std::nullopt) << "both limits 0: no pruning";
    EXPECT_EQ(graph.WorstLoopOver(10.0, 0.0), std::nullopt);
    const double before = MaxError(graph, truth);

    ASSERT_TRUE(graph.RemoveLoopEdge(3));
    EXPECT_FALSE(graph.RemoveLoopEdge(3)) << "already out";
    EXPECT_FALSE(graph.RemoveLoopEdge(4)) << "no such loop";
    EXPECT_FALSE(graph.LoopEdgeInGraph(3));
    EXPECT_TRUE(graph.LoopEdgeInGraph(2));
    EXPECT_EQ(graph.LoopEdgeCount(), 4u) << "ids stay taken";
    ASSERT_TRUE(graph.Optimize(PoseGraphOptions{}).ok());
    EXPECT_EQ(graph.WorstLoopOver(0.75, 0.0), std::nullopt);
    for (size_t i = 0; i < 3; ++i) EXPECT_LT(graph.LoopEdgeResidual(i).rotation_deg, 0.3) << i;
    EXPECT_LT(MaxError(graph, truth), 0.5 * before);
}

TEST(PoseGraphTest, NonDiagonalInformationWeightsAsTheUpperCholeskyFactor) {
    // Node 1 measured from the fixed node 0 twice; with rotations exact, the translation
    // optimum is the information-weighted mean (A1 + A2)^-1 (A1 m1 + A2 m2).
    Eigen::Matrix3d A1, A2;
    A1 << 40, 25, -10, 25, 30, 5, -10, 5, 20;
    A2 << 10, -6, 3, -6, 50, 12, 3, 12, 35;
    const Eigen::Vector3d m1(1.0, 0.0, 0.0), m2(1.3, 0.4, -0.2);
    const auto information = [](const Eigen::Matrix3d& A) {
        Matrix6d info = Matrix6d::Zero();
        info.topLeftCorner<3, 3>() = A;
        info.bottomRightCorner<3, 3>() = 1e4 * Eigen::Matrix3d::Identity();
        return info;
    };
    PoseGraph graph;
    graph.AddNode(Eigen::Isometry3d::Identity());
    graph.AddNode(Pose({0.5, 0.5, 0.5}, 0.0));
    ASSERT_TRUE(graph.AddOdometryEdge(0, 1, Pose(m1, 0.0), information(A1)).ok());
    ASSERT_TRUE(graph.AddOdometryEdge(0, 1, Pose(m2, 0.0), information(A2)).ok());
    ASSERT_TRUE(graph.Optimize({}).ok());
    const Eigen::Vector3d expected = (A1 + A2).ldlt().solve(A1 * m1 + A2 * m2);
    EXPECT_LT((graph.NodePose(1).translation() - expected).norm(), 1e-6);
    // The lower factor would weight by L^T L instead: a different answer, so the test can
    // tell the two apart.
    const Eigen::Matrix3d L1 = A1.llt().matrixL(), L2 = A2.llt().matrixL();
    const Eigen::Matrix3d W1 = L1.transpose() * L1, W2 = L2.transpose() * L2;
    const Eigen::Vector3d wrong = (W1 + W2).ldlt().solve(W1 * m1 + W2 * m2);
    EXPECT_GT((expected - wrong).norm(), 0.01);
}

TEST(PoseGraphTest, DepthFactorsPullZ) {
    // A straight line whose odometry drifts down by 2 cm a step; depth says level.
    PoseGraph graph;
    const Matrix6d info = InformationFromSigmas(0.05, 0.01);
    Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();
    graph.AddNode(estimate);
    ASSERT_TRUE(graph.AddDepthFactor(0, 0.0, 0.02).ok());
    for (int i = 1; i < 50; ++i) {
        const Eigen::Isometry3d step = Pose({1.0, 0.0, -0.02}, 0.0);
        estimate = estimate * step;
        graph.AddNode(estimate);
        ASSERT_TRUE(graph.AddOdometryEdge(i - 1, i, step, info).ok());
        ASSERT_TRUE(graph.AddDepthFactor(i, 0.0, 0.02).ok());
    }
    EXPECT_NEAR(graph.NodePose(49).translation().z(), -0.98, 1e-9);
    ASSERT_TRUE(graph.Optimize({}).ok());
    EXPECT_LT(std::abs(graph.NodePose(49).translation().z()), 0.1);
}

// A rotation factor over two edges is weighed against them: the edges turn 0, the factor says
// 1 deg about z over both, so the turn is shared by inverse variance. (The nodes do not move, so
// no translation couples in.)
TEST(PoseGraphTest, RotationFactorIsWeighedAgainstTheEdges) {
    for (const double sigma_deg : {0.1, 0.3}) {
        PoseGraph graph;
        const double edge_sigma_deg = 0.2;
        const Matrix6d info = InformationFromSigmas(0.01, edge_sigma_deg * M_PI / 180.0);
        const Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
        graph.AddNode(Eigen::Isometry3d::Identity());
        graph.AddNode(step);
        graph.AddNode(step * step);
        ASSERT_TRUE(graph.AddOdometryEdge(0, 1, step, info).ok());
        ASSERT_TRUE(graph.AddOdometryEdge(1, 2, step, info).ok());
        const Eigen::Matrix3d turn =
            Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        ASSERT_TRUE(graph.AddRotationFactor(0, 2, turn, 1.0).ok());  // re-weighed next
        ASSERT_TRUE(graph.SetRotationFactorSigma(0, sigma_deg * M_PI / 180.0).ok());
        ASSERT_TRUE(graph.Optimize({}).ok());
        // The two edges in series: variance 2 edge_sigma^2 against sigma^2.
        const double edges_var = 2.0 * edge_sigma_deg * edge_sigma_deg;
        const double expected_deg = edges_var / (edges_var + sigma_deg * sigma_deg);
        const Eigen::AngleAxisd total(graph.NodePose(2).linear());
        EXPECT_NEAR(total.angle() * total.axis().z() * 180.0 / M_PI, expected_deg, 1e-3)
            << "sigma " << sigma_deg;
    }
}

// The angle between the world's up seen from a node and from the truth, degrees.
double TiltErrorDeg(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
    const Eigen::Vector3d a = estimate.linear().transpose().col(2);
    const Eigen::Vector3d b = truth.linear().transpose().col(2);
    return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

TEST(PoseGraphTest, TiltFactorsKeepGravityWhileALoopRemovesDrift) {
    // A sonar pitched 30 deg down circles level; its odometry sinks 1 cm a step, with the
    // rotations right (the tilt held by gravity, as `--mode fusion`'s), so every node's up is
    // the true one. The loop's correction then also tilts the nodes (climbing by pitching is
    // cheap under the rotation sigma); tilt factors at the odometry's up keep them level.
    auto truth = Circle(60);
    const Eigen::Matrix3d pitch =
        Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (Eigen::Isometry3d& T : truth) T.linear() = T.linear() * pitch;
    const Matrix6d info = InformationFromSigmas(0.05, 0.01);
    const auto solve = [&](bool tilt, PoseGraph* graph) {
        std::vector<Eigen::Isometry3d> chained;
        for (size_t i = 0; i < truth.size(); ++i) {
            chained.push_back(truth[i]);
            chained.back().translation().z() -= 0.01 * static_cast<double>(i);
            const int id = graph->AddNode(chained.back());
            if (i > 0) {
                ASSERT_TRUE(
                    graph->AddOdometryEdge(id - 1, id, chained[i - 1].inverse() * chained[i], info)
                        .ok());
            }
            if (tilt) {
                ASSERT_TRUE(graph
                                ->AddTiltFactor(id, chained[i].linear().transpose().col(2),
                                                0.02 * M_PI / 180.0)
                                .ok());
            }
        }
        ASSERT_TRUE(graph->AddLoopEdge(59, 0, truth[59].inverse() * truth[0], info).ok());
        ASSERT_TRUE(graph->Optimize({}).ok());
    };
    PoseGraph plain, held;
    solve(false, &plain);
    solve(true, &held);
    double tilt_plain = 0.0, tilt_held = 0.0;
    for (int i = 0; i < 60; ++i) {
        tilt_plain = std::max(tilt_plain, TiltErrorDeg(plain.NodePose(i), truth[i]));
        tilt_held = std::max(tilt_held, TiltErrorDeg(held.NodePose(i), truth[i]));
    }
    EXPECT_GT(tilt_plain, 0.1);
    EXPECT_LT(tilt_held, tilt_plain / 10.0) << tilt_plain << " -> " << tilt_held;
    // The sinking is removed by moving the nodes, not by tilting them (0.08 -> 0.01 m here).
    EXPECT_LT(MaxError(held, truth), MaxError(plain, truth) / 2.0);
}

TEST(PoseGraphTest, BadEdgesAreErrors) {
    PoseGraph graph;
    graph.AddNode(Eigen::Isometry3d::Identity());
    graph.AddNode(Eigen::Isometry3d::Identity());
    const Matrix6d info = InformationFromSigmas(0.1, 0.1);
    EXPECT_FALSE(graph.AddOdometryEdge(0, 5, Eigen::Isometry3d::Identity(), info).ok());
    EXPECT_FALSE(graph.AddOdometryEdge(1, 1, Eigen::Isometry3d::Identity(), info).ok());
    Matrix6d not_pd = info;
    not_pd(0, 0) = -1.0;
    const Status status = graph.AddLoopEdge(0, 1, Eigen::Isometry3d::Identity(), not_pd);
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.message().find("positive definite"), std::string::npos);
    Matrix6d asymmetric = info;
    asymmetric(0, 1) = 3.0;
    EXPECT_FALSE(graph.AddLoopEdge(0, 1, Eigen::Isometry3d::Identity(), asymmetric).ok());
    Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
    nan_pose.translation().x() = std::nan("");
    EXPECT_FALSE(graph.AddLoopEdge(0, 1, nan_pose, info).ok());
    EXPECT_FALSE(graph.AddDepthFactor(0, std::nan(""), 0.1).ok());
    EXPECT_FALSE(graph.AddDepthFactor(0, 1.0, 0.0).ok());
    EXPECT_FALSE(graph.AddTiltFactor(0, Eigen::Vector3d(0.0, 0.0, std::nan("")), 0.1).ok());
    EXPECT_FALSE(graph.AddTiltFactor(0, Eigen::Vector3d::Zero(), 0.1).ok());
    EXPECT_FALSE(graph.AddTiltFactor(0, Eigen::Vector3d::UnitZ(), 0.0).ok());
    EXPECT_FALSE(graph.AddTiltFactor(7, Eigen::Vector3d::UnitZ(), 0.1).ok());
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    EXPECT_TRUE(graph.AddVioRotationFactor(0, 1, I, 2.0, 0.01).ok());
    EXPECT_FALSE(graph.AddVioRotationFactor(0, 1, 1.01 * I, 2.0, 0.01).ok()) << "not a rotation";
    Eigen::Matrix3d nan_rotation = I;
    nan_rotation(0, 0) = std::nan("");
    EXPECT_FALSE(graph.AddVioRotationFactor(0, 1, nan_rotation, 2.0, 0.01).ok());
    EXPECT_FALSE(graph.AddVioRotationFactor(0, 1, I, -1.0, 0.01).ok()) << "negative span";
    EXPECT_FALSE(graph.AddVioRotationFactor(0, 1, I, 2.0, 0.0).ok()) << "no sigma";
    EXPECT_FALSE(graph.AddVioRotationFactor(1, 1, I, 2.0, 0.01).ok()) << "one node";
    EXPECT_FALSE(graph.AddVioRotationFactor(0, 9, I, 2.0, 0.01).ok()) << "a missing node";
    EXPECT_TRUE(graph.AddRotationFactor(0, 1, I, 0.01).ok());
    EXPECT_FALSE(graph.AddRotationFactor(0, 1, 1.01 * I, 0.01).ok()) << "not a rotation";
    EXPECT_FALSE(graph.AddRotationFactor(0, 1, nan_rotation, 0.01).ok());
    EXPECT_FALSE(graph.AddRotationFactor(0, 1, I, 0.0).ok()) << "no sigma";
    EXPECT_FALSE(graph.AddRotationFactor(0, 1, I, std::nan("")).ok()) << "NaN sigma";
    EXPECT_FALSE(graph.AddRotationFactor(1, 1, I, 0.01).ok()) << "one node";
    EXPECT_FALSE(graph.AddRotationFactor(0, 9, I, 0.01).ok()) << "a missing node";
    EXPECT_EQ(graph.RotationFactorCount(), 1u);
    EXPECT_TRUE(graph.SetRotationFactorSigma(0, 0.02).ok());
    EXPECT_FALSE(graph.SetRotationFactorSigma(1, 0.02).ok()) << "no such factor";
    EXPECT_FALSE(graph.SetRotationFactorSigma(0, -0.02).ok());
    EXPECT_FALSE(graph.SetRotationFactorSigma(0, std::nan("")).ok());
    EXPECT_FALSE(graph.SetYawRateBiasPrior(-1.0).ok());
    EXPECT_FALSE(graph.SetYawRateBiasPrior(std::nan("")).ok());
    EXPECT_EQ(graph.LoopEdgeCount(), 0u);
}

}  // namespace
}  // namespace sonarmap::backend
