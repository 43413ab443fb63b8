#include "engine/pipeline.hpp"

#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>

#include "engine/graph_worker.hpp"
#include "engine/scan_checks.hpp"
#include "engine/sensor_aiding.hpp"
#include "frontend/odometry.hpp"

namespace sonarmap::engine {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

// "scan 12 (t = 3.400000 s)": how errors name a scan.
std::string ScanName(size_t index, double stamp_s) {
    char text[80];
    std::snprintf(text, sizeof(text), "scan %zu (t = %.6f s)", index, stamp_s);
    return text;
}

// `status` with its message prefixed by the scan's name.
Status Named(const std::string& name, const Status& status) {
    return Status(status.code(), name + ": " + status.message());
}

// The sonar's first pose (docs/odometry.md): attitude from the VIO when known, else level and
// upright (x forward, z down: R = diag(1, -1, -1)); z from depth when used, else 0.
Eigen::Isometry3d FirstPose(const SensorAiding& aiding, double stamp_s, bool use_depth) {
    Eigen::Isometry3d T_world_sonar = Eigen::Isometry3d::Identity();
    T_world_sonar.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    if (const auto T_odom_sonar = aiding.OdomSonarAt(stamp_s)) {
        T_world_sonar.linear() = T_odom_sonar->linear();
    }
    if (use_depth) {
        if (const auto z0 = aiding.DepthZAt(stamp_s)) T_world_sonar.translation().z() = *z0;
    }
    return T_world_sonar;
}

// Whether two poses differ by more than `tolerance_m` or `tolerance_rad`.
bool Moved(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tolerance_m,
           double tolerance_rad) {
    const Eigen::Isometry3d delta = a.inverse() * b;
    return delta.translation().norm() > tolerance_m ||
           Eigen::AngleAxisd(delta.rotation()).angle() > tolerance_rad;
}

}  // namespace

struct Pipeline::Impl {
    Impl(const PipelineConfig& c, LoopGraph g)
        : config(c),
          odometry_config(c.EffectiveOdometry()),
          aiding(odometry_config.prior, c.T_sonar_camera, c.z_surface_m),
          graph(std::move(g)) {}

    void Log(LogLevel level, const std::string& message) const {
        if (log) log(level, message);
    }

    // The keyframes the graph is fed: the odometry's, or with background_graph the worker's
    // copies (read only while it is idle).
    const std::vector<frontend::Keyframe>& GraphKeyframes() const {
        return worker ? worker->keyframes() : odometry->keyframes();
    }

    // C_k T_odo(t) with C_k the correction of the graph's last keyframe (engine/loop_graph.hpp).
    // Reads the graph: with background_graph, only once the worker is idle (WaitGraph first).
    Eigen::Isometry3d Corrected(const Eigen::Isometry3d& T_world_sonar_odometry) const {
        const std::vector<frontend::Keyframe>& keyframes = GraphKeyframes();
        if (keyframes.empty() || graph.KeyframeCount() != keyframes.size()) {
            return T_world_sonar_odometry;
        }
        return graph.T_world_keyframe().back() * keyframes.back().T_world_sonar.inverse() *
               T_world_sonar_odometry;
    }

    void CountOdometry(const frontend::OdometryStep& step) {
        OdometryRunSummary& o = summary.odometry;
        ++o.scans;
        o.registered += step.registered ? 1 : 0;
        o.skipped += step.skipped ? 1 : 0;
        o.fallbacks += step.fallback ? 1 : 0;
        o.gyro_scans += step.used_gyro ? 1 : 0;
        o.levelings += step.releveled ? 1 : 0;
        if (step.registered) iterations += static_cast<size_t>(step.iterations);
        summary.preprocess_s += step.preprocess_s;
        points += step.points;
        o.keyframes = odometry->keyframes().size();
        o.mean_iterations = o.registered > 0 ? static_cast<double>(iterations) / o.registered : 0.0;
        o.mean_points = points / o.scans;
        o.final_threshold_m = odometry->ThresholdM();
        o.final_vio_scale = odometry->VioScale();
        o.scans_per_s = o.odometry_s > 0.0 ? o.scans / o.odometry_s : 0.0;
    }

    // The newest keyframe into the graph (loops searched and verified for it).
    Result<KeyframeUpdate> JoinGraph(const std::string& name,
                                     const std::optional<double>& z_world_m) {
        Result<KeyframeUpdate> update = graph.AddKeyframe(odometry->keyframes(), z_world_m);
        return Joined(name, std::move(update), CountsOf(graph));
    }

