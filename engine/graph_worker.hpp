// PipelineConfig::background_graph: the keyframes' graph updates (LoopGraph::AddKeyframe: the
// loop search, verification and an optimisation per accepted loop), in order, on a thread of
// their own, up to `queue` keyframes behind the caller.
//
// A loop's verification and optimisation take a few hundred milliseconds, far longer than the
// odometry of the scans between two keyframes, while most updates take a few milliseconds. With
// one update in flight the caller waits at each such burst; a queue lets the worker fall behind
// at a burst and catch up on the quick updates that follow (docs/benchmarks.md, "Session 20").
//
// Each finished update carries what the caller needs from the graph as it stood right after
// it: C_k = T_opt,k T_odo,k^-1, the correction of its keyframe (engine/loop_graph.hpp), and the
// graph's counts. So the scans of keyframe k's submap are fused at C_k however far the worker
// has got since, exactly as with one update at a time.
//
// The graph and the worker's copies of the keyframes belong to the worker while an update is
// queued or running: read them only after WaitIdle() (or before the first Submit). One caller
// thread.
#pragma once

#include <Eigen/Geometry>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/loop_graph.hpp"

namespace sonarmap::engine {

// What a LoopGraph has done so far (its counters, copied so they can cross threads).
struct GraphCounts {
    size_t loop_candidates = 0;
    int loops_accepted = 0;  // in the graph now
    int loops_pruned = 0;    // accepted, then taken out (LoopGraph::pruned)
    int optimizations = 0;
    double vio_yaw_rate_bias_rad_s = 0.0;  // LoopGraph::YawRateBias
    double odometry_span_sigma_rad = 0.0;  // LoopGraph::OdometrySpanSigma
    double search_verify_s = 0.0;
    double verify_s = 0.0;
    double optimize_s = 0.0;
};
GraphCounts CountsOf(const LoopGraph& graph);

class GraphWorker {
  public:
    // One keyframe's finished update.
    struct Done {
        std::string name;  // the keyframe's scan, as its errors and logs name it
        int keyframe = 0;  // its index
        Result<KeyframeUpdate> update = KeyframeUpdate{};
        // C_k right after the update (identity when the update failed).
        Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
        GraphCounts counts;  // of the graph right after the update
    };

    // `graph` is borrowed and must outlive the worker (not null); `queue` >= 1 updates may be
    // unfinished at a time (1: each keyframe waits for the previous keyframe's update).
    GraphWorker(LoopGraph* graph, size_t queue);
    ~GraphWorker();  // finishes the queued updates, then joins the thread
    GraphWorker(const GraphWorker&) = delete;
    GraphWorker& operator=(const GraphWorker&) = delete;

    // Queues keyframe number KeyframeCount() (its pose, scan and aids as the odometry took it)
    // with its depth-derived z; first waits while `queue` updates are unfinished. After an
    // update failed (an error, or an exception caught as kInternal) the later ones are not
    // run: they finish with its error, saying so.
    void Submit(frontend::Keyframe keyframe, std::optional<double> z_world_m, std::string name);
    // The updates finished since the last call, in keyframe order; does not wait.
    std::vector<Done> TakeDone();
    // Waits until every queued update has finished (they stay for TakeDone()).
    void WaitIdle();

    // Keyframes submitted so far (the graph's, in order); after WaitIdle() only.
    const std::vector<frontend::Keyframe>& keyframes() const { return keyframes_; }
    size_t KeyframeCount() const { return submitted_; }
    // Time the caller spent waiting in Submit() and WaitIdle().
    double wait_s() const { return wait_s_; }

  private:
    struct Job {
        frontend::Keyframe keyframe;
        std::optional<double> z_world_m;
        std::string name;
    };

    void Run();                 // the worker thread
    Done Update(Job&& job);     // one update, on the worker thread
    size_t Unfinished() const;  // under mutex_

    LoopGraph* graph_;
    const size_t queue_;
    std::vector<frontend::Keyframe> keyframes_;  // the worker's (see keyframes())
    size_t submitted_ = 0;                       // the caller's count
    std::optional<Status> failed_;               // the first failure (worker thread only)
    double wait_s_ = 0.0;

    mutable std::mutex mutex_;  // guards the four below
    std::condition_variable changed_;
    std::deque<Job> jobs_;
    std::vector<Done> done_;
    bool running_job_ = false;
    bool stopping_ = false;
    std::thread thread_;  // last: started once the members above exist
};

}  // namespace sonarmap::engine
