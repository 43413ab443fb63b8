#include "backend/loop_closure.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "backend/surfel_icp.hpp"
#include "frontend/preprocess.hpp"
#include "frontend/voxel_hash_map.hpp"

namespace sonarmap::backend {
namespace {

std::string Format(const char* what, double value, const char* op, double limit) {
    std::ostringstream text;
    text.precision(3);
    text << what << " " << value << " " << op << " " << limit;
    return text.str();
}

}  // namespace

Eigen::Matrix<double, 6, 6> LoopInformation(const Eigen::Matrix<double, 6, 6>& hessian,
                                            const Eigen::Isometry3d& T_target_query, double rms_m,
                                            int correspondences, double effective_points) {
    using Matrix6d = Eigen::Matrix<double, 6, 6>;
    const Eigen::Vector3d p = T_target_query.translation();
    Eigen::Matrix3d p_skew;
    p_skew << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    Matrix6d A = Matrix6d::Zero();
    A.topLeftCorner<3, 3>().setIdentity();
    A.topRightCorner<3, 3>() = -p_skew;
    A.bottomRightCorner<3, 3>() = T_target_query.rotation().transpose();
    const Matrix6d A_inverse = A.inverse();
    const double sigma = std::max(rms_m, 0.01);
    // Fewer correspondences than effective_points count as what they are.
    const double share = std::min(1.0, effective_points / std::max(1, correspondences));
    Matrix6d omega = A_inverse.transpose() * (hessian / (sigma * sigma)) * A_inverse * share;
    omega = 0.5 * (omega + omega.transpose());
    // Ridge: as if also known to 10 m and 30 deg.
    omega.diagonal().head<3>().array() += 1.0 / (10.0 * 10.0);
    omega.diagonal().tail<3>().array() += 1.0 / std::pow(30.0 * M_PI / 180.0, 2);
    return omega;
}

bool LoopClosureConfig::IsValid(std::string* why) const {
    std::string problem;
    if (!(search_radius_m > 0.0)) problem = "search_radius_m must be positive";
    if (min_keyframe_gap < 1) problem = "min_keyframe_gap must be at least 1";
    if (submap_window < 0) problem = "submap_window must not be negative";
    if (query_window_keyframes < 0 || query_window_keyframes >= min_keyframe_gap) {
        problem = "query_window_keyframes must be at least 0 and below min_keyframe_gap";
    }
    if (!(query_voxel_m >= 0.0 && std::isfinite(query_voxel_m))) {
        problem = "query_voxel_m must be finite and not negative";
    }
    if (voxel_sizes_m.empty()) problem = "voxel_sizes_m needs at least one size";
    if (!(surface_min_normal_cos >= -1.0 && surface_min_normal_cos <= 1.0)) {
        problem = "surface_min_normal_cos must be in [-1, 1]";
    }
    if (!(surface_max_incidence_deg > 0.0 && surface_max_incidence_deg <= 90.0)) {
        problem = "surface_max_incidence_deg must be in (0, 90]";
    }
    if (!(refine_max_deg >= 0.0 && std::isfinite(refine_max_deg)) ||
        !(refine_max_m >= 0.0 && std::isfinite(refine_max_m))) {
        problem = "refine_max_deg and refine_max_m must be finite and not negative";
    }
    if (!(degenerate_ratio >= 0.0 && degenerate_ratio < 1.0)) {
        problem = "degenerate_ratio must be in [0, 1)";
    }
    if (!(no_gravity_degenerate_ratio >= 0.0 && no_gravity_degenerate_ratio < 1.0)) {
        problem = "no_gravity_degenerate_ratio must be in [0, 1)";
    }
    if (!(cross_check_max_m > 0.0 && std::isfinite(cross_check_max_m)) ||
        !(cross_check_max_deg > 0.0 && std::isfinite(cross_check_max_deg))) {
        problem = "cross_check_max_m and cross_check_max_deg must be finite and positive";
    }
    if (!(no_gravity_final_voxel_m >= 0.0 && std::isfinite(no_gravity_final_voxel_m))) {
        problem = "no_gravity_final_voxel_m must be finite and not negative";
    }
    for (double v : voxel_sizes_m) {
        if (!(v > 0.0)) problem = "voxel_sizes_m must all be positive";
    }
    if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0)) {
        problem = "min_inlier_ratio must be in [0, 1]";
    }
    if (!(min_overlap >= 0.0 && min_overlap <= 1.0)) problem = "min_overlap must be in [0, 1]";
    if (consistency_keyframes < 0) problem = "consistency_keyframes must not be negative";
    if (!(max_inconsistency_m > 0.0) || !(max_inconsistency_deg > 0.0)) {
        problem = "max_inconsistency_m and max_inconsistency_deg must be positive";
    }
    if (!(gravity_weight >= 0.0 && std::isfinite(gravity_weight))) {
        problem = "gravity_weight must be finite and not negative";
    }
    if (!(min_time_gap_s >= 0.0 && std::isfinite(min_time_gap_s))) {
        problem = "min_time_gap_s must be finite and not negative";
    }
    if (max_candidates < 1) problem = "max_candidates must be at least 1";
    if (region_keyframes < 0) problem = "region_keyframes must not be negative";
    if (dense_region_keyframes < 0) problem = "dense_region_keyframes must not be negative";
    if (!(dense_max_inconsistency_m > 0.0) || !(dense_max_inconsistency_deg > 0.0)) {
        problem = "dense_max_inconsistency_m and dense_max_inconsistency_deg must be positive";
    }
    if (!(min_constraint_ratio >= 0.0 && min_constraint_ratio <= 1.0)) {
        problem = "min_constraint_ratio must be in [0, 1]";
    }
    if (max_iterations < 1) problem = "max_iterations must be at least 1";
    if (!(inlier_distance_m > 0.0) || !(overlap_distance_m > 0.0)) {
        problem = "inlier_distance_m and overlap_distance_m must be positive";
    }
    if (!(max_correction_m >= 0.0) || !(max_correction_ratio >= 0.0) ||
        !(max_correction_deg > 0.0)) {
        problem = "max_correction_m and max_correction_ratio must not be negative, " +
                  std::string("max_correction_deg must be positive");
    }
    // Six correspondences at least pin the six degrees of freedom of the match.
    if (min_points < 6) problem = "min_points must be at least 6";
    if (!(effective_points > 0.0 && std::isfinite(effective_points))) {
        problem = "effective_points must be positive";
    }
    if (why != nullptr) *why = problem;
    return problem.empty();
}

