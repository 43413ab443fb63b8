#include "backend/pose_graph.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <array>
#include <chrono>
#include <cmath>

#include "backend/pose_graph_residuals.hpp"
#include "core/trajectory.hpp"

namespace sonarmap::backend {
namespace {

using internal::DepthError;
using internal::RelativePoseError;
using internal::RotationError;
using internal::TiltError;
using internal::VioRotationError;
using internal::YawRateBiasPrior;

struct Node {
    std::array<double, 3> p;
    std::array<double, 4> q;  // Eigen order: x, y, z, w
};

struct Edge {
    int a, b;
    Eigen::Isometry3d T_a_b;
    Matrix6d sqrt_information;
    bool in_graph = true;  // loops: false once removed
};

struct DepthFactor {
    int id;
    double z_m, sigma_m;
};

struct TiltFactor {
    int id;
    Eigen::Vector3d up;
    double sigma_rad;
};

struct RotationFactor {
    int a, b;
    Eigen::Quaterniond q_ab;
    double sigma_rad;
};

struct VioRotationFactor {
    int a, b;
    Eigen::Quaterniond q_ab;
    double dt_s, sigma_rad;
};

Status CheckInformation(const Matrix6d& information, Matrix6d* sqrt_information) {
    if (!information.allFinite()) return InvalidArgument("edge information is not finite");
    if (!(information - information.transpose()).isZero(1e-9 * (1.0 + information.norm()))) {
        return InvalidArgument("edge information is not symmetric");
    }
    const Eigen::LLT<Matrix6d> llt(information);
    if (llt.info() != Eigen::Success) {
        return InvalidArgument("edge information is not positive definite");
    }
    // Omega = L L^T = U^T U: the whitening factor is U (see the header).
    *sqrt_information = llt.matrixU();
    return Status::Ok();
}

}  // namespace

Matrix6d InformationFromSigmas(double sigma_translation_m, double sigma_rotation_rad) {
    Matrix6d information = Matrix6d::Zero();
    information.diagonal().head<3>().setConstant(1.0 / (sigma_translation_m * sigma_translation_m));
    information.diagonal().tail<3>().setConstant(1.0 / (sigma_rotation_rad * sigma_rotation_rad));
    return information;
}

struct PoseGraph::Impl {
    std::vector<Node> nodes;
    std::vector<Edge> odometry;
    std::vector<Edge> loops;
    std::vector<DepthFactor> depth;
    std::vector<TiltFactor> tilt;
    std::vector<RotationFactor> rotation;
    std::vector<VioRotationFactor> vio_rotation;
    double yaw_rate_bias_sigma = 0.0;  // rad/s; 0: beta held at 0
    double yaw_rate_bias = 0.0;        // beta, rad/s

