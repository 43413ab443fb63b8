#include "core/isolated.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>

namespace sonarmap {
namespace {

constexpr std::size_t kMaxReportBytes = 4096;

// The process's address space now, from /proc/self/statm (its first field, in pages); 0 when
// it cannot be read.
std::size_t AddressSpaceBytes() {
    std::FILE* f = std::fopen("/proc/self/statm", "r");
    if (f == nullptr) return 0;
    unsigned long pages = 0;
    const int n = std::fscanf(f, "%lu", &pages);
    std::fclose(f);
    const long page = ::sysconf(_SC_PAGESIZE);
    return n == 1 && page > 0 ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(page)
                              : 0;
}

void LimitAddressSpace(std::size_t extra_bytes) {
    if (extra_bytes == 0) return;
    rlimit limit{};
    if (::getrlimit(RLIMIT_AS, &limit) != 0) return;
    const rlim_t wanted = static_cast<rlim_t>(AddressSpaceBytes() + extra_bytes);
    if (limit.rlim_max != RLIM_INFINITY && wanted > limit.rlim_max) return;
    limit.rlim_cur = wanted;
    ::setrlimit(RLIMIT_AS, &limit);
}

void WriteAll(int fd, const char* data, std::size_t size) {
    while (size > 0) {
        const ssize_t n = ::write(fd, data, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return;
        data += n;
        size -= static_cast<std::size_t>(n);
    }
}

// The child: run the work and report "code byte + message", then leave at once.
[[noreturn]] void RunChild(int report_fd, const std::string& what, const IsolationLimits& limits,
                           const std::function<Status()>& work) {
    LimitAddressSpace(limits.extra_memory_bytes);
    Status status;
    try {
        status = work();
    } catch (const std::bad_alloc&) {
        status = OutOfRange(what + " needs more memory than allowed");
    } catch (const std::exception& e) {
        status = Status(ErrorCode::kInternal, what + " failed: unexpected exception: " + e.what());
    } catch (...) {
        status = Status(ErrorCode::kInternal, what + " failed: unexpected exception");
    }
    std::string report(1, static_cast<char>(status.code()));
    report += status.message().substr(0, kMaxReportBytes - 1);
    WriteAll(report_fd, report.data(), report.size());
    ::_exit(0);
}

}  // namespace

Status RunIsolated(const std::string& what, const IsolationLimits& limits,
                   const std::function<Status()>& work) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) {
        return IoError(what +
                       ": cannot open a pipe for the checking process: " + std::strerror(errno));
    }
    std::fflush(nullptr);  // nothing buffered is written twice
    const pid_t pid = ::fork();
    if (pid < 0) {
        const int error = errno;
        ::close(fds[0]);
        ::close(fds[1]);
        return IoError(what + ": cannot start the checking process: " + std::strerror(error));
    }
    if (pid == 0) {
        ::close(fds[0]);
        RunChild(fds[1], what, limits, work);
    }
    ::close(fds[1]);

    using Clock = std::chrono::steady_clock;
    const Clock::time_point deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(limits.timeout_s));
    std::string report;
    bool timed_out = false;
    for (;;) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
        if (left.count() <= 0) {
            timed_out = true;
            break;
        }
        pollfd p{fds[0], POLLIN, 0};
        const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
        if (ready < 0 && errno == EINTR) continue;
        if (ready == 0) {
            timed_out = true;
            break;
        }
        char buffer[1024];
        const ssize_t n = ::read(fds[0], buffer, sizeof(buffer));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;  // the child closed its end: done or dead
        if (report.size() < kMaxReportBytes) report.append(buffer, static_cast<std::size_t>(n));
    }
    ::close(fds[0]);
    if (timed_out) ::kill(pid, SIGKILL);
    int wait_status = 0;
    pid_t waited = -1;
    do {
        waited = ::waitpid(pid, &wait_status, 0);
    } while (waited < 0 && errno == EINTR);

    if (timed_out) {
        char seconds[32];
        std::snprintf(seconds, sizeof(seconds), "%g", limits.timeout_s);
        return ParseError(what + " did not finish within " + seconds + " s (stopped)");
    }
    if (!report.empty()) {
        const auto code = static_cast<ErrorCode>(static_cast<unsigned char>(report[0]));
        if (code == ErrorCode::kOk) return Status::Ok();
        if (code >= ErrorCode::kInvalidArgument && code <= ErrorCode::kInternal) {
            return Status(code, report.substr(1));
        }
        return Status(ErrorCode::kInternal, what + ": the checking process sent a bad report");
    }
    if (waited == pid && WIFSIGNALED(wait_status)) {
        const int signal = WTERMSIG(wait_status);
        const char* name = ::strsignal(signal);
        return ParseError(what + " crashed (signal " + std::to_string(signal) + ": " +
                          (name != nullptr ? name : "unknown") + ")");
    }
    return ParseError(what + " crashed (it ended without a report)");
}

}  // namespace sonarmap