bool LoopCloser::InAcceptedRegion(int query, int target, int region) const {
    const auto near = [&](int q, int t) {
        return std::abs(q - query) <= region && std::abs(t - target) <= region;
    };
    for (const AcceptedLoop& loop : accepted_) {
        if (near(loop.query, loop.target)) return true;
    }
    for (const LoopCandidate& loop : held_) {
        if (near(loop.query, loop.target)) return true;
    }
    return false;
}

std::vector<Eigen::Vector3d> LoopCloser::QuerySubmap(
    const std::vector<frontend::Keyframe>& keyframes,
    const std::vector<Eigen::Isometry3d>& T_world_keyframe, int query,
    std::vector<Eigen::Vector3d>* viewpoints) const {
    // Keyframes within min_keyframe_gap of the query are never in a target's submap (Verify).
    const int k = config_.QueryWindow();
    const int n = static_cast<int>(keyframes.size());
    std::vector<Eigen::Vector3d> points;
    if (viewpoints != nullptr) viewpoints->clear();
    const Eigen::Isometry3d T_query_world = T_world_keyframe[query].inverse();
    for (int j = std::max(0, query - k); j <= std::min(n - 1, query + k); ++j) {
        const Eigen::Isometry3d T_query_j = T_query_world * T_world_keyframe[j];
        for (const Eigen::Vector3f& p : keyframes[j].points_sonar) {
            points.push_back(T_query_j * p.cast<double>());
        }
        if (viewpoints != nullptr) viewpoints->resize(points.size(), T_query_j.translation());
    }
    return points;
}

