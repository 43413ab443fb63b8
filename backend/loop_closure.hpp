// Loop closure: candidate search among keyframes and verification by scan-to-submap ICP.
//
// Detection (Euclidean, as in the field work): keyframe q looks for earlier keyframes t whose
// current position estimate lies within search_radius_m, that are at least min_keyframe_gap
// keyframes and min_time_gap_s seconds older, nearest first. A pair close (within
// region_keyframes at both ends) to an already accepted loop is not tried again: at most one
// loop per region. With gravity (fusion) a region may hold more (dense_region_keyframes): a
// candidate outside the small region of every accepted loop but inside the large region of one
// is tried, and kept only when it agrees with a loop of that region to
// dense_max_inconsistency_m / _deg by Eq. (C).
//
// Verification: the target's submap is the points of keyframes t-w..t+w placed in t's frame
// with their current relative poses. q's points (with gravity, those of q-k..q+k placed in q's
// frame the same way: query_window_keyframes) are registered against it point-to-plane,
// coarse to fine (surfel maps of decreasing voxel size, backend/surfel_icp.hpp; without gravity
// a finer last one, no_gravity_final_voxel_m), starting
// from the current estimate T_t_q; a degenerate match (could slide) is rejected. Accepted only when
// the fine stage converged, the inlier ratio (share of q's points with a submap point within
// inlier_distance_m) and the overlap (share within overlap_distance_m) pass, and the correction to
// the estimate is plausible for the drift (translation <= max_correction_m + max_correction_ratio *
// path).
//
// Consistency: a revisit gives a run of loops, one every few keyframes; the odometry between
// neighbouring queries and between neighbouring targets is accurate over a few metres, so two
// true loops of one run predict each other. For accepted loop (q2, t2) and candidate (q, t),
//   T_t_q (predicted) = T_t_t2 T_t2_q2 T_q2_q                                              (C)
// with T_t_t2 and T_q2_q from the current estimates. A candidate that passes verification but
// disagrees with every accepted loop within consistency_keyframes at both ends by more than
// max_inconsistency_m or _deg is rejected (a false match on repeated structure: a pier's
// piles, a container's ribs). One with no such neighbour is judged alone when the keyframes
// are gravity aligned. Without gravity (sonar-only odometry) it is held: it is accepted only
// when a later verified candidate of the same revisit (within consistency_keyframes at both
// ends, outside its region) agrees with it by Eq. (C), and then both are accepted.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "frontend/config.hpp"
#include "frontend/keyframes.hpp"

