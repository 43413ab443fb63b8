// Runs of the harness as child processes: each `sonarmap_bench run-one` child maps one run, so
// that its peak RSS (wait4's ru_maxrss) is that run's alone; up to `jobs` children at a time.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace sonarmap::bench {

struct ChildJob {
    std::vector<std::string> argv;  // argv[0] is the program
    std::string log_path;           // the child's stdout and stderr
};

struct ChildOutcome {
    int exit_code = -1;                // -1: killed by a signal or could not start
    int signal = 0;                    // the signal that ended the child, 0 if it exited
    double load_average_start = -1.0;  // the machine's 1-minute load when the child started
    long peak_rss_kb = 0;              // ru_maxrss of the child
    double wall_s = 0.0;               // start to exit
    double user_s = 0.0, system_s = 0.0;
};

// Runs `jobs` (up to `parallel` at once) and calls `done` (on this thread) as each one ends,
// with its index in `jobs` and its outcome.
std::vector<ChildOutcome> RunChildren(
    const std::vector<ChildJob>& jobs, int parallel,
    const std::function<void(size_t index, const ChildOutcome& outcome)>& done);

// What ended a child, for a report: "exit code N", or "killed by signal N (NAME)".
std::string DescribeEnd(const ChildOutcome& outcome);

// A child calls this first: the kernel then sends it SIGTERM when the harness that spawned it
// ends, even by SIGKILL, so that a stopped suite leaves no runs mapping on behind it. Returns
// false (the child should exit) when `parent` has already gone.
bool EndWithParent(long parent);

// The path of the running executable (/proc/self/exe).
std::string SelfExecutable();

}  // namespace sonarmap::bench