    // What a graph update did, logged (on the caller's thread) and counted; `counts` are the
    // graph's right after it.
    Result<KeyframeUpdate> Joined(const std::string& name, Result<KeyframeUpdate> update,
                                  const GraphCounts& counts) {
        if (!update.ok()) return Named(name, update.status());
        for (const backend::LoopCandidate& c : update->candidates) {
            if (!c.accepted) continue;
            Log(LogLevel::kInfo, "loop accepted: keyframe " + std::to_string(c.query) + " -> " +
                                     std::to_string(c.target) + " at " + name);
        }
        Count(counts, &summary);
        return update;
    }

    static void Count(const GraphCounts& counts, PipelineSummary* out) {
        out->loop_candidates = counts.loop_candidates;
        out->loops_accepted = counts.loops_accepted;
        out->loops_pruned = counts.loops_pruned;
        out->optimizations = counts.optimizations;
        out->vio_yaw_rate_bias_rad_s = counts.vio_yaw_rate_bias_rad_s;
        out->odometry_span_sigma_rad = counts.odometry_span_sigma_rad;
        out->search_verify_s = counts.search_verify_s;
        out->verify_s = counts.verify_s;
        out->optimize_s = counts.optimize_s;
    }

    // PipelineConfig::background_graph: waits until the worker has finished every queued
    // update, so that the graph can be read; const for the read-only queries. The finished
    // updates are handled by TakeFinished().
    void WaitGraph() const {
        if (worker) worker->WaitIdle();
    }

    // PipelineConfig::background_graph: each finished graph update counted and logged, then
    // the held scans of its submap (and of earlier ones) fused at its keyframe's correction,
    // as they would have been without background_graph.
    // A held scan whose keyframe's update was taken before it came (a quick update, or none
    // before the first keyframe) goes in at once. An error leaves the updates and scans not
    // yet handled for the next call.
    Status TakeFinished() {
        for (GraphWorker::Done& done : worker->TakeDone()) finished.push_back(std::move(done));
        for (;;) {
            while (!held.empty() && held.front().step.keyframe_index <= taken_keyframe) {
                HeldScan h = std::move(held.front());
                held.pop_front();
                h.step.T_world_sonar = reported_correction * h.step.T_world_sonar_odometry;
                SONARMAP_RETURN_IF_ERROR(Integrate(h.scan, h.name, &h.step));
            }
            if (finished.empty()) return Status::Ok();
            GraphWorker::Done done = std::move(finished.front());
            finished.pop_front();
            const Result<KeyframeUpdate> update =
                Joined(done.name, std::move(done.update), done.counts);
            if (!update.ok()) return update.status();
            reported_correction = done.correction;
            taken_keyframe = done.keyframe;
        }
    }

    // background_graph: every queued update finished and taken (Finish, UpdateVolume).
    Status Flush() {
        WaitGraph();
        SONARMAP_RETURN_IF_ERROR(TakeFinished());
        summary.graph_wait_s = worker->wait_s();
        assert(held.empty() && "every held scan's keyframe was submitted, so taken");
        return Status::Ok();
    }

    // PipelineConfig::volume_scan_stride: the keyframe that opens a submap and every stride-th
    // scan after it (before the first keyframe, every scan).
    bool FusesScan(size_t scan_index, int keyframe_index) const {
        if (config.volume_scan_stride <= 1 || keyframe_index < 0) return true;
        const size_t first = static_cast<size_t>(
            odometry->keyframes()[static_cast<size_t>(keyframe_index)].scan_index);
        return (scan_index - first) % static_cast<size_t>(config.volume_scan_stride) == 0;
    }

    // The scan into the volume at step->T_world_sonar, submap step->keyframe_index.
    Status Integrate(const Scan& scan, const std::string& name, PipelineStep* step) {
        if (!volume) return Status::Ok();
        if (scan.range.empty()) {
            if (!warned_points_only) {
                warned_points_only = true;
                Log(LogLevel::kWarning, name +
                                            " has points but no range image: the odometry uses "
                                            "it, the volume does not (nor later such scans)");
            }
            return Status::Ok();
        }
        if (!FusesScan(step->scan_index, step->keyframe_index)) {
            ++summary.strided_out_scans;
            return Status::Ok();
        }
        const Clock::time_point start = Clock::now();
        if (config.defer_volume) {  // fused at Finish() (PipelineConfig::defer_volume)
            const Status stored = volume->Store(scan, step->T_world_sonar, step->keyframe_index);
            summary.integrate_s += Since(start);
            if (!stored.ok()) return Named(name, stored);
            unfused_scans = true;
            return Status::Ok();
        }
        const Result<volume::ScanStats> stats =
            volume->Integrate(scan, step->T_world_sonar, step->keyframe_index);
        summary.integrate_s += Since(start);
        if (!stats.ok()) return Named(name, stats.status());
        step->integrated = true;
        step->suppressed_multipath = stats->suppressed_multipath;
        ++summary.integrated_scans;
        summary.suppressed_multipath += static_cast<size_t>(stats->suppressed_multipath);
        return Status::Ok();
    }

