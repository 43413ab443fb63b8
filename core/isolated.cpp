#include "core/isolated.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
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
                           const std::function<Status(std::string*)>& work) {
    LimitAddressSpace(limits.extra_memory_bytes);
    Status status;
    std::string result;
    try {
        status = work(&result);
    } catch (const std::bad_alloc&) {
        status = OutOfRange(what + " needs more memory than allowed");
    } catch (const std::exception& e) {
        status = Status(ErrorCode::kInternal, what + " failed: unexpected exception: " + e.what());
    } catch (...) {
        status = Status(ErrorCode::kInternal, what + " failed: unexpected exception");
    }
    // Report: the code (1 byte), the message's length (8 bytes), the message, the result's
    // length (8 bytes), the result (empty unless ok). The lengths let the parent tell a whole
    // report from one cut short by a crash.
    if (!status.ok()) result.clear();
    const std::string message = status.message().substr(0, kMaxReportBytes);
    std::string header(1, static_cast<char>(status.code()));
    const std::uint64_t lengths[2] = {message.size(), result.size()};
    header.append(reinterpret_cast<const char*>(&lengths[0]), sizeof(lengths[0]));
    header += message;
    header.append(reinterpret_cast<const char*>(&lengths[1]), sizeof(lengths[1]));
    WriteAll(report_fd, header.data(), header.size());
    WriteAll(report_fd, result.data(), result.size());
    ::_exit(0);
}

}  // namespace

Status RunIsolated(const std::string& what, const IsolationLimits& limits,
                   const std::function<Status()>& work) {
    std::string unused;
    IsolationLimits no_result = limits;
    no_result.max_result_bytes = 0;
    return RunIsolated(
        what, no_result, [&](std::string*) { return work(); }, &unused);
}

Status RunIsolated(const std::string& what, const IsolationLimits& limits,
                   const std::function<Status(std::string* result)>& work, std::string* result) {
    result->clear();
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
    // The report arrives as: code (1 byte), message length (8), message, result length (8),
    // result. The header is collected first; the result then goes straight into `result`,
    // reserved once (no regrowth of a large one).
    std::string header;
    std::uint64_t message_length = 0, result_length = 0;
    bool header_done = false, timed_out = false, too_long = false, bad = false;
    const auto feed = [&](const char* data, std::size_t n) {
        while (n > 0 && !header_done) {
            const std::size_t want =
                header.size() < 9 ? 9 : static_cast<std::size_t>(9 + message_length + 8);
            const std::size_t take = std::min(n, want - header.size());
            header.append(data, take), data += take, n -= take;
            if (header.size() == 9) {
                std::memcpy(&message_length, header.data() + 1, 8);
                if (message_length > kMaxReportBytes) return bad = true, void();
            } else if (header.size() == 9 + message_length + 8) {
                std::memcpy(&result_length, header.data() + 9 + message_length, 8);
                if (result_length > limits.max_result_bytes) return too_long = true, void();
                result->reserve(static_cast<std::size_t>(result_length));
                header_done = true;
            }
        }
        if (n == 0) return;
        if (result->size() + n > result_length) return bad = true, void();
        result->append(data, n);
    };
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
        char buffer[1 << 16];
        const ssize_t n = ::read(fds[0], buffer, sizeof(buffer));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;  // the child closed its end: done or dead
        feed(buffer, static_cast<std::size_t>(n));
        if (too_long || bad) break;
    }
    ::close(fds[0]);
    if (timed_out || too_long || bad) ::kill(pid, SIGKILL);
    int wait_status = 0;
    pid_t waited = -1;
    do {
        waited = ::waitpid(pid, &wait_status, 0);
    } while (waited < 0 && errno == EINTR);

    if (timed_out) {
        result->clear();
        char seconds[32];
        std::snprintf(seconds, sizeof(seconds), "%g", limits.timeout_s);
        return ParseError(what + " did not finish within " + seconds + " s (stopped)");
    }
    if (too_long) {
        result->clear();
        return OutOfRange(what + " returned more than " + std::to_string(limits.max_result_bytes) +
                          " bytes");
    }
    // A whole report decides; anything else is a crash (or a bad report from a live child).
    if (!bad && header_done && result->size() == result_length) {
        const auto code = static_cast<ErrorCode>(static_cast<unsigned char>(header[0]));
        if (code == ErrorCode::kOk) return Status::Ok();
        result->clear();
        if (code >= ErrorCode::kInvalidArgument && code <= ErrorCode::kInternal) {
            return Status(code, header.substr(9, static_cast<std::size_t>(message_length)));
        }
    }
    result->clear();
    const bool reported = bad || !header.empty();
    if (reported && waited == pid && WIFEXITED(wait_status)) {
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