namespace sonarmap::backend {

struct LoopClosureConfig {
    double search_radius_m = 8.0;  // candidates within this of the query's estimated position
    int min_keyframe_gap = 30;     // and at least this many keyframes older
    double min_time_gap_s = 60.0;  // and at least this much older
    int max_candidates = 3;        // nearest first, per query keyframe
    int region_keyframes = 5;      // one accepted loop per (q +- r, t +- r) region
    // Densified regions (header; gravity_aligned_keyframes only, 0 or >= region_keyframes: off):
    // more loops per revisit where they agree closely. Two true fusion loops of one region
    // (seed 1, region 2) disagree by a median 0.037 m / 0.11 deg on the cavern (90 %: 0.084 m /
    // 0.28 deg) and 0.051 m / 0.12 deg on cave700, but 0.10 m / 0.91 deg on the pier and
    // 0.16 m / 0.53 deg on the container, so mainly precise revisits get denser. Fusion PGO,
    // seed 1, off -> on: cavern 26 -> 44 loops, 0 false, mesh 0.0145 -> 0.0128 m; cave700 56
    // -> 110, 0 false; container 17 -> 23, 6 -> 5 false; pier 15 -> 22, 1 -> 1 false; seed 2:
    // cavern 0 -> 1 false (the first of its region, which the rule does not judge), container
    // 3 -> 3 (docs/benchmarks.md, "Session 17"). Sonar-only loops are ~1 deg off in roll: off
    // there.
    int dense_region_keyframes = 2;
    double dense_max_inconsistency_m = 0.1;
    double dense_max_inconsistency_deg = 0.3;
    int submap_window = 10;  // w: the submap holds keyframes t-w .. t+w
    // k, with gravity_aligned_keyframes only (QueryWindow()): the query's side of the match is
    // keyframes q-k .. q+k in q's frame at their current estimates (those that exist; k below
    // min_keyframe_gap, so none is in the target's submap), one point per query_voxel_m cell
    // (0: all; k = 0: q's own points, all of them, as without gravity); the inlier ratio and
    // the overlap are always q's own points'. LoopGraph searches keyframe q when q+k arrives.
    // One scan sees a 90 x 40 deg patch, and a box or a revisit seen from one side pins the
    // yaw poorly; its neighbours widen the view. Fusion PGO, false loops, 0 -> 6: seed 1
    // container 5 -> 1, pier 1 -> 1 (0.52 m), cavern 0 -> 0, cave700 0 -> 0; seed 2 cavern
    // 1 -> 0, container 3 -> 2, pier 2 -> 0; seed 3 container 7 -> 5. Without gravity the
    // neighbours carry the odometry's tilt drift: sonar-only cavern 1 -> 2 false of 5 -> 4
    // (docs/benchmarks.md, "Session 18").
    int query_window_keyframes = 6;
    double query_voxel_m = 0.15;
    // Coarse-to-fine surfel voxel sizes of the submap (m): the first tolerates ~1 m of drift.
    std::vector<double> voxel_sizes_m = {0.5, 0.25};
    // The surface-consistent refinement of an accepted loop (backend/surfel_icp.hpp,
    // SurfaceGate; off by default). The match with all pairs decides whether a loop is
    // accepted. Then a second match, from where the first ended, keeps only the pairs on the
    // same side of the same surface (surfels oriented towards the keyframes that saw them,
    // normals within acos(surface_min_normal_cos)), both seen within surface_max_incidence_deg
    // of their normals. When it converges, passes min_constraint_ratio and stays within
    // refine_max_deg and refine_max_m of the first, its pose and Hessian make the loop's edge;
    // loops.csv says which loops took it, and why the others did not.
    // Why: nearest points pair the near half of a thin object seen from one side with the far
    // half seen from the other (the pier's pilings): that match lands 0.26 m off along the
    // pier's lanes from any start. Fusion PGO with the volume, off -> on: pier mesh 0.0323 /
    // 0.0323 / 0.0318 / 0.0287 / 0.0304 / 0.0314 -> 0.0240 / 0.0279 / 0.0315 / 0.0319 / 0.0293 /
    // 0.0309 m (seeds 1-6), container_s1 0.0383 -> 0.0303, cavern_s1 0.0110 -> 0.0106,
    // cave300_s1 0.0386 -> 0.0396, cave700_s1 0.0641 -> 0.0652; false loops over seeds 1-3
    // 1 -> 1. But the refined loops are as far off the truth along the lane as before, why the
    // maps gain is not understood, one pier seed loses, and in the unit tests' tunnel a loop's
    // pose gets worse (0.053 m, over their 0.05 m) and a region's two loops no longer agree.
    // So it stays off (docs/benchmarks.md, "Session 26").
    bool refine_surfaces = false;
    double refine_max_deg = 0.5;
    double refine_max_m = 0.5;
    double surface_min_normal_cos = 0.5;
    double surface_max_incidence_deg = 70.0;
    // Without gravity_aligned_keyframes (sonar-only odometry) one more stage at this size ends
    // the match (0: none). There the weakest direction is roll about a tunnel's axis, and the
    // 0.25 m surfels leave it ~1 deg off even from the true pose; at 0.125 m it halves.
    // It runs only on a match the stages above converged on. cave700_s1 Sonar PGO with depth,
    // 55 loops accepted either way: false ones 24 -> 12, end point 0.041 -> 0.022 m, wall
    // 162 -> 206 s (run on every candidate: 9 false, 245 s); without depth 22 -> 16, end point
    // 0.152 -> 0.046 m, 165 -> 169 s. With gravity (fusion) the tilt is held already and the
    // stage was mixed: cave700 0 -> 0 false loops, container 7 -> 5, pier 0 -> 2
    // (docs/benchmarks.md, "Session 15").
    double no_gravity_final_voxel_m = 0.125;
    // The match's degeneracy threshold (AlignPointToPlane: a step moves only along directions
    // whose lever-scaled eigenvalue exceeds this share of the largest), with gravity and
    // without. Without gravity a tunnel's roll about its axis has a share of ~1e-3, and at 3e-3
    // the match kept the roll it started from: the sonar-only odometry's, whose roll wobbles
    // 1.9 deg rms over 10 scans (cave700_s1). Loop q529-t159 there: 6.05 deg off at 3e-3, 0.75
    // deg at 1e-3; from the true relative pose 0.66 deg. Sonar PGO, false loops 3e-3 -> 1e-3:
    // cave700 seeds 1-3 9 / 5 / 7 -> 4 / 6 / 6, cavern 0 / 0 / 0 -> 0 / 0 / 0, container_s1
    // 4 -> 3; 3e-4 gave 4 / 6 / 5, 1 / 0 / 0 and 1 (docs/benchmarks.md, "Session 32"). The
    // false loops left come from the submap: the same loops from the true submap poses are
    // 0.1-0.5 deg off. The cost: a loop that starts at the truth and whose roll the scans pin
    // weakly can now follow the roll off (LoopClosureTest.DetectionSkipsRecentKeyframes...).
    double degenerate_ratio = 3e-3;
    double no_gravity_degenerate_ratio = 1e-3;
    // Smallest over largest eigenvalue of the translation Hessian: below this the match is
    // degenerate (a featureless tunnel could slide along its axis) and is not trusted. The
    // simulated caves give ~0.01 with 2-4 cm errors: rough walls and a varying section do
    // constrain the axis, weakly.
    double min_constraint_ratio = 0.002;
    int max_iterations = 100;  // per stage: point-to-point ICP is slow along a tunnel
    double inlier_distance_m = 0.15;
    double min_inlier_ratio = 0.6;
    double overlap_distance_m = 0.5;
    double min_overlap = 0.5;
    double max_correction_m = 3.0;       // plus max_correction_ratio x distance travelled
    double max_correction_ratio = 0.03;  // between t and q (3 %: above the odometry's drift)
    double max_correction_deg = 10.0;
    // When the keyframes' roll and pitch come from gravity (the odometry's gravity residual
    // with the VIO prior, `sonarmap map --mode fusion`), the match keeps their relative tilt
    // (backend/surfel_icp.hpp, Eq. 3) at this weight (1 / rad^2, the odometry's): the
    // scan-to-submap match judges roll about a tunnel axis poorly (false loops 2-6 deg off).
    bool gravity_aligned_keyframes = false;
    double gravity_weight = 1e5;
    // Eq. (C): loops within this many keyframes (query and target) are neighbours, and a
    // candidate must agree with at least one (when it has any) to this much. True loops of one
    // revisit agree to 0.1-0.3 m and 0.2-2 deg in the simulated pier and container (the VIO's
    // yaw drifts over 20 keyframes); the false ones seen there were 1.4-2 m off their
    // neighbours. 0 keyframes disables it.
    int consistency_keyframes = 20;
    double max_inconsistency_m = 1.0;
    double max_inconsistency_deg = 5.0;
    // Without gravity_aligned_keyframes, hold a loop with no accepted neighbour until a second
    // loop agrees with it (header). Sonar-only odometry drifts 3-40 deg in tilt, and the match
    // then settles in a wrong minimum that passes every test (docs/benchmarks.md, issue 5):
    // over seeds 1-3 of the five scenes 21 of the 27 false sonar-only loops had no agreeing
    // neighbour, and 3 of the 14 true ones. Fusion's false loops are off by 2-3 deg
    // consistently: all 21 agreed with a neighbour, so with gravity lone loops are judged alone.
    bool hold_lone_loops_without_gravity = true;
    // Without gravity_aligned_keyframes, a verified match is checked from the other side:
    // keyframe t's points against q's submap (q-w..q, the keyframes so far), from the same
    // estimate. That match must pass verification too, and the two must agree to
    // cross_check_max_m / _deg, else the loop is rejected; the loop takes their midpoint. The
    // sonar-only false loops are off in roll by the target submap's bend (the odometry's roll
    // wobble, docs/benchmarks.md "Session 32"); q's submap is bent independently. Sonar PGO
    // (`--no-volume`), the fifteen runs of seeds 1-3, off -> on: 318 loops (17 false) -> 289
    // (4 false); ATE within 0.03 m on the caves and the cavern; the pier's loops mostly go (its
    // reverse matches do not converge), pier_s2 13 -> 3 loops, ATE 0.47 -> 1.96 m. With the
    // forward match standing alone where the reverse fails: 321 (8 false). Verification time
    // about doubles on the caves (700 m cave 19.5 -> 38.6 s, a background thread)
    // (docs/benchmarks.md, "Session 36").
    bool no_gravity_cross_check = true;
    double cross_check_max_m = 0.3;
    double cross_check_max_deg = 2.0;
    int min_points = 500;  // a keyframe with fewer points is not matched
    double effective_points =
        50.0;  // independent points the ICP evidence counts as (LoopInformation)