LoopCandidate LoopCloser::Verify(const std::vector<frontend::Keyframe>& keyframes,
                                 const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                                 double travelled_m, int query, int target) const {
    LoopCandidate candidate;
    candidate.query = query;
    candidate.target = target;
    const Eigen::Isometry3d& T_world_target = T_world_keyframe[target];
    const Eigen::Isometry3d T_target_query_initial =
        T_world_target.inverse() * T_world_keyframe[query];
    candidate.distance_m = T_target_query_initial.translation().norm();
    const auto& source_f = keyframes[query].points_sonar;
    if (static_cast<int>(source_f.size()) < config_.min_points) {
        candidate.reason = "query keyframe has too few points";
        return candidate;
    }
    std::vector<Eigen::Vector3d> source(source_f.size());
    for (size_t i = 0; i < source_f.size(); ++i) source[i] = source_f[i].cast<double>();
    // What the match aligns: the query window, or q's own points (not copied).
    // The query side: all its points and, for the refinement only (refine_surfaces), where each
    // was seen from (q's own: its origin); what the match aligns, one point per query_voxel_m
    // cell of the window (0: all).
    const bool viewpoints = config_.refine_surfaces;
    std::vector<Eigen::Vector3d> window, window_from;
    if (config_.QueryWindow() > 0) {
        window =
            QuerySubmap(keyframes, T_world_keyframe, query, viewpoints ? &window_from : nullptr);
    }
    std::vector<Eigen::Vector3d> thinned, thinned_from;
    if (!window.empty() && config_.query_voxel_m > 0.0) {
        for (const size_t i : frontend::VoxelDownsampleIndices(window, config_.query_voxel_m)) {
            thinned.push_back(window[i]);
            if (viewpoints) thinned_from.push_back(window_from[i]);
        }
    }
    const std::vector<Eigen::Vector3d>& whole = window.empty() ? source : window;
    const std::vector<Eigen::Vector3d>& aligned = thinned.empty() ? whole : thinned;
    if (viewpoints && window.empty()) window_from.assign(source.size(), Eigen::Vector3d::Zero());
    const std::vector<Eigen::Vector3d>& aligned_from = thinned.empty() ? window_from : thinned_from;

    // The submap: keyframes t-w .. t+w in t's frame, excluding any too close to the query
    // in time (the query's own neighbourhood must not vouch for itself).
    std::vector<Eigen::Vector3d> submap, submap_from;
    const int n = static_cast<int>(keyframes.size());
    for (int k = std::max(0, target - config_.submap_window);
         k <= std::min(n - 1, target + config_.submap_window); ++k) {
        if (std::abs(k - query) < config_.min_keyframe_gap) continue;
        const Eigen::Isometry3d T_target_k = T_world_target.inverse() * T_world_keyframe[k];
        for (const Eigen::Vector3f& p : keyframes[k].points_sonar) {
            submap.push_back(T_target_k * p.cast<double>());
        }
        if (viewpoints) submap_from.resize(submap.size(), T_target_k.translation());
    }
    if (static_cast<int>(submap.size()) < config_.min_points) {
        candidate.reason = "target submap has too few points";
        return candidate;
    }

    // Coarse to fine, point-to-plane against surfels of the submap, from the initial guess.
    // `gated` (align): surface-consistent pairs only (surfel_icp.hpp, SurfaceGate), each aligned
    // point given its normal and incidence by the query side's own surfels at the stage's size.
    GravityConstraint gravity;
    if (config_.gravity_aligned_keyframes) {
        gravity.up_target = T_world_target.linear().transpose().col(2);
        gravity.up_source = T_world_keyframe[query].linear().transpose().col(2);
        gravity.weight = config_.gravity_weight;
    }
    std::vector<double> stages = config_.voxel_sizes_m;
    if (!config_.gravity_aligned_keyframes && config_.no_gravity_final_voxel_m > 0.0) {
        stages.push_back(config_.no_gravity_final_voxel_m);
    }
    // The degeneracy threshold of every stage (LoopClosureConfig::degenerate_ratio).
    const double degenerate = config_.gravity_aligned_keyframes
                                  ? config_.degenerate_ratio
                                  : config_.no_gravity_degenerate_ratio;
    // One stage: `iterations` steps at stages[stage] from T_start.
    const auto align = [&](bool gated, const Eigen::Isometry3d& T_start, size_t stage,
                           int iterations) {
        const double voxel_m = stages[stage];
        SurfaceGate surfaces;
        std::vector<Eigen::Vector3d> aligned_normals;
        std::vector<double> aligned_view_cos;
        if (gated) {
            const SurfelMap own(whole, window_from, voxel_m);
            aligned_normals.assign(aligned.size(), Eigen::Vector3d::Zero());
            aligned_view_cos.assign(aligned.size(), 0.0);
            for (size_t i = 0; i < aligned.size(); ++i) {
                Eigen::Vector3d& normal = aligned_normals[i];
                if (!own.SurfaceAt(aligned[i], &normal)) continue;
                aligned_view_cos[i] = normal.dot((aligned_from[i] - aligned[i]).normalized());
            }
            surfaces.source_normals = &aligned_normals;
            surfaces.source_view_cos = &aligned_view_cos;
            surfaces.min_normal_cos = config_.surface_min_normal_cos;
            surfaces.min_view_cos = std::cos(config_.surface_max_incidence_deg * M_PI / 180.0);
        }
        const SurfelMap map =
            gated ? SurfelMap(submap, submap_from, voxel_m) : SurfelMap(submap, voxel_m);
        return AlignPointToPlane(aligned, map, T_start, voxel_m, iterations, gravity, surfaces,
                                 degenerate);
    };
    SurfelIcpResult result;
    result.T = T_target_query_initial;
    for (size_t stage = 0; stage < stages.size(); ++stage) {
        // The no-gravity stage refines a converged match only: one the configured stages did
        // not settle is rejected as it was without it, at no extra cost.
        if (stage == config_.voxel_sizes_m.size() && !result.converged) break;
        result = align(false, result.T, stage, config_.max_iterations);
        candidate.iterations += result.iterations;
    }
    const Eigen::Isometry3d T = result.T;
    candidate.constraint_ratio = result.constraint_ratio;
    candidate.information = LoopInformation(result.hessian, T, result.rms_m, result.correspondences,
                                            config_.effective_points);
    candidate.T_target_query = T;

    // Fitness: a map whose 27-voxel search reaches at least overlap_distance_m.
    frontend::VoxelHashMap fine(config_.overlap_distance_m, std::numeric_limits<double>::infinity(),
                                20);
    fine.AddPoints(submap);
    int inliers = 0, overlapping = 0;
    for (const Eigen::Vector3d& p : source) {
        Eigen::Vector3d q;
        double d = 0.0;
        if (!fine.ClosestNeighbour(T * p, &q, &d)) continue;
        inliers += d <= config_.inlier_distance_m;
        overlapping += d <= config_.overlap_distance_m;
    }
    candidate.inlier_ratio = static_cast<double>(inliers) / source.size();
    candidate.overlap = static_cast<double>(overlapping) / source.size();

    const Eigen::Isometry3d correction = T_target_query_initial.inverse() * T;
    const double correction_m = correction.translation().norm();
    const double correction_deg = Eigen::AngleAxisd(correction.linear()).angle() * 180.0 / M_PI;
    const double allowed_m = config_.max_correction_m + config_.max_correction_ratio * travelled_m;
    if (!result.converged) {
        candidate.reason = "ICP did not converge";
    } else if (result.constraint_ratio < config_.min_constraint_ratio) {
        candidate.reason =
            Format("constraint ratio", result.constraint_ratio, "<", config_.min_constraint_ratio) +
            " (the geometry could slide)";
    } else if (candidate.overlap < config_.min_overlap) {
        candidate.reason = Format("overlap", candidate.overlap, "<", config_.min_overlap);
    } else if (candidate.inlier_ratio < config_.min_inlier_ratio) {
        candidate.reason =
            Format("inlier ratio", candidate.inlier_ratio, "<", config_.min_inlier_ratio);
    } else if (correction_m > allowed_m) {
        candidate.reason = Format("correction (m)", correction_m, ">", allowed_m);
    } else if (correction_deg > config_.max_correction_deg) {
        candidate.reason =
            Format("correction (deg)", correction_deg, ">", config_.max_correction_deg);
    } else {
        candidate.accepted = true;
        candidate.reason = "accepted";
    }
    if (candidate.accepted && config_.refine_surfaces) {
        // The accepted match decides; surface-consistent pairs, from where it ended, give the
        // loop its pose and information when they settle near it.
        SurfelIcpResult refined;
        refined.T = T;
        for (size_t stage = 0; stage < stages.size(); ++stage) {
            if (stage == config_.voxel_sizes_m.size() && !refined.converged) break;  // as above
            refined = align(true, refined.T, stage, config_.max_iterations);
            candidate.iterations += refined.iterations;
        }
        const Eigen::Isometry3d step = T.inverse() * refined.T;
        const double step_m = step.translation().norm();
        const double step_deg = Eigen::AngleAxisd(step.linear()).angle() * 180.0 / M_PI;
        std::string unused;  // why the refinement is not taken
        if (!refined.converged) {
            unused = "it did not converge";
        } else if (refined.constraint_ratio < config_.min_constraint_ratio) {
            unused = Format("constraint ratio", refined.constraint_ratio, "<",
                            config_.min_constraint_ratio);
        } else if (step_deg > config_.refine_max_deg) {
            unused = Format("step (deg)", step_deg, ">", config_.refine_max_deg);
        } else if (step_m > config_.refine_max_m) {
            unused = Format("step (m)", step_m, ">", config_.refine_max_m);
        }
        if (unused.empty()) {
            candidate.T_target_query = refined.T;
            candidate.information =
                LoopInformation(refined.hessian, refined.T, refined.rms_m, refined.correspondences,
                                config_.effective_points);
            candidate.refined = true;
            candidate.reason = "accepted (surface-consistent pose)";
        } else {
            candidate.reason = "accepted (surface-consistent refinement not used: " + unused + ")";
        }
    }
    return candidate;
}