    // A scan waiting for its submap's graph update (background_graph).
    struct HeldScan {
        Scan scan;
        std::string name;
        PipelineStep step;
    };

    PipelineConfig config;
    bool unfused_scans = false;  // stored by defer_volume, not fused yet
    frontend::OdometryConfig odometry_config;
    SensorAiding aiding;
    LoopGraph graph;
    std::optional<frontend::Odometry> odometry;  // made at the first scan (its first pose)
    std::optional<volume::SonarVolume> volume;
    Trajectory T_world_sonar_odometry;
    std::optional<double> previous_stamp_s;
    PipelineSummary summary;
    size_t iterations = 0;
    double points = 0.0;
    bool warned_points_only = false;
    LogCallback log;
    // background_graph: the scans waiting for their submap's update, the last update taken
    // (its keyframe, -1 before any, and its correction), and the worker (declared after the
    // graph it updates, so that it is joined before the graph goes).
    std::deque<HeldScan> held;
    std::deque<GraphWorker::Done> finished;  // taken from the worker, not yet handled
    int taken_keyframe = -1;
    Eigen::Isometry3d reported_correction = Eigen::Isometry3d::Identity();
    std::unique_ptr<GraphWorker> worker;
};

Result<Pipeline> Pipeline::Create(const PipelineConfig& config) {
    std::string why;
    if (!config.IsValid(&why)) return InvalidArgument("pipeline config: " + why);
    Result<LoopGraph> graph = LoopGraph::Create(config.EffectiveGraph());
    if (!graph.ok()) return graph.status();
    auto impl = std::make_unique<Impl>(config, std::move(graph).value());
    if (config.background_graph) {
        impl->worker = std::make_unique<GraphWorker>(
            &impl->graph, static_cast<size_t>(config.background_graph_queue));
    }
    if (config.volume) {
        Result<volume::SonarVolume> volume =
            volume::SonarVolume::Create(config.EffectiveVolume(), config.sensor);
        if (!volume.ok()) return volume.status();
        impl->volume.emplace(std::move(volume).value());
    }
    return Pipeline(std::move(impl));
}

Pipeline::Pipeline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Pipeline::Pipeline(Pipeline&&) noexcept = default;
Pipeline& Pipeline::operator=(Pipeline&&) noexcept = default;
Pipeline::~Pipeline() = default;

void Pipeline::SetLogCallback(LogCallback callback) { impl_->log = std::move(callback); }

Status Pipeline::PushPrior(double stamp_s, const Eigen::Isometry3d& T_odom_camera) {
    if (impl_->summary.finished) return InvalidArgument("prior pose pushed after Finish()");
    return impl_->aiding.PushPrior(stamp_s, T_odom_camera);
}

Status Pipeline::PushDepth(double stamp_s, double depth_m) {
    if (impl_->summary.finished) return InvalidArgument("depth sample pushed after Finish()");
    return impl_->aiding.PushDepth(stamp_s, depth_m);
}

Status Pipeline::PushGyro(double stamp_s, const Eigen::Vector3d& rate_rad_s) {
    if (impl_->summary.finished) return InvalidArgument("gyro sample pushed after Finish()");
    return impl_->aiding.PushGyro(stamp_s, rate_rad_s);
}

