// A command's output folder, made before the work so that a place that cannot be written fails
// at once, not after minutes of mapping. A folder made here that the command does not Keep()
// is removed again if it is still empty: a command that fails on its input leaves no empty
// folder behind (and never half a file: every output is written atomically).
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

#include "core/status.hpp"

namespace sonarmap::cli {

class OutFolder {
  public:
    [[nodiscard]] static Result<OutFolder> Make(const std::string& path) {
        std::error_code ec;
        const bool existed = std::filesystem::exists(path, ec);
        std::filesystem::create_directories(path, ec);
        if (ec) return IoError(path + ": cannot create the folder: " + ec.message());
        return OutFolder(path, !existed);
    }
    OutFolder(OutFolder&& other) noexcept
        : path_(std::move(other.path_)), made_(other.made_), kept_(other.kept_) {
        other.made_ = false;
    }
    OutFolder(const OutFolder&) = delete;
    OutFolder& operator=(const OutFolder&) = delete;
    OutFolder& operator=(OutFolder&&) = delete;
    ~OutFolder() {
        if (!made_ || kept_) return;
        std::error_code ec;
        if (std::filesystem::is_empty(path_, ec) && !ec) std::filesystem::remove(path_, ec);
    }

    // The command wrote its outputs: the folder stays.
    void Keep() { kept_ = true; }

  private:
    OutFolder(std::string path, bool made) : path_(std::move(path)), made_(made) {}

    std::string path_;
    bool made_ = false;
    bool kept_ = false;
};

}  // namespace sonarmap::cli