    [[nodiscard]] bool IsValid(std::string* why) const;
    // The query window in use: query_window_keyframes with gravity, else 0.
    int QueryWindow() const {
        return gravity_aligned_keyframes
                   ? std::max(0, std::min(query_window_keyframes, min_keyframe_gap - 1))
                   : 0;
    }
};

struct LoopCandidate {
    int query = 0;  // keyframe indices
    int target = 0;
    double distance_m = 0.0;  // between the estimates when proposed
    bool accepted = false;
    bool refined = false;  // the pose is the surface-consistent refinement's (refine_surfaces)
    std::string reason;    // "accepted" or why not
    Eigen::Isometry3d T_target_query = Eigen::Isometry3d::Identity();  // verified
    double inlier_ratio = 0.0;
    double overlap = 0.0;
    double constraint_ratio = 0.0;
    int iterations = 0;
    double verify_s = 0.0;  // steady-clock time of its verification (set by LoopCloser::Process)
    bool held = false;      // verified, waiting for a second loop to agree (Eq. C, header)
    // no_gravity_cross_check: the reverse match passed and the pose is the midpoint of both.
    bool cross_checked = false;
    bool pruned = false;  // accepted, then taken out of the pose graph (engine/loop_graph.hpp)
    // Information of the pose graph's loop error [e_p; e_q] (backend/pose_graph.hpp) from the
    // ICP Hessian: weak where the geometry could slide or roll (see LoopInformation).
    Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
};

// The verification's Hessian H (left perturbation dx = (rho, phi) of T = T_target_query in
// the target frame) as information of the pose graph's error e = [e_p; e_q]: to first order
// e_p = rho - [p]_x phi and e_q = R^T phi, so e = A dx with A = [[I, -[p]_x], [0, R^T]] and
//   Omega = A^-T (H / sigma^2) A^-1 min(1, effective_points / N)
// with sigma the point-to-plane RMS (at least 1 cm) and N the correspondences: neighbouring
// sonar points are far from independent, so the evidence is counted as effective_points
// independent ones (or N, when fewer). A small ridge keeps Omega positive definite.
Eigen::Matrix<double, 6, 6> LoopInformation(const Eigen::Matrix<double, 6, 6>& hessian,
                                            const Eigen::Isometry3d& T_target_query, double rms_m,
                                            int correspondences, double effective_points);

struct AcceptedLoop {
    int query = 0;
    int target = 0;
    Eigen::Isometry3d T_target_query = Eigen::Isometry3d::Identity();
};

// How far candidate `loop` is from what accepted loop `other` predicts for it (Eq. C), at the
// current keyframe estimates: the translation (m) and rotation (deg) of the difference.
struct LoopDisagreement {
    double translation_m = 0.0;
    double rotation_deg = 0.0;
};
LoopDisagreement Disagreement(const AcceptedLoop& loop, const AcceptedLoop& other,
                              const std::vector<Eigen::Isometry3d>& T_world_keyframe);

class LoopCloser {
  public:
    explicit LoopCloser(const LoopClosureConfig& config) : config_(config) {}

