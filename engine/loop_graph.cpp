#include "engine/loop_graph.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <sstream>

#include "engine/sensor_aiding.hpp"

namespace sonarmap::engine {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

double Seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

bool LoopGraphConfig::IsValid(std::string* why) const {
    std::string problem;
    if (!loops.IsValid(&problem)) {
        problem = "loop closure: " + problem;
    } else if (loops.min_keyframe_gap <= loops.submap_window) {
        problem = "loop closure: min_keyframe_gap must exceed submap_window";
    } else if (!(odometry_sigma_m > 0.0) || !(odometry_sigma_deg > 0.0) ||
               !(odometry_sigma_per_m >= 0.0) || !(odometry_sigma_deg_per_m >= 0.0) ||
               !(odometry_sigma_m_per_unaided >= 0.0) || !(odometry_sigma_deg_per_unaided >= 0.0)) {
        problem =
            "pose graph: odometry sigmas must be positive (per metre and per unaided scan: not "
            "negative)";
    } else if (!(loop_sigma_m > 0.0) || !(loop_sigma_deg > 0.0) || !(depth_sigma_m > 0.0)) {
        problem = "pose graph: loop and depth sigmas must be positive";
    } else if (!(vio_rotation_sigma_deg >= 0.0) || !std::isfinite(vio_rotation_sigma_deg) ||
               !(vio_rotation_sigma_deg_per_sqrt_s >= 0.0) ||
               !std::isfinite(vio_rotation_sigma_deg_per_sqrt_s) ||
               !(vio_yaw_rate_bias_sigma_deg_per_min >= 0.0) ||
               !std::isfinite(vio_yaw_rate_bias_sigma_deg_per_min)) {
        problem =
            "pose graph: vio_rotation_sigma_deg, vio_rotation_sigma_deg_per_sqrt_s and "
            "vio_yaw_rate_bias_sigma_deg_per_min must be finite and not negative (0: off)";
    } else if (odometry_span_keyframes < 0 || !(odometry_span_sigma_min_deg >= 0.0) ||
               !std::isfinite(odometry_span_sigma_min_deg)) {
        problem =
            "pose graph: odometry_span_keyframes must not be negative (0: off), and "
            "odometry_span_sigma_min_deg finite and not negative (0: off), got " +
            std::to_string(odometry_span_keyframes) + " and " +
            std::to_string(odometry_span_sigma_min_deg);
    } else if (!(tilt_sigma_deg >= 0.0) || !std::isfinite(tilt_sigma_deg)) {
        problem = "pose graph: tilt_sigma_deg must be finite and not negative";
    } else if (!(prune_residual_deg >= 0.0) || !std::isfinite(prune_residual_deg) ||
               !(prune_residual_deg_no_gravity >= 0.0) ||
               !std::isfinite(prune_residual_deg_no_gravity) || !(prune_residual_m >= 0.0) ||
               !std::isfinite(prune_residual_m)) {
        problem =
            "pose graph: prune_residual_deg, prune_residual_deg_no_gravity and prune_residual_m "
            "must be finite and not negative (0: off)";
    }
    if (why != nullptr) *why = problem;
    return problem.empty();
}

namespace {

// One odometry edge's turn about the world's vertical (u = R_world_previous^T e_z), the odometry's
// and the VIO's (none across a VIO gap), with the VIO factor's variance.
struct EdgeHeading {
    double odometry_rad = 0.0;
    std::optional<double> vio_rad;
    double vio_variance_rad2 = 0.0;
    double dt_s = 0.0;
};

// The turn of R_previous_this about the world's vertical seen from the previous keyframe.
double HeadingTurnRad(const Eigen::Matrix3d& R_world_previous,
                      const Eigen::Matrix3d& R_previous_this) {
    const Eigen::AngleAxisd turn(R_previous_this);
    return turn.angle() * turn.axis().dot(R_world_previous.transpose() * Eigen::Vector3d::UnitZ());
}

// The odometry's heading error over `span` edges, from its disagreement with the VIO (header):
// over every run of `span` edges that all carry the VIO's turn, x = sum(odometry - VIO) over
// T = sum(dt); the VIO's drift b = sum(x T) / sum(T^2) is taken out, and the VIO's own share
// (the sum of its factors' variances) is taken off the mean square:
//   sigma^2 = mean((x - b T)^2) - mean(sum var_vio).
// 0 when no such run exists or the VIO explains it all.
double HeadingDisagreementSigmaRad(const std::vector<EdgeHeading>& headings, int span) {
    if (span < 1 || static_cast<int>(headings.size()) < span) return 0.0;
    const size_t n = headings.size();
    // Prefix sums: x, T, VIO variance, and the edges without the VIO's turn.
    std::vector<double> x(n + 1, 0.0), t(n + 1, 0.0), v(n + 1, 0.0);
    std::vector<int> gaps(n + 1, 0);
    for (size_t i = 0; i < n; ++i) {
        const EdgeHeading& h = headings[i];
        x[i + 1] = x[i] + (h.vio_rad ? h.odometry_rad - *h.vio_rad : 0.0);
        t[i + 1] = t[i] + h.dt_s;
        v[i + 1] = v[i] + h.vio_variance_rad2;
        gaps[i + 1] = gaps[i] + (h.vio_rad ? 0 : 1);
    }
    std::vector<std::array<double, 3>> runs;  // x, T, VIO variance
    for (size_t end = static_cast<size_t>(span); end <= n; ++end) {
        const size_t begin = end - static_cast<size_t>(span);
        if (gaps[end] != gaps[begin]) continue;
        runs.push_back({x[end] - x[begin], t[end] - t[begin], v[end] - v[begin]});
    }
    if (runs.empty()) return 0.0;
    double xt = 0.0, tt = 0.0;
    for (const auto& r : runs) xt += r[0] * r[1], tt += r[1] * r[1];
    const double drift = tt > 0.0 ? xt / tt : 0.0;
    double mean_square = 0.0, vio_share = 0.0;
    for (const auto& r : runs) {
        mean_square += (r[0] - drift * r[1]) * (r[0] - drift * r[1]);
        vio_share += r[2];
    }
    const double variance = (mean_square - vio_share) / static_cast<double>(runs.size());
    return variance > 0.0 ? std::sqrt(variance) : 0.0;
}

}  // namespace

struct LoopGraph::Impl {
    explicit Impl(const LoopGraphConfig& c)
        : config(c), closer(c.loops), deferred_keyframes(c.loops.QueryWindow()) {
        // Valid (IsValid checked it): finite and not negative.
        const Status bias =
            graph.SetYawRateBiasPrior(c.vio_yaw_rate_bias_sigma_deg_per_min * kDegToRad / 60.0);
        assert(bias.ok());
        (void)bias;
    }

