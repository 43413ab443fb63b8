// The back half of `sonarmap map`: keyframes from the odometry become a pose graph, loops are
// searched and verified keyframe by keyframe in time order (LoopGraph::AddKeyframe, online as
// each keyframe is taken, a few keyframes late; the last ones by LoopGraph::SearchDeferred),
// the graph is optimised on every accepted loop and once at the end (LoopGraph::Optimize),
// and every scan's pose is corrected by the optimised keyframes around it
// (CorrectScanPoses). CloseLoops runs the same steps over a finished odometry run.
//
// Odometry edge between consecutive keyframes a, b, d = distance travelled between them, u =
// the scans between them whose motion no aid measured (Keyframe::unaided_scans: VIO gaps
// bridged by constant velocity, skipped registrations):
//   sigma_t = odometry_sigma_m + odometry_sigma_per_m d + odometry_sigma_m_per_unaided u,
//   sigma_r = odometry_sigma_deg + odometry_sigma_deg_per_m d
//             + odometry_sigma_deg_per_unaided u                    (diagonal information)
// Loop edges: the ICP Hessian's information (or loop_sigma_m / loop_sigma_deg) under the pose
// graph's robust loss.
// Pruning: after the final optimisation (LoopGraph::Optimize; after every one with
// prune_online), the residual of loop edge a -> b, E = T_ab^-1 T_a^-1 T_b at the optimised
// poses, scores s = max(angle(E) / prune_residual_deg, |t(E)| / prune_residual_m) (a term whose
// limit is 0 left out). While the worst loop scores above 1 it is taken out of the graph (its
// candidate rejected, saying why) and the graph optimised again. A loop alone in its part of
// the graph is fitted almost exactly; one that the odometry and the other loops contradict
// keeps a residual the robust loss only down-weights. A pruned loop stays remembered by the
// loop closer (its region rule and Eq. C). Fusion PGO, false loops over the twelve seeded
// runs 5 -> 1; on six held-out container and pier runs 11 -> 5 (docs/benchmarks.md,
// "Session 23").
// Depth factors (optional) on each keyframe: z = z_surface - depth(t), depth_sigma_m.
// Tilt factors (gravity-aligned keyframes): R_k^T e_z = the odometry keyframe's, tilt_sigma_deg.
// Scan poses: with C_k = T_opt,k T_odo,k^-1 the correction of keyframe k, a scan at time t
// between keyframes a and b gets T(t) = Interp(C_a, C_b, (t - t_a) / (t_b - t_a)) T_odo(t);
// before the first keyframe C_0, after the last one C_last.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "backend/loop_closure.hpp"
#include "backend/pose_graph.hpp"
#include "core/trajectory.hpp"
#include "engine/odometry_run.hpp"
#include "io/dataset.hpp"