LoopDisagreement Disagreement(const AcceptedLoop& loop, const AcceptedLoop& other,
                              const std::vector<Eigen::Isometry3d>& T_world_keyframe) {
    // Eq. (C).
    const Eigen::Isometry3d T_t_t2 =
        T_world_keyframe[loop.target].inverse() * T_world_keyframe[other.target];
    const Eigen::Isometry3d T_q2_q =
        T_world_keyframe[other.query].inverse() * T_world_keyframe[loop.query];
    const Eigen::Isometry3d difference =
        loop.T_target_query.inverse() * (T_t_t2 * other.T_target_query * T_q2_q);
    LoopDisagreement d;
    d.translation_m = difference.translation().norm();
    d.rotation_deg = Eigen::AngleAxisd(difference.linear()).angle() * 180.0 / M_PI;
    return d;
}

LoopCloser::NeighbourAgreement LoopCloser::AgreeWithNeighbours(
    const AcceptedLoop& loop, int window, double max_m, double max_deg,
    const std::vector<Eigen::Isometry3d>& T_world_keyframe) const {
    NeighbourAgreement result;
    for (const AcceptedLoop& other : accepted_) {
        if (std::abs(other.query - loop.query) > window ||
            std::abs(other.target - loop.target) > window) {
            continue;
        }
        ++result.neighbours;
        const LoopDisagreement d = Disagreement(loop, other, T_world_keyframe);
        result.agrees |= d.translation_m <= max_m && d.rotation_deg <= max_deg;
        if (d.translation_m < result.nearest.translation_m) result.nearest = d;
    }
    return result;
}