    Status Solve() {
        const auto start = std::chrono::steady_clock::now();
        // Every rotation factor of the graph is a span factor (AddKeyframe).
        if (graph.RotationFactorCount() > 0) {
            span_sigma_rad =
                std::max(config.odometry_span_sigma_min_deg * kDegToRad,
                         HeadingDisagreementSigmaRad(headings, config.odometry_span_keyframes));
            for (size_t i = 0; i < graph.RotationFactorCount(); ++i) {
                SONARMAP_RETURN_IF_ERROR(graph.SetRotationFactorSigma(i, span_sigma_rad));
            }
        }
        const Result<backend::PoseGraphSummary> summary = graph.Optimize(config.graph);
        if (!summary.ok()) return summary.status();
        ++optimizations;
        optimize_s += Seconds(start);
        for (size_t k = 0; k < estimate.size(); ++k) {
            estimate[k] = graph.NodePose(static_cast<int>(k));
        }
        return Status::Ok();
    }

    // An optimisation, then (`prune`) the pruning of the loops it disagrees with (header).
    Status OptimizeAll(bool prune) {
        SONARMAP_RETURN_IF_ERROR(Solve());
        while (prune) {
            const double limit_deg = config.loops.gravity_aligned_keyframes
                                         ? config.prune_residual_deg
                                         : config.prune_residual_deg_no_gravity;
            const std::optional<size_t> worst =
                graph.WorstLoopOver(limit_deg, config.prune_residual_m);
            if (!worst || !graph.RemoveLoopEdge(*worst)) break;
            const backend::PoseGraph::LoopResidual miss = graph.LoopEdgeResidual(*worst);
            backend::LoopCandidate& loop = candidates[loop_candidate[*worst]];
            std::ostringstream why;
            why.precision(3);
            why << "pruned: the optimised graph misses it by " << miss.translation_m << " m / "
                << miss.rotation_deg << " deg (limit";
            if (limit_deg > 0.0) why << " " << limit_deg << " deg";
            if (config.prune_residual_m > 0.0) why << " " << config.prune_residual_m << " m";
            why << ")";
            loop.accepted = false;
            loop.pruned = true;
            loop.reason = why.str();
            --accepted;
            pruned_loops.push_back(loop_candidate[*worst]);
            SONARMAP_RETURN_IF_ERROR(Solve());
        }
        return Status::Ok();
    }