    // Proposes and verifies loops for keyframe `query` given all keyframes so far and their
    // current pose estimates (T_world_keyframe, one per keyframe). Returns every candidate
    // tried (accepted, held or rejected), then any held loop that an accepted one corroborated,
    // again, now accepted (its reason names the loop that agreed). Accepted and held loops are
    // remembered for the region rule.
    std::vector<LoopCandidate> Process(const std::vector<frontend::Keyframe>& keyframes,
                                       const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                                       const std::vector<double>& path_length_m, int query);

    // Verification alone (exposed for tests): registers keyframe q against t's submap.
    LoopCandidate Verify(const std::vector<frontend::Keyframe>& keyframes,
                         const std::vector<Eigen::Isometry3d>& T_world_keyframe, double travelled_m,
                         int query, int target) const;

    // no_gravity_cross_check for a verified candidate (LoopClosureConfig; Process calls it
    // without gravity; exposed for tests): the reverse match may reject the candidate or move
    // its pose to the midpoint of both matches.
    void CrossCheck(const std::vector<frontend::Keyframe>& keyframes,
                    const std::vector<Eigen::Isometry3d>& T_world_keyframe, double travelled_m,
                    LoopCandidate* candidate) const;

    // Remembers an accepted loop for the region rule and Eq. (C) (Process does it for its own).
    void Remember(const AcceptedLoop& loop) { accepted_.push_back(loop); }