std::string LoopCloser::Inconsistency(const LoopCandidate& candidate,
                                      const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                                      int* neighbours_out) const {
    if (neighbours_out != nullptr) *neighbours_out = 0;
    if (config_.consistency_keyframes <= 0) return "";
    const NeighbourAgreement check =
        AgreeWithNeighbours({candidate.query, candidate.target, candidate.T_target_query},
                            config_.consistency_keyframes, config_.max_inconsistency_m,
                            config_.max_inconsistency_deg, T_world_keyframe);
    if (neighbours_out != nullptr) *neighbours_out = check.neighbours;
    if (check.neighbours == 0 || check.agrees) return "";
    std::ostringstream text;
    text.precision(3);
    text << "inconsistent with " << check.neighbours << " neighbouring loop(s): nearest off by "
         << check.nearest.translation_m << " m, " << check.nearest.rotation_deg << " deg";
    return text.str();
}

std::string LoopCloser::DenseDisagreement(
    const LoopCandidate& candidate, const std::vector<Eigen::Isometry3d>& T_world_keyframe) const {
    const NeighbourAgreement check = AgreeWithNeighbours(
        {candidate.query, candidate.target, candidate.T_target_query}, config_.region_keyframes,
        config_.dense_max_inconsistency_m, config_.dense_max_inconsistency_deg, T_world_keyframe);
    if (check.agrees) return "";
    std::ostringstream text;
    text.precision(3);
    text << "a second loop of its region must agree to " << config_.dense_max_inconsistency_m
         << " m, " << config_.dense_max_inconsistency_deg << " deg: nearest off by "
         << check.nearest.translation_m << " m, " << check.nearest.rotation_deg << " deg";
    return text.str();
}

