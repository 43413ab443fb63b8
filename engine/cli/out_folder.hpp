// A command's output folder, made before the work so that a place that cannot be written fails
// at once, not after minutes of mapping. The folders made here (the output folder and any of
// its parents that did not exist) that the command does not Keep() are removed again while
// empty: a command that fails on its input leaves no empty folders behind (and never half a
// file: every output is written atomically).
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

#include "core/status.hpp"

namespace sonarmap::cli {

class OutFolder {
  public:
    [[nodiscard]] static Result<OutFolder> Make(const std::string& path) {
        namespace fs = std::filesystem;
        std::error_code ec;
        // The outermost folder this makes: `path` or the farthest of its missing parents.
        fs::path made;
        fs::path p = fs::absolute(path, ec).lexically_normal();
        if (!ec && p.filename().empty()) p = p.parent_path();  // "out/" names "out"
        while (!ec && !p.empty() && !fs::exists(p, ec)) {
            made = p;
            if (p == p.parent_path()) break;
            p = p.parent_path();
        }
        ec.clear();
        fs::create_directories(path, ec);
        if (ec) return IoError(path + ": cannot create the folder: " + ec.message());
        return OutFolder(path, made);
    }
    OutFolder(OutFolder&& other) noexcept
        : path_(std::move(other.path_)), made_(std::move(other.made_)), kept_(other.kept_) {
        other.made_.clear();
    }
    OutFolder(const OutFolder&) = delete;
    OutFolder& operator=(const OutFolder&) = delete;
    OutFolder& operator=(OutFolder&&) = delete;
    ~OutFolder() {
        namespace fs = std::filesystem;
        if (made_.empty() || kept_) return;
        // From the output folder out to the outermost one made, each while it is empty.
        std::error_code ec;
        fs::path p = fs::absolute(path_, ec).lexically_normal();
        if (ec) return;
        if (p.filename().empty()) p = p.parent_path();
        for (;;) {
            if (!fs::is_empty(p, ec) || ec) return;
            if (!fs::remove(p, ec) || ec) return;
            if (p == made_ || p == p.parent_path()) return;
            p = p.parent_path();
        }
    }

    // The command wrote its outputs: the folder stays.
    void Keep() { kept_ = true; }

  private:
    OutFolder(std::string path, std::filesystem::path made)
        : path_(std::move(path)), made_(std::move(made)) {}

    std::string path_;
    std::filesystem::path made_;  // the outermost folder Make() made; empty: none
    bool kept_ = false;
};

}  // namespace sonarmap::cli