namespace sonarmap::engine {

struct LoopGraphConfig {
    bool loops_enabled = true;
    backend::LoopClosureConfig loops;
    backend::PoseGraphOptions graph;
    double odometry_sigma_m = 0.02;      // per edge, plus per metre travelled:
    double odometry_sigma_per_m = 0.01;  // 1 %: the odometry's drift
    double odometry_sigma_deg = 0.2;
    double odometry_sigma_deg_per_m = 0.1;
    // Per scan of the edge that no aid measured (Keyframe::unaided_scans). Off: an edge across
    // a VIO gap is 5-15 times worse than the others, but loosening it (0.03 m / 0.3 deg a
    // scan) helped the container, not the cavern or the pier (docs/benchmarks.md, "Session 10").
    double odometry_sigma_m_per_unaided = 0.0;
    double odometry_sigma_deg_per_unaided = 0.0;
    // VIO rotation factors (backend/pose_graph.hpp): a keyframe that carries the VIO's rotation
    // from the previous one (frontend::Keyframe::vio_rotation_from_previous: no VIO gap between
    // them) adds it beside the odometry edge, sigma vio_rotation_sigma_deg +
    // vio_rotation_sigma_deg_per_sqrt_s sqrt(dt) (0: none), with the VIO's heading drift rate
    // estimated under a prior of vio_yaw_rate_bias_sigma_deg_per_min (0: not estimated). The
    // registration pulls the fusion odometry's heading off the VIO's where its local map is
    // young (container_s2: 1.5 deg in its first 30 s, the VIO 0.2), and a loop to those
    // keyframes inherits the bend; the VIO drifts too, but steadily (docs/benchmarks.md,
    // "Session 28").
    double vio_rotation_sigma_deg = 0.0;
    double vio_rotation_sigma_deg_per_sqrt_s = 0.0;
    double vio_yaw_rate_bias_sigma_deg_per_min = 0.0;
    // Span factors (with the VIO rotation factors only): every odometry_span_keyframes-th
    // keyframe k also holds the odometry's rotation from keyframe k - span to k, when a VIO
    // factor lies on that span (0 keyframes or a 0 sigma: none). The odometry's heading error
    // does not grow like a random walk over the edges, as the edges' sigmas say: the
    // scan-to-map registration holds it to its local map, so it levels off within ~30 edges
    // (cave700_s1: 0.040 deg rms an edge, 0.16 / 0.20 / 0.16 deg between keyframes 30 / 200 /
    // 600 apart), while the VIO's heading is a random walk (0.036 deg an edge, 0.50 over 100).
    // Without the spans the VIO's walk wins over the tunnel's heading. Where the view fixes
    // heading badly the odometry's error is large (containers: 0.6-1.3 deg over 30 edges), so
    // the sigma is estimated before every optimisation from the odometry's disagreement with
    // the VIO over every run of `span` edges, the VIO's drift and its own variance taken out,
    // and held at odometry_span_sigma_min_deg or more (docs/benchmarks.md, "Session 29").
    // Rotation only; translation keeps the edges'. (Anchoring every factor at the first
    // keyframe instead was measured and lost: the tail of the odometry's error, 0.6 deg,
    // then fought the loops.)
    int odometry_span_keyframes = 0;
    double odometry_span_sigma_min_deg = 0.0;
    // Loop edges weighted by the verification's ICP Hessian (backend::LoopInformation), or
    // by the fixed sigmas below.
    bool loop_information_from_icp = true;
    double loop_sigma_m = 0.05;   // a verified scan-to-submap match
    double loop_sigma_deg = 3.0;  // verification fixes roll about a tunnel axis poorly
    bool depth_factors = false;
    double depth_sigma_m = 0.03;  // the sensor's 2 cm noise and some margin
    // Tilt factors: when the keyframes' roll and pitch come from gravity
    // (loops.gravity_aligned_keyframes, `--mode fusion`), each keyframe whose edge no VIO gap
    // interrupted keeps the odometry's up direction with this sigma (0: none). The fusion
    // odometry's tilt is good to ~0.03 deg rms (cavern_s1); without the factors the graph,
    // whose rotation sigmas are isotropic, met loops and depth partly by tilting the keyframes
    // (0.07 deg rms). Fusion PGO, seed 1, 0 -> 0.02: cave700 z RMSE 0.038 -> 0.011 m, container
    // ATE 0.177 -> 0.104 m, cavern mesh 0.0153 -> 0.0144 m; false loops cave 0 -> 0, cavern
    // 0 -> 0, pier 0 -> 1, container 7 -> 6 (docs/benchmarks.md, "Session 16").
    double tilt_sigma_deg = 0.02;
    // Pruning of loops the optimised graph disagrees with (header); both 0: off. The angle
    // limit holds with gravity-aligned keyframes (loops.gravity_aligned_keyframes, fusion);
    // without gravity, prune_residual_deg_no_gravity does: loops then fix roll about a
    // tunnel's axis poorly, and a true loop of the 60 m test cave keeps 1.6 deg.
    double prune_residual_deg = 0.75;
    double prune_residual_deg_no_gravity = 0.0;
    double prune_residual_m = 0.3;
    // Prune after every optimisation (true), or only after the final one (LoopGraph::Optimize).
    // Online, over the container and pier runs of seeds 1-3: 5 -> 2 false loops but 5 true ones
    // pruned and a new false one, as the estimates later windows are built from moved.
    bool prune_online = false;

    // Also checks that loops.min_keyframe_gap exceeds loops.submap_window: a target's submap
    // (t - w .. t + w) must be complete when the query keyframe arrives.
    [[nodiscard]] bool IsValid(std::string* why) const;
};

// What one LoopGraph::AddKeyframe call did.
struct KeyframeUpdate {
    int keyframe = 0;                                // the keyframe's index
    std::vector<backend::LoopCandidate> candidates;  // tried, accepted or not (their query
                                                     // is the keyframe searched)
    int accepted = 0;                                // loops accepted (one optimisation each)
};

// The incremental pose graph over keyframes. Not thread-safe.
class LoopGraph {
  public:
    // Fails when `config` is not valid, saying why.
    [[nodiscard]] static Result<LoopGraph> Create(const LoopGraphConfig& config);