std::vector<LoopCandidate> LoopCloser::Process(
    const std::vector<frontend::Keyframe>& keyframes,
    const std::vector<Eigen::Isometry3d>& T_world_keyframe,
    const std::vector<double>& path_length_m, int query) {
    std::vector<std::pair<double, int>> nearby;
    const Eigen::Vector3d p_query = T_world_keyframe[query].translation();
    for (int t = 0; t + config_.min_keyframe_gap <= query; ++t) {
        if (keyframes[query].stamp_s - keyframes[t].stamp_s < config_.min_time_gap_s) continue;
        const double d = (T_world_keyframe[t].translation() - p_query).norm();
        if (d <= config_.search_radius_m) nearby.emplace_back(d, t);
    }
    std::sort(nearby.begin(), nearby.end());
    std::vector<LoopCandidate> tried;
    for (const auto& [distance, target] : nearby) {
        if (static_cast<int>(tried.size()) >= config_.max_candidates) break;
        const bool densifying =
            Densifies() && !InAcceptedRegion(query, target, config_.dense_region_keyframes);
        if (!densifying && InAcceptedRegion(query, target, config_.region_keyframes)) {
            break;  // this region is closed already
        }
        const bool dense = densifying && InAcceptedRegion(query, target, config_.region_keyframes);
        const auto verify_start = std::chrono::steady_clock::now();
        LoopCandidate candidate =
            Verify(keyframes, T_world_keyframe, path_length_m[query] - path_length_m[target], query,
                   target);
        if (candidate.accepted && config_.no_gravity_cross_check &&
            !config_.gravity_aligned_keyframes) {
            CrossCheck(keyframes, T_world_keyframe, path_length_m[query] - path_length_m[target],
                       &candidate);
        }
        std::vector<LoopCandidate> released;
        if (candidate.accepted && dense) {
            const std::string why = DenseDisagreement(candidate, T_world_keyframe);
            if (!why.empty()) {
                candidate.accepted = false;
                candidate.reason = why;
            }
        }
        if (candidate.accepted) {
            int neighbours = 0;
            const std::string why = Inconsistency(candidate, T_world_keyframe, &neighbours);
            if (!why.empty()) {
                candidate.accepted = false;
                candidate.reason = why;
            } else if (HoldsLoneLoops()) {
                ReleaseCorroborated(candidate, T_world_keyframe, &released);
                if (neighbours == 0 && released.empty()) {
                    candidate.accepted = false;
                    candidate.held = true;
                    candidate.reason = "held: no second loop of this revisit agrees yet";
                }
            }
        }
        candidate.verify_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - verify_start).count();
        tried.push_back(candidate);
        if (candidate.held) {
            held_.push_back(candidate);
            break;
        }
        if (candidate.accepted) {
            Remember({query, target, candidate.T_target_query});
            for (LoopCandidate& loop : released) {
                Remember({loop.query, loop.target, loop.T_target_query});
                tried.push_back(std::move(loop));
            }
            break;
        }
    }
    return tried;
}

