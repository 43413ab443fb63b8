#include "bench/harness/children.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <map>

extern char** environ;

namespace sonarmap::bench {

std::string SelfExecutable() {
    char path[4096];
    const ssize_t n = readlink("/proc/self/exe", path, sizeof(path) - 1);
    if (n <= 0) return {};
    path[n] = '\0';
    return path;
}

bool EndWithParent(long parent) {
    if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) return true;  // not Linux: nothing to arm
    // The parent may have ended between the spawn and the prctl; then it is not ours any more.
    return parent <= 0 || static_cast<long>(getppid()) == parent;
}

std::vector<ChildOutcome> RunChildren(
    const std::vector<ChildJob>& jobs, int parallel,
    const std::function<void(size_t index, const ChildOutcome& outcome)>& done) {
    using Clock = std::chrono::steady_clock;
    std::vector<ChildOutcome> outcomes(jobs.size());
    std::map<pid_t, std::pair<size_t, Clock::time_point>> running;
    size_t next = 0;
    const size_t limit = static_cast<size_t>(parallel < 1 ? 1 : parallel);
    while (next < jobs.size() || !running.empty()) {
        while (next < jobs.size() && running.size() < limit) {
            const ChildJob& job = jobs[next];
            std::vector<char*> argv;
            for (const std::string& a : job.argv) argv.push_back(const_cast<char*>(a.c_str()));
            argv.push_back(nullptr);
            posix_spawn_file_actions_t actions;
            posix_spawn_file_actions_init(&actions);
            posix_spawn_file_actions_addopen(&actions, 1, job.log_path.c_str(),
                                             O_WRONLY | O_CREAT | O_TRUNC, 0644);
            posix_spawn_file_actions_adddup2(&actions, 1, 2);
            double load[1] = {-1.0};
            outcomes[next].load_average_start = getloadavg(load, 1) == 1 ? load[0] : -1.0;
            pid_t pid = 0;
            const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
            posix_spawn_file_actions_destroy(&actions);
            if (rc != 0) {
                outcomes[next].exit_code = -1;
                if (done) done(next, outcomes[next]);
            } else {
                running[pid] = {next, Clock::now()};
            }
            ++next;
        }
        if (running.empty()) continue;
        int status = 0;
        struct rusage usage {};
        const pid_t pid = wait4(-1, &status, 0, &usage);
        if (pid < 0) break;
        const auto it = running.find(pid);
        if (it == running.end()) continue;
        ChildOutcome& o = outcomes[it->second.first];
        o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        o.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
        o.peak_rss_kb = usage.ru_maxrss;
        o.wall_s = std::chrono::duration<double>(Clock::now() - it->second.second).count();
        o.user_s = usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6;
        o.system_s = usage.ru_stime.tv_sec + usage.ru_stime.tv_usec * 1e-6;
        const size_t index = it->second.first;
        running.erase(it);
        if (done) done(index, outcomes[index]);
    }
    return outcomes;
}

std::string DescribeEnd(const ChildOutcome& outcome) {
    if (outcome.signal == 0) return "exit code " + std::to_string(outcome.exit_code);
    const char* name = sigabbrev_np(outcome.signal);
    std::string text = "killed by signal " + std::to_string(outcome.signal);
    if (name != nullptr) text += std::string(" (SIG") + name + ")";
    if (outcome.signal == SIGKILL) text += ": out of memory, or stopped from outside";
    return text;
}

}  // namespace sonarmap::bench