    LoopGraph(LoopGraph&&) noexcept;
    LoopGraph& operator=(LoopGraph&&) noexcept;
    ~LoopGraph();

    // Adds keyframes.back() (its index must be KeyframeCount()): a node chained onto the
    // optimised previous keyframe by the odometry increment, its odometry edge, a depth factor
    // at `z_world_depth_m` when given and depth factors are on, then the loop search
    // (backend::LoopCloser::Process) with an optimisation per accepted loop, for the keyframe
    // loops.QueryWindow() before it (whose query window is then complete; none while there
    // is no such keyframe). `keyframes` is
    // borrowed for the call; earlier entries must be the ones added before.
    [[nodiscard]] Result<KeyframeUpdate> AddKeyframe(
        const std::vector<frontend::Keyframe>& keyframes,
        const std::optional<double>& z_world_depth_m = std::nullopt);

    // The loop search for the keyframes whose search AddKeyframe deferred (the newest
    // loops.QueryWindow(): their query windows are now as complete as they will
    // be), with an optimisation per accepted loop. `keyframes`: all of them, as added. After
    // it, each keyframe added is searched at once.
    [[nodiscard]] Result<KeyframeUpdate> SearchDeferred(
        const std::vector<frontend::Keyframe>& keyframes);

    // The final optimisation. Keyframes may still be added afterwards (online).
    [[nodiscard]] Status Optimize();

    size_t KeyframeCount() const;
    // T_world_keyframe, optimised as far as the graph has got.
    const std::vector<Eigen::Isometry3d>& T_world_keyframe() const;
    // The VIO's heading drift rate as estimated (rad/s about the world's z; 0 when not
    // estimated: vio_yaw_rate_bias_sigma_deg_per_min 0).
    double YawRateBias() const;
    // The span factors' sigma at the last optimisation, rad (0: no span factor).
    double OdometrySpanSigma() const;
    // Every candidate tried, in order.
    const std::vector<backend::LoopCandidate>& candidates() const;
    int accepted() const;  // in the graph now: accepted, less those pruned since
    int pruned() const;    // accepted, then pruned (header)
    // The pruned loops as indices into candidates(), in the order they were taken out.
    const std::vector<size_t>& pruned_loops() const;
    int optimizations() const;
    double search_verify_s() const;  // inside the loop search and verification
    double verify_s() const;         // of it, inside the candidates' verification
    double optimize_s() const;       // inside Ceres

  private:
    struct Impl;
    explicit LoopGraph(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

// Every scan of `T_world_sonar_odometry` corrected by the keyframes' corrections (header):
// `keyframes` hold the odometry poses, `T_world_keyframe` the optimised ones (same length,
// at least one).
[[nodiscard]] Result<Trajectory> CorrectScanPoses(
    const Trajectory& T_world_sonar_odometry, const std::vector<frontend::Keyframe>& keyframes,
    const std::vector<Eigen::Isometry3d>& T_world_keyframe);

struct LoopGraphResult {
    std::vector<Eigen::Isometry3d> T_world_keyframe;  // optimised
    std::vector<backend::LoopCandidate> candidates;   // every candidate tried, in order
    int accepted = 0;
    int pruned = 0;
    std::vector<size_t> pruned_loops;  // into `candidates`, in pruning order
    int optimizations = 0;
    double search_verify_s = 0.0;
    double verify_s = 0.0;  // of search_verify_s: the candidates' verification
    double optimize_s = 0.0;
    Trajectory T_world_sonar;  // every scan, corrected
};

// A LoopGraph fed the run's keyframes one by one, optimised at the end, and the scans
// corrected. `depth` may be null (no depth factors); otherwise z_world = z_surface_m - depth at
// each keyframe (engine::DepthZ).
[[nodiscard]] Result<LoopGraphResult> CloseLoops(const OdometryRunResult& odometry,
                                                 const std::vector<io::DepthSample>* depth,
                                                 double z_surface_m, const LoopGraphConfig& config);

}  // namespace sonarmap::engine