void LoopCloser::CrossCheck(const std::vector<frontend::Keyframe>& keyframes,
                            const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                            double travelled_m, LoopCandidate* candidate) const {
    const LoopCandidate reverse =
        Verify(keyframes, T_world_keyframe, travelled_m, candidate->target, candidate->query);
    candidate->iterations += reverse.iterations;
    if (!reverse.accepted) {
        candidate->accepted = false;
        candidate->reason = "reverse match failed: " + reverse.reason;
        return;
    }
    // Both as T_t_q.
    const Eigen::Isometry3d& forward = candidate->T_target_query;
    const Eigen::Isometry3d backward = reverse.T_target_query.inverse();
    const Eigen::Isometry3d difference = forward.inverse() * backward;
    const double off_m = difference.translation().norm();
    const double off_deg = Eigen::AngleAxisd(difference.linear()).angle() * 180.0 / M_PI;
    if (off_m > config_.cross_check_max_m || off_deg > config_.cross_check_max_deg) {
        std::ostringstream text;
        text.precision(3);
        text << "reverse match disagrees by " << off_m << " m, " << off_deg << " deg";
        candidate->accepted = false;
        candidate->reason = text.str();
        return;
    }
    Eigen::Isometry3d midpoint = Eigen::Isometry3d::Identity();
    midpoint.linear() = Eigen::Quaterniond(forward.linear())
                            .slerp(0.5, Eigen::Quaterniond(backward.linear()))
                            .normalized()
                            .toRotationMatrix();
    midpoint.translation() = 0.5 * (forward.translation() + backward.translation());
    candidate->T_target_query = midpoint;
    candidate->cross_checked = true;
    candidate->reason = "accepted (cross-checked)";
}

void LoopCloser::ReleaseCorroborated(const LoopCandidate& loop,
                                     const std::vector<Eigen::Isometry3d>& T_world_keyframe,
                                     std::vector<LoopCandidate>* released) {
    const AcceptedLoop candidate{loop.query, loop.target, loop.T_target_query};
    for (auto it = held_.begin(); it != held_.end();) {
        const AcceptedLoop other{it->query, it->target, it->T_target_query};
        const bool neighbour =
            std::abs(other.query - loop.query) <= config_.consistency_keyframes &&
            std::abs(other.target - loop.target) <= config_.consistency_keyframes;
        const LoopDisagreement d =
            neighbour ? Disagreement(candidate, other, T_world_keyframe) : LoopDisagreement{};
        if (neighbour && d.translation_m <= config_.max_inconsistency_m &&
            d.rotation_deg <= config_.max_inconsistency_deg) {
            LoopCandidate accepted = *it;
            accepted.accepted = true;
            accepted.held = false;
            accepted.verify_s = 0.0;  // counted when it was held
            accepted.reason = "accepted: corroborated by loop " + std::to_string(loop.query) +
                              " -> " + std::to_string(loop.target);
            released->push_back(std::move(accepted));
            it = held_.erase(it);
        } else {
            ++it;
        }
    }
}

}  // namespace sonarmap::backend
