// Atomic file writes: every io writer goes through here, so a crash or a failed write never
// leaves a half-written file under the final name. The bytes go to a temporary file in the same
// folder (same file system), which is renamed over `path` only when everything succeeded.
#pragma once

#include <functional>
#include <ostream>
#include <string>

#include "core/status.hpp"

namespace sonarmap::io {

struct AtomicWriteOptions {
    // fsync the file before the rename: survives a power loss, costs a disk flush per file.
    bool sync = false;
};

// Calls `write` with a stream to a temporary file next to `path`, then renames it to `path`.
// `write` returns false when it could not produce the content; the temporary is then removed
// and an error returned. The folder of `path` must exist.
[[nodiscard]] Status WriteFileAtomically(const std::string& path,
                                         const std::function<bool(std::ostream&)>& write);
[[nodiscard]] Status WriteFileAtomically(const std::string& path,
                                         const std::function<bool(std::ostream&)>& write,
                                         const AtomicWriteOptions& options);
// Writes `bytes` as the whole content of `path`, atomically.
[[nodiscard]] Status WriteFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace sonarmap::io
