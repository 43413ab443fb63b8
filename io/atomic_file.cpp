#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace sonarmap::io {
namespace {

namespace fs = std::filesystem;

// A name no other writer (thread or process) uses at the same time: pid + a process counter.
std::string TemporaryPath(const std::string& path) {
    static std::atomic<unsigned long> counter{0};
    return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(++counter);
}

bool SyncFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) return false;
    const bool ok = ::fsync(fd) == 0;
    return ::close(fd) == 0 && ok;
}

}  // namespace

Status WriteFileAtomically(const std::string& path,
                           const std::function<bool(std::ostream&)>& write) {
    return WriteFileAtomically(path, write, AtomicWriteOptions{});
}

Status WriteFileAtomically(const std::string& path, const std::function<bool(std::ostream&)>& write,
                           const AtomicWriteOptions& options) {
    if (path.empty()) return InvalidArgument("cannot write a file with an empty path");
    std::error_code ec;
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty() && !fs::is_directory(parent, ec)) {
        return NotFound(path + ": folder " + parent.string() + " does not exist");
    }
    if (fs::is_directory(path, ec)) return IoError(path + ": is a directory");
    const std::string temporary = TemporaryPath(path);
    bool produced = false;
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) {
            return IoError(path + ": cannot create temporary file " + temporary + ": " +
                           std::strerror(errno));
        }
        produced = write(out);
        out.flush();
        produced = produced && out.good();
        out.close();
        produced = produced && !out.fail();
    }
    if (!produced) {
        fs::remove(temporary, ec);
        return IoError(path + ": writing failed (disk full, or the content could not be encoded)");
    }
    if (options.sync && !SyncFile(temporary)) {
        fs::remove(temporary, ec);
        return IoError(path + ": fsync failed: " + std::strerror(errno));
    }
    fs::rename(temporary, path, ec);
    if (ec) {
        std::error_code ignored;
        fs::remove(temporary, ignored);
        return IoError(path + ": cannot rename the temporary file into place: " + ec.message());
    }
    return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& bytes) {
    return WriteFileAtomically(path, [&bytes](std::ostream& out) {
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        return out.good();
    });
}

}  // namespace sonarmap::io
