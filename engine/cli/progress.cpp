#include "engine/cli/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace sonarmap::cli {

bool ProgressWanted(bool quiet) { return !quiet && isatty(fileno(stderr)) == 1; }

Progress::Progress(std::string what, bool enabled)
    : what_(std::move(what)),
      active_(enabled),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Update(size_t done, size_t total) {
    if (!active_) return;
    const auto now = std::chrono::steady_clock::now();
    if (done < total && now - last_draw_ < std::chrono::milliseconds(100) && drawn_) return;
    last_draw_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0.0 ? done / elapsed : 0.0;
    const double left = rate > 0.0 ? (total - done) / rate : 0.0;
    const int percent = total > 0 ? static_cast<int>(100.0 * done / total) : 100;
    std::fprintf(stderr, "\r\033[K%zu/%zu %s (%d%%)  %.1f %s/s  %.0f s elapsed, %.0f s left", done,
                 total, what_.c_str(), percent, rate, what_.c_str(), elapsed, left);
    std::fflush(stderr);
    drawn_ = true;
}

void Progress::Finish() {
    if (active_ && drawn_) {
        std::fprintf(stderr, "\r\033[K");
        std::fflush(stderr);
    }
    drawn_ = false;
}

}  // namespace sonarmap::cli