    // Eq. (C) for an accepted candidate: empty when it agrees with a neighbouring accepted
    // loop or has none, else why it is rejected. `neighbours` (optional): how many it has.
    std::string Inconsistency(const LoopCandidate& candidate,
                              const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                              int* neighbours = nullptr) const;

    // Loops held so far and not (yet) corroborated.
    const std::vector<LoopCandidate>& held() const { return held_; }

  private:
    // The query's side of the match with a query window (QueryWindow() > 0): all the points
    // of its keyframes in q's frame; `viewpoints` (optional, may be null) gets the position, in
    // q's frame, of the keyframe that saw each.
    std::vector<Eigen::Vector3d> QuerySubmap(const std::vector<frontend::Keyframe>& keyframes,
                                             const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                                             int query,
                                             std::vector<Eigen::Vector3d>* viewpoints) const;
    // Whether (query, target) lies within `region` keyframes at both ends of an accepted (or
    // held) loop.
    bool InAcceptedRegion(int query, int target, int region) const;
    bool Densifies() const {
        return config_.gravity_aligned_keyframes && config_.dense_region_keyframes > 0 &&
               config_.dense_region_keyframes < config_.region_keyframes;
    }
    // The accepted loops within `window` keyframes of `loop` at both ends, by Eq. (C): how
    // many, whether one agrees to max_m and max_deg, and the nearest in translation.
    struct NeighbourAgreement {
        int neighbours = 0;
        bool agrees = false;
        LoopDisagreement nearest{std::numeric_limits<double>::infinity(), 0.0};
    };
    NeighbourAgreement AgreeWithNeighbours(
        const AcceptedLoop& loop, int window, double max_m, double max_deg,
        const std::vector<Eigen::Isometry3d>& T_world_keyframe) const;
    // Empty when the densifying `candidate` agrees with an accepted loop of its region to the
    // dense tolerances, else why not.
    std::string DenseDisagreement(const LoopCandidate& candidate,
                                  const std::vector<Eigen::Isometry3d>& T_world_keyframe) const;
    bool HoldsLoneLoops() const {
        return config_.hold_lone_loops_without_gravity && !config_.gravity_aligned_keyframes &&
               config_.consistency_keyframes > 0;
    }
    // Moves the held loops that `loop` corroborates (Eq. C) into `released`, accepted.
    void ReleaseCorroborated(const LoopCandidate& loop,
                             const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                             std::vector<LoopCandidate>* released);

    LoopClosureConfig config_;
    std::vector<AcceptedLoop> accepted_;
    std::vector<LoopCandidate> held_;
};

}  // namespace sonarmap::backend