Result<PipelineStep> Pipeline::PushScan(Scan scan) {
    Impl& s = *impl_;
    const size_t index = s.T_world_sonar_odometry.size();
    const std::string name = ScanName(index, scan.stamp_s);
    if (s.summary.finished) return InvalidArgument(name + ": pushed after Finish()");
    SONARMAP_RETURN_IF_ERROR(ValidateScan(scan, s.config.sensor, name));
    if (s.previous_stamp_s && !(scan.stamp_s > *s.previous_stamp_s)) {
        char previous[48];
        std::snprintf(previous, sizeof(previous), "%.6f s", *s.previous_stamp_s);
        return InvalidArgument(name + ": the stamp is not after the previous scan's (" + previous +
                               ")");
    }
    scan.index = static_cast<int>(index);
    const bool use_vio = s.odometry_config.prior.kind == frontend::PriorKind::kVio;
    const bool use_depth = s.config.depth;
    if (!s.odometry) {
        s.odometry.emplace(s.odometry_config, s.config.sensor,
                           FirstPose(s.aiding, scan.stamp_s, use_depth));
    }

    // 1. Odometry.
    const frontend::ScanAiding aiding =
        s.aiding.ForScan(scan.stamp_s, s.previous_stamp_s, use_vio, use_depth);
    const Clock::time_point odometry_start = Clock::now();
    const Result<frontend::OdometryStep> odometry = s.odometry->Register(scan, aiding);
    s.summary.odometry.odometry_s += Since(odometry_start);
    if (!odometry.ok()) return Named(name, odometry.status());
    SONARMAP_RETURN_IF_ERROR(
        s.T_world_sonar_odometry.Append(scan.stamp_s, odometry->T_world_sonar));
    s.previous_stamp_s = scan.stamp_s;
    s.aiding.Forget(scan.stamp_s);
    s.CountOdometry(*odometry);

    PipelineStep step;
    step.scan_index = index;
    step.T_world_sonar_odometry = odometry->T_world_sonar;
    step.registered = odometry->registered;
    step.skipped = odometry->skipped;
    step.fallback = odometry->fallback;
    step.keyframe = odometry->keyframe;
    step.keyframe_index = static_cast<int>(s.odometry->keyframes().size()) - 1;

    // 2. A keyframe joins the graph: loops for it, an optimisation per accepted loop. In the
    // background (PipelineConfig::background_graph) the scans wait for their submap's update.
    const std::optional<double> z_world_m = use_depth ? aiding.z_world_depth_m : std::nullopt;
    if (s.worker) {
        if (odometry->keyframe) s.worker->Submit(s.odometry->keyframes().back(), z_world_m, name);
        s.held.push_back({std::move(scan), name, step});
        SONARMAP_RETURN_IF_ERROR(s.TakeFinished());
        s.summary.graph_wait_s = s.worker->wait_s();
        step.T_world_sonar = s.reported_correction * odometry->T_world_sonar;
        return step;
    }
    if (odometry->keyframe) {
        const Result<KeyframeUpdate> update = s.JoinGraph(name, z_world_m);
        if (!update.ok()) return update.status();
        step.loop_candidates = static_cast<int>(update->candidates.size());
        step.loops_accepted = update->accepted;
        if (update->accepted > 0 && s.config.update_volume_on_loop) {
            SONARMAP_RETURN_IF_ERROR(UpdateVolume());
        }
    }
    step.T_world_sonar = s.Corrected(odometry->T_world_sonar);

    // 3. The volume, into the submap of the scan's keyframe.
    SONARMAP_RETURN_IF_ERROR(s.Integrate(scan, name, &step));
    return step;
}

Status Pipeline::UpdateVolume() {
    Impl& s = *impl_;
    if (s.worker) SONARMAP_RETURN_IF_ERROR(s.Flush());
    if (!s.volume) return Status::Ok();
    const std::vector<Eigen::Isometry3d>& T_world_keyframe = s.graph.T_world_keyframe();
    // A submap moved by less than a tenth of a voxel (or 0.05 deg, 1.3 cm at 15 m) cannot
    // double a wall; re-fusing the whole dive for it would cost a second integration.
    const double tolerance_m = 0.1 * s.volume->config().voxel_size_m;
    const double tolerance_rad = 0.05 * M_PI / 180.0;
    bool moved = false;
    for (const int id : s.volume->SubmapIds()) {
        if (id < 0 || static_cast<size_t>(id) >= T_world_keyframe.size()) {
            return Status(ErrorCode::kInternal,
                          "volume submap " + std::to_string(id) + " has no keyframe");
        }
        const Result<Eigen::Isometry3d> anchor = s.volume->SubmapPose(id);
        if (!anchor.ok()) return anchor.status();
        if (!Moved(*anchor, T_world_keyframe[id], tolerance_m, tolerance_rad)) continue;
        SONARMAP_RETURN_IF_ERROR(s.volume->MoveSubmap(id, T_world_keyframe[id]));
        moved = true;
    }
    if (!moved && !s.unfused_scans) return Status::Ok();
    const Clock::time_point start = Clock::now();
    SONARMAP_RETURN_IF_ERROR(s.volume->Rebuild());
    s.summary.integrate_s += Since(start);
    ++s.summary.volume_rebuilds;
    s.unfused_scans = false;
    // The map as it now stands: every stored scan fused once.
    const volume::VolumeStats stats = s.volume->Stats();
    s.summary.integrated_scans = stats.scans;
    s.summary.suppressed_multipath = stats.suppressed_multipath;
    s.Log(LogLevel::kInfo, "volume re-fused at the optimised keyframes");
    return Status::Ok();
}