    // Loops searched and verified for keyframe `query`, each accepted one optimised.
    Status Search(const std::vector<frontend::Keyframe>& keyframes, int query,
                  KeyframeUpdate* update) {
        if (!config.loops_enabled) return Status::Ok();
        const auto search_start = std::chrono::steady_clock::now();
        std::vector<backend::LoopCandidate> tried =
            closer.Process(keyframes, estimate, path_m, query);
        search_verify_s += Seconds(search_start);
        const backend::Matrix6d fixed_information =
            backend::InformationFromSigmas(config.loop_sigma_m, config.loop_sigma_deg * kDegToRad);
        for (const backend::LoopCandidate& candidate : tried) {
            verify_s += candidate.verify_s;
            candidates.push_back(candidate);
            update->candidates.push_back(candidate);
            if (!candidate.accepted) continue;
            SONARMAP_RETURN_IF_ERROR(graph.AddLoopEdge(
                candidate.target, candidate.query, candidate.T_target_query,
                config.loop_information_from_icp ? candidate.information : fixed_information));
            loop_candidate.push_back(candidates.size() - 1);
            ++accepted;
            ++update->accepted;
            SONARMAP_RETURN_IF_ERROR(OptimizeAll(config.prune_online));
        }
        return Status::Ok();
    }

