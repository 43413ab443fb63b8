#include "engine/graph_worker.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <exception>
#include <new>
#include <string>
#include <utility>

namespace sonarmap::engine {

GraphCounts CountsOf(const LoopGraph& graph) {
    GraphCounts counts;
    counts.loop_candidates = graph.candidates().size();
    counts.loops_accepted = graph.accepted();
    counts.loops_pruned = graph.pruned();
    counts.optimizations = graph.optimizations();
    counts.vio_yaw_rate_bias_rad_s = graph.YawRateBias();
    counts.odometry_span_sigma_rad = graph.OdometrySpanSigma();
    counts.search_verify_s = graph.search_verify_s();
    counts.verify_s = graph.verify_s();
    counts.optimize_s = graph.optimize_s();
    return counts;
}

GraphWorker::GraphWorker(LoopGraph* graph, size_t queue)
    : graph_(graph), queue_(std::max<size_t>(queue, 1)), thread_([this] { Run(); }) {
    // Misuse (PipelineConfig::IsValid refuses a queue of 0); a release build takes 1 rather
    // than wait forever in Submit().
    assert(graph != nullptr && queue >= 1);
}

GraphWorker::~GraphWorker() {
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    changed_.notify_all();
    thread_.join();
}

size_t GraphWorker::Unfinished() const { return jobs_.size() + (running_job_ ? 1 : 0); }

void GraphWorker::Submit(frontend::Keyframe keyframe, std::optional<double> z_world_m,
                         std::string name) {
    const auto start = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return Unfinished() < queue_; });
    wait_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    jobs_.push_back({std::move(keyframe), z_world_m, std::move(name)});
    ++submitted_;
    lock.unlock();
    changed_.notify_all();
}

std::vector<GraphWorker::Done> GraphWorker::TakeDone() {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Done> done = std::move(done_);
    done_.clear();
    return done;
}

void GraphWorker::WaitIdle() {
    const auto start = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return Unfinished() == 0; });
    wait_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void GraphWorker::Run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
        // Queued updates are finished before stopping: the caller may still take them.
        changed_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
        if (jobs_.empty()) return;
        Job job = std::move(jobs_.front());
        jobs_.pop_front();
        running_job_ = true;
        lock.unlock();
        Done done = Update(std::move(job));
        lock.lock();
        done_.push_back(std::move(done));
        running_job_ = false;
        changed_.notify_all();
    }
}

GraphWorker::Done GraphWorker::Update(Job&& job) {
    Done done;
    done.name = std::move(job.name);
    done.keyframe = static_cast<int>(keyframes_.size());
    keyframes_.push_back(std::move(job.keyframe));
    if (failed_) {
        done.update = Status(failed_->code(),
                             "not added to the graph after an earlier "
                             "keyframe's update failed: " +
                                 failed_->message());
    } else {
        // An exception must not end the process from this thread: it becomes the update's
        // error (on the caller's thread, std::async used to rethrow it).
        try {
            done.update = graph_->AddKeyframe(keyframes_, job.z_world_m);
        } catch (const std::bad_alloc&) {
            done.update = Status(ErrorCode::kInternal, "loop graph: out of memory");
        } catch (const std::exception& e) {
            done.update = Status(ErrorCode::kInternal, std::string("loop graph: ") + e.what());
        }
        if (!done.update.ok()) failed_ = done.update.status();
    }
    if (done.update.ok() && graph_->KeyframeCount() == keyframes_.size()) {
        done.correction =
            graph_->T_world_keyframe().back() * keyframes_.back().T_world_sonar.inverse();
    }
    done.counts = CountsOf(*graph_);
    return done;
}

}  // namespace sonarmap::engine