Status Pipeline::Finish() {
    Impl& s = *impl_;
    if (s.summary.finished) return InvalidArgument("Finish() was already called");
    if (s.T_world_sonar_odometry.empty()) return InvalidArgument("no scans: nothing to finish");
    if (s.worker) SONARMAP_RETURN_IF_ERROR(s.Flush());
    Result<KeyframeUpdate> searched = s.graph.SearchDeferred(s.GraphKeyframes());
    const Result<KeyframeUpdate> deferred =
        s.Joined("the end", std::move(searched), CountsOf(s.graph));
    if (!deferred.ok()) return deferred.status();
    const size_t pruned_before = s.graph.pruned_loops().size();
    SONARMAP_RETURN_IF_ERROR(s.graph.Optimize());
    for (size_t k = pruned_before; k < s.graph.pruned_loops().size(); ++k) {
        const backend::LoopCandidate& c = s.graph.candidates()[s.graph.pruned_loops()[k]];
        s.Log(LogLevel::kInfo, "loop " + std::to_string(c.query) + " -> " +
                                   std::to_string(c.target) + " " + c.reason);
    }
    s.summary.optimizations = s.graph.optimizations();
    s.summary.optimize_s = s.graph.optimize_s();
    SONARMAP_RETURN_IF_ERROR(UpdateVolume());
    s.summary.finished = true;
    return Status::Ok();
}

bool Pipeline::finished() const { return impl_->summary.finished; }
size_t Pipeline::ScanCount() const { return impl_->T_world_sonar_odometry.size(); }

std::optional<Eigen::Isometry3d> Pipeline::CurrentPose() const {
    if (impl_->T_world_sonar_odometry.empty()) return std::nullopt;
    impl_->WaitGraph();
    return impl_->Corrected(impl_->T_world_sonar_odometry.poses().back().pose);
}

Trajectory Pipeline::CorrectedTrajectory() const {
    if (impl_->T_world_sonar_odometry.empty()) return {};
    impl_->WaitGraph();
    Result<Trajectory> corrected = CorrectScanPoses(impl_->T_world_sonar_odometry, keyframes(),
                                                    impl_->graph.T_world_keyframe());
    // The inputs are the pipeline's own, consistent by construction.
    assert(corrected.ok());
    return corrected.ok() ? std::move(corrected).value() : Trajectory{};
}

const Trajectory& Pipeline::OdometryTrajectory() const { return impl_->T_world_sonar_odometry; }

const std::vector<frontend::Keyframe>& Pipeline::keyframes() const {
    static const std::vector<frontend::Keyframe> kNone;
    return impl_->odometry ? impl_->odometry->keyframes() : kNone;
}

std::vector<Eigen::Isometry3d> Pipeline::KeyframePoses() const {
    impl_->WaitGraph();
    return impl_->graph.T_world_keyframe();
}

const std::vector<backend::LoopCandidate>& Pipeline::LoopCandidates() const {
    impl_->WaitGraph();
    return impl_->graph.candidates();
}

TriangleMesh Pipeline::ExtractMesh() {
    if (!impl_->volume) return {};
    const Clock::time_point start = Clock::now();
    TriangleMesh mesh = impl_->volume->ExtractMesh();
    impl_->summary.mesh_s = Since(start);
    return mesh;
}

const volume::SonarVolume* Pipeline::volume() const {
    return impl_->volume ? &*impl_->volume : nullptr;
}

PipelineSummary Pipeline::Summary() const {
    impl_->WaitGraph();
    PipelineSummary summary = impl_->summary;
    // The graph as far as it has got, background or not.
    Impl::Count(CountsOf(impl_->graph), &summary);
    if (impl_->worker) summary.graph_wait_s = impl_->worker->wait_s();
    if (impl_->volume) {
        const volume::VolumeStats stats = impl_->volume->Stats();
        summary.volume_memory_bytes = stats.grid_memory_bytes + stats.stored_scan_bytes;
    }
    return summary;
}

const PipelineConfig& Pipeline::config() const { return impl_->config; }

}  // namespace sonarmap::engine
