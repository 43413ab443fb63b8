// Running a check of untrusted input in a child process, so that a parser that crashes, hangs or
// allocates without bound on a crafted file cannot take the caller with it.
//
// RunIsolated forks. The child lowers its address-space limit, runs `work` and reports the
// Status through a pipe, then leaves with _exit (no destructors, no atexit handlers). The parent
// waits for the report up to a deadline, then kills the child. Outcomes, in the Status returned:
//   work's own Status, when the child reported one (ok included);
//   ParseError "<what> crashed (signal N: name)", when it died without reporting;
//   ParseError "<what> did not finish within T s (stopped)", when the deadline passed (the
//   child is killed with SIGKILL and reaped);
//   OutOfRange "<what> needs more memory than allowed", when `work` threw std::bad_alloc;
//   Internal "<what> failed: unexpected exception: ...", when it threw anything else;
//   IoError "<what>: cannot ...", when no child could be started (pipe or fork failed).
//
// The child holds a copy of the caller's memory (copy on write) and only the calling thread:
// `work` must not wait for other threads (no TBB or thread pools), and whatever it writes to
// memory is lost with it. What the caller needs back it gets as bytes: the second form hands
// `work` a string to fill, and the caller receives it (up to limits.max_result_bytes) when the
// work succeeded. Those bytes come from a process that read hostile input: check them as such
// (a parser may corrupt its heap without crashing). POSIX only.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "core/status.hpp"

namespace sonarmap {

struct IsolationLimits {
    double timeout_s = 30.0;             // wall time the child may take before it is killed
    std::size_t extra_memory_bytes = 0;  // address space the child may add to what it inherits
                                         // (0: no limit)
    std::size_t max_result_bytes = 0;    // the second form's result; more is an error
};

// Runs `work` in a forked child under `limits`; see above. Not re-entrant with a SIGCHLD
// handler that reaps children on its own: the report then decides alone (a missing report
// counts as a crash).
[[nodiscard]] Status RunIsolated(const std::string& what, const IsolationLimits& limits,
                                 const std::function<Status()>& work);
// The same, with a result: `work` fills the string it is given; on success `result` holds it
// (OutOfRange "<what> returned more than N bytes" when it is longer than max_result_bytes).
[[nodiscard]] Status RunIsolated(const std::string& what, const IsolationLimits& limits,
                                 const std::function<Status(std::string* result)>& work,
                                 std::string* result);

}  // namespace sonarmap