    bool Valid(int id) const { return id >= 0 && id < static_cast<int>(nodes.size()); }
    // A rotation factor (`what`) a -> b needs two different nodes and a rotation matrix.
    Status CheckRotationFactor(const char* what, int a, int b, const Eigen::Matrix3d& R_a_b) const {
        if (!Valid(a) || !Valid(b) || a == b) {
            return InvalidArgument(std::string(what) + " " + std::to_string(a) + " -> " +
                                   std::to_string(b) + " needs two different existing nodes");
        }
        if (!IsValidRotation(R_a_b)) {
            return InvalidArgument(std::string(what) + " needs a finite rotation matrix");
        }
        return Status::Ok();
    }
    Status AddEdge(int a, int b, const Eigen::Isometry3d& T_a_b, const Matrix6d& information,
                   std::vector<Edge>* edges) {
        if (!Valid(a) || !Valid(b) || a == b) {
            return InvalidArgument("edge " + std::to_string(a) + " -> " + std::to_string(b) +
                                   " needs two different existing nodes");
        }
        if (!T_a_b.matrix().allFinite()) return InvalidArgument("edge pose is not finite");
        Matrix6d sqrt_information;
        SONARMAP_RETURN_IF_ERROR(CheckInformation(information, &sqrt_information));
        edges->push_back({a, b, T_a_b, sqrt_information});
        return Status::Ok();
    }
};

PoseGraph::PoseGraph() : impl_(std::make_unique<Impl>()) {}
PoseGraph::~PoseGraph() = default;

int PoseGraph::AddNode(const Eigen::Isometry3d& T_world_node) {
    impl_->nodes.emplace_back();
    const int id = static_cast<int>(impl_->nodes.size()) - 1;
    SetNodePose(id, T_world_node);
    return id;
}

size_t PoseGraph::NodeCount() const { return impl_->nodes.size(); }

Eigen::Isometry3d PoseGraph::NodePose(int id) const {
    const Node& node = impl_->nodes.at(id);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(node.q[3], node.q[0], node.q[1], node.q[2])
                     .normalized()
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(node.p[0], node.p[1], node.p[2]);
    return T;
}

void PoseGraph::SetNodePose(int id, const Eigen::Isometry3d& T_world_node) {
    Node& node = impl_->nodes.at(id);
    const Eigen::Quaterniond q = Eigen::Quaterniond(T_world_node.linear()).normalized();
    node.q = {q.x(), q.y(), q.z(), q.w()};
    const Eigen::Vector3d& p = T_world_node.translation();
    node.p = {p.x(), p.y(), p.z()};
}

Status PoseGraph::AddOdometryEdge(int a, int b, const Eigen::Isometry3d& T_a_b,
                                  const Matrix6d& information) {
    return impl_->AddEdge(a, b, T_a_b, information, &impl_->odometry);
}

Status PoseGraph::AddLoopEdge(int a, int b, const Eigen::Isometry3d& T_a_b,
                              const Matrix6d& information) {
    return impl_->AddEdge(a, b, T_a_b, information, &impl_->loops);
}

Status PoseGraph::AddDepthFactor(int id, double z_world_m, double sigma_m) {
    if (!impl_->Valid(id)) return InvalidArgument("depth factor on a missing node");
    if (!std::isfinite(z_world_m) || !(sigma_m > 0.0)) {
        return InvalidArgument("depth factor needs a finite z and a positive sigma");
    }
    impl_->depth.push_back({id, z_world_m, sigma_m});
    return Status::Ok();
}

Status PoseGraph::AddTiltFactor(int id, const Eigen::Vector3d& up_in_node, double sigma_rad) {
    if (!impl_->Valid(id)) return InvalidArgument("tilt factor on a missing node");
    if (!up_in_node.allFinite() || !(up_in_node.norm() > 0.5) || !(sigma_rad > 0.0)) {
        return InvalidArgument("tilt factor needs a finite unit up vector and a positive sigma");
    }
    impl_->tilt.push_back({id, up_in_node.normalized(), sigma_rad});
    return Status::Ok();
}

Status PoseGraph::AddRotationFactor(int a, int b, const Eigen::Matrix3d& R_a_b, double sigma_rad) {
    SONARMAP_RETURN_IF_ERROR(impl_->CheckRotationFactor("rotation factor", a, b, R_a_b));
    if (!(sigma_rad > 0.0) || !std::isfinite(sigma_rad)) {
        return InvalidArgument("rotation factor needs a positive finite sigma");
    }
    impl_->rotation.push_back({a, b, Eigen::Quaterniond(R_a_b).normalized(), sigma_rad});
    return Status::Ok();
}

size_t PoseGraph::RotationFactorCount() const { return impl_->rotation.size(); }

Status PoseGraph::SetRotationFactorSigma(size_t index, double sigma_rad) {
    if (index >= impl_->rotation.size()) {
        return InvalidArgument("rotation factor " + std::to_string(index) + " does not exist (" +
                               std::to_string(impl_->rotation.size()) + " added)");
    }
    if (!(sigma_rad > 0.0) || !std::isfinite(sigma_rad)) {
        return InvalidArgument("rotation factor needs a positive finite sigma");
    }
    impl_->rotation[index].sigma_rad = sigma_rad;
    return Status::Ok();
}

Status PoseGraph::AddVioRotationFactor(int a, int b, const Eigen::Matrix3d& R_a_b, double dt_s,
                                       double sigma_rad) {
    SONARMAP_RETURN_IF_ERROR(impl_->CheckRotationFactor("VIO rotation factor", a, b, R_a_b));
    if (!(dt_s >= 0.0) || !std::isfinite(dt_s) || !(sigma_rad > 0.0) || !std::isfinite(sigma_rad)) {
        return InvalidArgument(
            "VIO rotation factor needs a finite time span >= 0 and a positive sigma");
    }
    impl_->vio_rotation.push_back({a, b, Eigen::Quaterniond(R_a_b).normalized(), dt_s, sigma_rad});
    return Status::Ok();
}

Status PoseGraph::SetYawRateBiasPrior(double sigma_rad_s) {
    if (!(sigma_rad_s >= 0.0) || !std::isfinite(sigma_rad_s)) {
        return InvalidArgument("yaw rate bias prior sigma must be finite and not negative");
    }
    impl_->yaw_rate_bias_sigma = sigma_rad_s;
    if (sigma_rad_s == 0.0) impl_->yaw_rate_bias = 0.0;
    return Status::Ok();
}

double PoseGraph::YawRateBias() const { return impl_->yaw_rate_bias; }

size_t PoseGraph::LoopEdgeCount() const { return impl_->loops.size(); }

PoseGraph::LoopResidual PoseGraph::LoopEdgeResidual(size_t loop_index) const {
    const Edge& edge = impl_->loops.at(loop_index);
    const Eigen::Isometry3d E =
        edge.T_a_b.inverse() * (NodePose(edge.a).inverse() * NodePose(edge.b));
    LoopResidual residual;
    residual.translation_m = E.translation().norm();
    residual.rotation_deg = Eigen::AngleAxisd(E.linear()).angle() * 180.0 / M_PI;
    return residual;
}

std::optional<size_t> PoseGraph::WorstLoopOver(double max_rotation_deg,
                                               double max_translation_m) const {
    std::optional<size_t> worst;
    double worst_score = 1.0;
    for (size_t i = 0; i < impl_->loops.size(); ++i) {
        if (!impl_->loops[i].in_graph) continue;
        const LoopResidual r = LoopEdgeResidual(i);
        const double score =
            std::max(max_rotation_deg > 0.0 ? r.rotation_deg / max_rotation_deg : 0.0,
                     max_translation_m > 0.0 ? r.translation_m / max_translation_m : 0.0);
        if (score > worst_score) {
            worst = i;
            worst_score = score;
        }
    }
    return worst;
}

bool PoseGraph::RemoveLoopEdge(size_t loop_index) {
    if (!LoopEdgeInGraph(loop_index)) return false;
    impl_->loops[loop_index].in_graph = false;
    return true;
}

bool PoseGraph::LoopEdgeInGraph(size_t loop_index) const {
    return loop_index < impl_->loops.size() && impl_->loops[loop_index].in_graph;
}

double PoseGraph::LoopResidualSigmas(size_t loop_index) const {
    const Edge& edge = impl_->loops.at(loop_index);
    const Node& a = impl_->nodes[edge.a];
    const Node& b = impl_->nodes[edge.b];
    Eigen::Matrix<double, 6, 1> residual;
    RelativePoseError(edge.T_a_b, edge.sqrt_information)(a.p.data(), a.q.data(), b.p.data(),
                                                         b.q.data(), residual.data());
    return residual.norm();
}

Result<PoseGraphSummary> PoseGraph::Optimize(const PoseGraphOptions& options) {
    PoseGraphSummary summary;
    if (impl_->nodes.size() < 2) return summary;
    const auto start = std::chrono::steady_clock::now();
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver_options.max_num_iterations = options.max_iterations;
    solver_options.function_tolerance = options.function_tolerance;
    solver_options.num_threads = options.num_threads;
    solver_options.logging_type = ceres::SILENT;
    std::string why;
    if (!solver_options.IsValid(&why)) return InvalidArgument("pose graph solver: " + why);

    // Two passes. A loop closed after a long drift starts many sigmas off, and a redescending
    // loss (Cauchy) would call it an outlier before the graph has moved. So the first pass uses
    // Huber (convex: every loop pulls, outliers only linearly), the second Cauchy from there,
    // where good loops now fit and a wrong one stands out and loses its weight.
    ceres::Solver::Summary ceres_summary;
    for (int pass = 0; pass < 2; ++pass) {
        ceres::Problem problem;
        const auto add_edge = [&](const Edge& edge, ceres::LossFunction* loss) {
            Node& a = impl_->nodes[edge.a];
            Node& b = impl_->nodes[edge.b];
            problem.AddResidualBlock(RelativePoseError::Create(edge.T_a_b, edge.sqrt_information),
                                     loss, a.p.data(), a.q.data(), b.p.data(), b.q.data());
        };
        for (const Edge& edge : impl_->odometry) add_edge(edge, nullptr);
        for (const Edge& edge : impl_->loops) {
            if (!edge.in_graph) continue;
            add_edge(edge, pass == 0 ? static_cast<ceres::LossFunction*>(
                                           new ceres::HuberLoss(options.loop_loss_scale))
                                     : new ceres::CauchyLoss(options.loop_loss_scale));
        }
        for (const DepthFactor& factor : impl_->depth) {
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DepthError, 1, 3>(
                                         new DepthError(factor.z_m, factor.sigma_m)),
                                     nullptr, impl_->nodes[factor.id].p.data());
        }
        for (const TiltFactor& factor : impl_->tilt) {
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TiltError, 3, 4>(
                                         new TiltError(factor.up, factor.sigma_rad)),
                                     nullptr, impl_->nodes[factor.id].q.data());
        }
        for (const RotationFactor& factor : impl_->rotation) {
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationError, 3, 4, 4>(
                                         new RotationError(factor.q_ab, factor.sigma_rad)),
                                     nullptr, impl_->nodes[factor.a].q.data(),
                                     impl_->nodes[factor.b].q.data());
        }
        double* beta = &impl_->yaw_rate_bias;
        for (const VioRotationFactor& factor : impl_->vio_rotation) {
            problem.AddResidualBlock(
                new ceres::AutoDiffCostFunction<VioRotationError, 3, 4, 4, 1>(
                    new VioRotationError(factor.q_ab, factor.dt_s, factor.sigma_rad)),
                nullptr, impl_->nodes[factor.a].q.data(), impl_->nodes[factor.b].q.data(), beta);
        }
        if (problem.HasParameterBlock(beta)) {
            if (impl_->yaw_rate_bias_sigma > 0.0) {
                problem.AddResidualBlock(new ceres::AutoDiffCostFunction<YawRateBiasPrior, 1, 1>(
                                             new YawRateBiasPrior(impl_->yaw_rate_bias_sigma)),
                                         nullptr, beta);
            } else {
                problem.SetParameterBlockConstant(beta);
            }
        }
        for (Node& node : impl_->nodes) {
            if (problem.HasParameterBlock(node.q.data())) {
                problem.SetManifold(node.q.data(), new ceres::EigenQuaternionManifold);
            }
        }
        Node& first = impl_->nodes.front();
        if (problem.HasParameterBlock(first.p.data())) {
            problem.SetParameterBlockConstant(first.p.data());
            problem.SetParameterBlockConstant(first.q.data());
        }
        ceres::Solver::Summary pass_summary;
        ceres::Solve(solver_options, &problem, &pass_summary);
        if (pass == 0) summary.initial_cost = pass_summary.initial_cost;
        summary.iterations += static_cast<int>(pass_summary.iterations.size());
        ceres_summary = pass_summary;
        if (!pass_summary.IsSolutionUsable() || impl_->loops.empty()) break;
    }

    summary.final_cost = ceres_summary.final_cost;
    summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
    summary.report = ceres_summary.BriefReport();
    summary.solve_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!ceres_summary.IsSolutionUsable()) {
        return Status(ErrorCode::kInternal, "pose graph: " + summary.report);
    }
    return summary;
}

}  // namespace sonarmap::backend