    LoopGraphConfig config;
    backend::PoseGraph graph;
    backend::LoopCloser closer;
    int deferred_keyframes;  // keyframe q is searched when q + this many has been added
    std::vector<Eigen::Isometry3d> estimate;  // T_world_keyframe
    std::vector<double> path_m;               // odometry path length at each keyframe
    std::vector<EdgeHeading> headings;        // per odometry edge (keyframe 1, 2, ...)
    double span_sigma_rad = 0.0;              // the span factors' sigma at the last solve
    std::vector<backend::LoopCandidate> candidates;
    std::vector<size_t> loop_candidate;  // per loop edge id of `graph`: its entry in `candidates`
    int accepted = 0;
    std::vector<size_t> pruned_loops;  // into `candidates`, in pruning order
    int optimizations = 0;
    double search_verify_s = 0.0;
    double verify_s = 0.0;  // of search_verify_s: the candidates' verification
    double optimize_s = 0.0;
};

Result<LoopGraph> LoopGraph::Create(const LoopGraphConfig& config) {
    std::string why;
    if (!config.IsValid(&why)) return InvalidArgument(why);
    return LoopGraph(std::make_unique<Impl>(config));
}

LoopGraph::LoopGraph(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LoopGraph::LoopGraph(LoopGraph&&) noexcept = default;
LoopGraph& LoopGraph::operator=(LoopGraph&&) noexcept = default;
LoopGraph::~LoopGraph() = default;

Result<KeyframeUpdate> LoopGraph::AddKeyframe(const std::vector<frontend::Keyframe>& keyframes,
                                              const std::optional<double>& z_world_depth_m) {
    Impl& s = *impl_;
    const size_t q = s.estimate.size();
    if (keyframes.size() != q + 1) {
        return InvalidArgument("loop graph: keyframe " + std::to_string(keyframes.size() - 1) +
                               " added, keyframe " + std::to_string(q) + " expected");
    }
    const int id = static_cast<int>(q);
    const frontend::Keyframe& keyframe = keyframes[q];
    if (q == 0) {
        s.path_m.push_back(0.0);
        s.graph.AddNode(keyframe.T_world_sonar);
        s.estimate.push_back(keyframe.T_world_sonar);
    } else {
        // Chain the odometry increment onto the optimised previous keyframe.
        const Eigen::Isometry3d& T_world_previous = keyframes[q - 1].T_world_sonar;
        const Eigen::Isometry3d T_rel = T_world_previous.inverse() * keyframe.T_world_sonar;
        const double d =
            (keyframe.T_world_sonar.translation() - T_world_previous.translation()).norm();
        s.path_m.push_back(s.path_m.back() + d);
        s.graph.AddNode(s.estimate.back() * T_rel);
        s.estimate.push_back(s.estimate.back() * T_rel);
        const LoopGraphConfig& c = s.config;
        const double u = std::max(0, keyframe.unaided_scans);
        const double sigma_m =
            c.odometry_sigma_m + c.odometry_sigma_per_m * d + c.odometry_sigma_m_per_unaided * u;
        const double sigma_deg = c.odometry_sigma_deg + c.odometry_sigma_deg_per_m * d +
                                 c.odometry_sigma_deg_per_unaided * u;
        SONARMAP_RETURN_IF_ERROR(s.graph.AddOdometryEdge(
            id - 1, id, T_rel, backend::InformationFromSigmas(sigma_m, sigma_deg * kDegToRad)));
        const double dt_s = std::max(0.0, keyframe.stamp_s - keyframes[q - 1].stamp_s);
        EdgeHeading heading;
        heading.odometry_rad = HeadingTurnRad(T_world_previous.linear(), T_rel.linear());
        heading.dt_s = dt_s;
        if (c.vio_rotation_sigma_deg > 0.0 && keyframe.vio_rotation_from_previous) {
            const double sigma_rad =
                (c.vio_rotation_sigma_deg + c.vio_rotation_sigma_deg_per_sqrt_s * std::sqrt(dt_s)) *
                kDegToRad;
            SONARMAP_RETURN_IF_ERROR(s.graph.AddVioRotationFactor(
                id - 1, id, *keyframe.vio_rotation_from_previous, dt_s, sigma_rad));
            heading.vio_rad =
                HeadingTurnRad(T_world_previous.linear(), *keyframe.vio_rotation_from_previous);
            heading.vio_variance_rad2 = sigma_rad * sigma_rad;
        }
        s.headings.push_back(heading);
        // A span factor on every odometry_span_keyframes-th keyframe whose span holds a VIO
        // factor; its sigma is estimated before each optimisation (header).
        const int span = c.odometry_span_keyframes;
        if (span >= 1 && c.odometry_span_sigma_min_deg > 0.0 && id % span == 0) {
            const bool weighed =
                std::any_of(s.headings.end() - span, s.headings.end(),
                            [](const EdgeHeading& h) { return h.vio_rad.has_value(); });
            if (weighed) {
                const Eigen::Matrix3d R_span =
                    keyframes[q - span].T_world_sonar.linear().transpose() *
                    keyframe.T_world_sonar.linear();
                SONARMAP_RETURN_IF_ERROR(s.graph.AddRotationFactor(
                    id - span, id, R_span, c.odometry_span_sigma_min_deg * kDegToRad));
            }
        }
    }
    if (s.config.depth_factors && z_world_depth_m) {
        SONARMAP_RETURN_IF_ERROR(
            s.graph.AddDepthFactor(id, *z_world_depth_m, s.config.depth_sigma_m));
    }
    if (s.config.tilt_sigma_deg > 0.0 && s.config.loops.gravity_aligned_keyframes &&
        keyframe.unaided_scans <= 0) {
        SONARMAP_RETURN_IF_ERROR(
            s.graph.AddTiltFactor(id, keyframe.T_world_sonar.linear().transpose().col(2),
                                  s.config.tilt_sigma_deg * kDegToRad));
    }
    KeyframeUpdate update;
    update.keyframe = id;
    const int query = id - s.deferred_keyframes;
    if (query >= 0) SONARMAP_RETURN_IF_ERROR(s.Search(keyframes, query, &update));
    return update;
}

Result<KeyframeUpdate> LoopGraph::SearchDeferred(const std::vector<frontend::Keyframe>& keyframes) {
    Impl& s = *impl_;
    const int n = static_cast<int>(s.estimate.size());
    if (static_cast<int>(keyframes.size()) != n) {
        return InvalidArgument("loop graph: " + std::to_string(keyframes.size()) +
                               " keyframes given, " + std::to_string(n) + " added");
    }
    KeyframeUpdate update;
    update.keyframe = n - 1;
    for (int query = std::max(0, n - s.deferred_keyframes); query < n; ++query) {
        SONARMAP_RETURN_IF_ERROR(s.Search(keyframes, query, &update));
    }
    s.deferred_keyframes = 0;
    return update;
}

Status LoopGraph::Optimize() {
    if (impl_->estimate.empty()) return InvalidArgument("no keyframes: nothing to optimise");
    return impl_->OptimizeAll(true);
}

size_t LoopGraph::KeyframeCount() const { return impl_->estimate.size(); }
double LoopGraph::YawRateBias() const { return impl_->graph.YawRateBias(); }
double LoopGraph::OdometrySpanSigma() const { return impl_->span_sigma_rad; }
const std::vector<Eigen::Isometry3d>& LoopGraph::T_world_keyframe() const {
    return impl_->estimate;
}
const std::vector<backend::LoopCandidate>& LoopGraph::candidates() const {
    return impl_->candidates;
}
int LoopGraph::accepted() const { return impl_->accepted; }
int LoopGraph::pruned() const { return static_cast<int>(impl_->pruned_loops.size()); }
const std::vector<size_t>& LoopGraph::pruned_loops() const { return impl_->pruned_loops; }
int LoopGraph::optimizations() const { return impl_->optimizations; }
double LoopGraph::search_verify_s() const { return impl_->search_verify_s; }
double LoopGraph::verify_s() const { return impl_->verify_s; }
double LoopGraph::optimize_s() const { return impl_->optimize_s; }

Result<Trajectory> CorrectScanPoses(const Trajectory& T_world_sonar_odometry,
                                    const std::vector<frontend::Keyframe>& keyframes,
                                    const std::vector<Eigen::Isometry3d>& T_world_keyframe) {
    if (keyframes.empty() || keyframes.size() != T_world_keyframe.size()) {
        return InvalidArgument("scan correction: one optimised pose per keyframe expected");
    }
    std::vector<Eigen::Isometry3d> correction(keyframes.size());
    for (size_t k = 0; k < keyframes.size(); ++k) {
        correction[k] = T_world_keyframe[k] * keyframes[k].T_world_sonar.inverse();
    }
    Trajectory corrected;
    size_t next = 0;  // first keyframe after the scan
    for (const StampedPose& scan : T_world_sonar_odometry.poses()) {
        while (next < keyframes.size() && keyframes[next].stamp_s <= scan.stamp_s) ++next;
        Eigen::Isometry3d C;
        if (next == 0) {
            C = correction.front();
        } else if (next == keyframes.size()) {
            C = correction.back();
        } else {
            const double ta = keyframes[next - 1].stamp_s, tb = keyframes[next].stamp_s;
            C = InterpolatePose(correction[next - 1], correction[next],
                                (scan.stamp_s - ta) / (tb - ta));
        }
        SONARMAP_RETURN_IF_ERROR(corrected.Append(scan.stamp_s, C * scan.pose));
    }
    return corrected;
}

Result<LoopGraphResult> CloseLoops(const OdometryRunResult& odometry,
                                   const std::vector<io::DepthSample>* depth, double z_surface_m,
                                   const LoopGraphConfig& config) {
    Result<LoopGraph> graph = LoopGraph::Create(config);
    if (!graph.ok()) return graph.status();
    const std::vector<frontend::Keyframe>& keyframes = odometry.keyframes;
    if (keyframes.empty()) return InvalidArgument("no keyframes: nothing to map");
    // The graph sees the keyframes as they were taken: a growing prefix.
    std::vector<frontend::Keyframe> so_far;
    so_far.reserve(keyframes.size());
    for (const frontend::Keyframe& keyframe : keyframes) {
        so_far.push_back(keyframe);
        std::optional<double> z_world_m;
        if (depth != nullptr) z_world_m = DepthZ(*depth, z_surface_m, keyframe.stamp_s);
        const Result<KeyframeUpdate> update = graph->AddKeyframe(so_far, z_world_m);
        if (!update.ok()) return update.status();
    }
    const Result<KeyframeUpdate> deferred = graph->SearchDeferred(keyframes);
    if (!deferred.ok()) return deferred.status();
    SONARMAP_RETURN_IF_ERROR(graph->Optimize());
    LoopGraphResult result;
    result.T_world_keyframe = graph->T_world_keyframe();
    result.candidates = graph->candidates();
    result.accepted = graph->accepted();
    result.pruned = graph->pruned();
    result.pruned_loops = graph->pruned_loops();
    result.optimizations = graph->optimizations();
    result.search_verify_s = graph->search_verify_s();
    result.verify_s = graph->verify_s();
    result.optimize_s = graph->optimize_s();
    Result<Trajectory> corrected =
        CorrectScanPoses(odometry.T_world_sonar, keyframes, result.T_world_keyframe);
    if (!corrected.ok()) return corrected.status();
    result.T_world_sonar = std::move(corrected).value();
    return result;
}

}  // namespace sonarmap::engine
