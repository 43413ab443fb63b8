// A one-line progress display for long commands: items done, rate, time left. It draws only
// when stderr is a terminal and the user did not ask for --quiet; otherwise it is silent.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace sonarmap::cli {

class Progress {
  public:
    // `what` names the items ("scans"); `enabled` false silences it regardless of the terminal.
    Progress(std::string what, bool enabled);
    ~Progress();

    // Redraws at most ten times a second (and always at the end).
    void Update(size_t done, size_t total);
    // Clears the line so that later output starts clean.
    void Finish();

    bool active() const { return active_; }

  private:
    std::string what_;
    bool active_;
    bool drawn_ = false;
    std::chrono::steady_clock::time_point start_;
    std::chrono::steady_clock::time_point last_draw_;
};

// Whether progress should be drawn: stderr is a terminal and not --quiet.
bool ProgressWanted(bool quiet);

}  // namespace sonarmap::cli
