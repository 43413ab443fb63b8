// What the opaque handles of sonarmap.h hold, and the one catch wrapper every entry point runs
// in (STYLE.md): the last error per handle, bad_alloc -> OUT_OF_MEMORY, anything else ->
// INTERNAL, a NULL handle -> INVALID_ARGUMENT with the thread's own last error.
#pragma once

#include <new>
#include <optional>
#include <string>

#include "core/status.hpp"
#include "core/triangle_mesh.hpp"
#include "engine/pipeline.hpp"
#include "sonarmap/sonarmap.h"

struct sonarmap_engine_s {
    sonarmap::engine::PipelineConfig config;
    std::optional<sonarmap::engine::Pipeline> pipeline;  // always set between calls
    sonarmap_log_callback log_callback = nullptr;
    void* log_user = nullptr;
    std::string last_error;
};

struct sonarmap_mesh_s {
    sonarmap::TriangleMesh mesh;
    std::string last_error;
};

namespace sonarmap::c_api {

// The last error of calls without a usable handle, per thread.
std::string& ThreadError();

// [tx ty tz qx qy qz qw] -> T (quaternion normalised); false when a value is not finite or the
// quaternion's norm is outside 0.9 .. 1.1.
bool PoseFromArray(const double v[7], Eigen::Isometry3d* T);
// T -> [tx ty tz qx qy qz qw] with qw >= 0.
void PoseToArray(const Eigen::Isometry3d& T, double v[7]);
// Routes the pipeline's log to the engine's C callback (or nowhere).
void InstallLog(sonarmap_engine engine);

sonarmap_status ToStatus(ErrorCode code);

// Records `status` in `*error` ("" when ok) and returns its code.
inline sonarmap_status Report(const Status& status, std::string* error) {
    *error = status.ok() ? std::string() : status.ToString();
    return ToStatus(status.code());
}

// A status with a message of our own.
inline sonarmap_status Fail(sonarmap_status code, const std::string& message, std::string* error) {
    *error = message;
    return code;
}

// Runs `body(error)` for a handle (NULL: INVALID_ARGUMENT, message in ThreadError()), catching
// every exception. `body` returns a sonarmap_status and writes its message into `error`.
template <typename Handle, typename Body>
sonarmap_status Guard(Handle* handle, const char* function, Body&& body) {
    std::string* error = handle != nullptr ? &handle->last_error : &ThreadError();
    try {
        if (handle == nullptr) {
            return Fail(SONARMAP_INVALID_ARGUMENT, std::string(function) + ": the handle is NULL",
                        error);
        }
        error->clear();
        return body(error);
    } catch (const std::bad_alloc&) {
        return Fail(SONARMAP_OUT_OF_MEMORY, std::string(function) + ": out of memory", error);
    } catch (const std::exception& e) {
        return Fail(SONARMAP_INTERNAL, std::string(function) + ": internal error: " + e.what(),
                    error);
    } catch (...) {
        return Fail(SONARMAP_INTERNAL, std::string(function) + ": internal error", error);
    }
}

}  // namespace sonarmap::c_api
