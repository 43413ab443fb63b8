// Creating and releasing engines, the version, status names and the config struct's defaults:
// the entry points that run before (or without) an engine.
#include <cmath>
#include <cstring>

#include "bindings-c/src/handles.hpp"

namespace sonarmap::c_api {

// [tx ty tz qx qy qz qw] -> T; false when not finite or the quaternion is not near unit.
bool PoseFromArray(const double v[7], Eigen::Isometry3d* T) {
    for (int i = 0; i < 7; ++i) {
        if (!std::isfinite(v[i])) return false;
    }
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (!(q.norm() > 0.9 && q.norm() < 1.1)) return false;
    T->setIdentity();
    T->linear() = q.normalized().toRotationMatrix();
    T->translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    return true;
}

void PoseToArray(const Eigen::Isometry3d& T, double v[7]) {
    Eigen::Quaterniond q(T.rotation());
    if (q.w() < 0.0) q.coeffs() *= -1.0;
    const Eigen::Vector3d t = T.translation();
    const double values[7] = {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
    std::memcpy(v, values, sizeof(values));
}

void InstallLog(sonarmap_engine engine) {
    if (engine->log_callback == nullptr) {
        engine->pipeline->SetLogCallback({});
        return;
    }
    const sonarmap_log_callback callback = engine->log_callback;
    void* user = engine->log_user;
    engine->pipeline->SetLogCallback(
        [callback, user](engine::LogLevel level, const std::string& message) {
            callback(static_cast<sonarmap_log_level>(level), message.c_str(), user);
        });
}

std::string& ThreadError() {
    thread_local std::string error;
    return error;
}

sonarmap_status ToStatus(ErrorCode code) {
    switch (code) {
        case ErrorCode::kOk:
            return SONARMAP_OK;
        case ErrorCode::kInvalidArgument:
            return SONARMAP_INVALID_ARGUMENT;
        case ErrorCode::kNotFound:
            return SONARMAP_NOT_FOUND;
        case ErrorCode::kParseError:
            return SONARMAP_PARSE_ERROR;
        case ErrorCode::kIoError:
            return SONARMAP_IO_ERROR;
        case ErrorCode::kOutOfRange:
            return SONARMAP_OUT_OF_RANGE;
        case ErrorCode::kInternal:
            return SONARMAP_INTERNAL;
    }
    return SONARMAP_INTERNAL;
}

namespace {

sonarmap_status ConfigFromC(const sonarmap_config& c, engine::PipelineConfig* config,
                            std::string* error) {
    if (c.struct_size < sizeof(sonarmap_config)) {
        return Fail(SONARMAP_INVALID_ARGUMENT,
                    "sonarmap_config: struct_size is not set (call sonarmap_config_init first)",
                    error);
    }
    if (c.mode != SONARMAP_MODE_SONAR && c.mode != SONARMAP_MODE_FUSION) {
        return Fail(SONARMAP_INVALID_ARGUMENT, "sonarmap_config: mode is neither sonar nor fusion",
                    error);
    }
    config->mode =
        c.mode == SONARMAP_MODE_FUSION ? engine::MapMode::kFusion : engine::MapMode::kSonar;
    config->depth = c.depth != 0;
    config->loops = c.loops != 0;
    config->volume = c.volume != 0;
    config->volume_config.voxel_size_m = c.voxel_size_m;
    config->z_surface_m = c.z_surface_m;
    if (!PoseFromArray(c.T_sonar_camera, &config->T_sonar_camera)) {
        return Fail(SONARMAP_INVALID_ARGUMENT,
                    "sonarmap_config: T_sonar_camera is not finite with a unit quaternion", error);
    }
    config->sensor.width = c.sensor.width;
    config->sensor.height = c.sensor.height;
    config->sensor.fov_horizontal_deg = c.sensor.fov_horizontal_deg;
    config->sensor.fov_vertical_deg = c.sensor.fov_vertical_deg;
    config->sensor.range_min_m = c.sensor.range_min_m;
    config->sensor.range_max_m = c.sensor.range_max_m;
    config->sensor.rate_hz = c.sensor.rate_hz;
    config->sensor.beam_width_horizontal_deg = c.sensor.beam_width_horizontal_deg;
    config->sensor.beam_width_vertical_deg = c.sensor.beam_width_vertical_deg;
    if (c.odometry_config_path != nullptr) {
        Result<frontend::OdometryConfig> odometry =
            frontend::LoadOdometryConfig(c.odometry_config_path);
        if (!odometry.ok()) return Report(odometry.status(), error);
        config->odometry = *odometry;
    }
    return SONARMAP_OK;
}

// A new engine for `config`, or an error in `error`.
sonarmap_status MakeEngine(const engine::PipelineConfig& config, sonarmap_engine* engine_out,
                           std::string* error) {
    Result<engine::Pipeline> pipeline = engine::Pipeline::Create(config);
    if (!pipeline.ok()) return Report(pipeline.status(), error);
    auto engine = std::make_unique<sonarmap_engine_s>();
    engine->config = config;
    engine->pipeline.emplace(std::move(pipeline).value());
    *engine_out = engine.release();
    return SONARMAP_OK;
}

}  // namespace
}  // namespace sonarmap::c_api

using sonarmap::c_api::Fail;
using sonarmap::c_api::Guard;
using sonarmap::c_api::Report;
namespace c_api = sonarmap::c_api;
namespace engine_ns = sonarmap::engine;

extern "C" {

const char* sonarmap_version(void) { return SONARMAP_VERSION_STRING; }

const char* sonarmap_status_string(sonarmap_status status) {
    switch (status) {
        case SONARMAP_OK:
            return "ok";
        case SONARMAP_INVALID_ARGUMENT:
            return "invalid argument";
        case SONARMAP_NOT_FOUND:
            return "not found";
        case SONARMAP_PARSE_ERROR:
            return "parse error";
        case SONARMAP_IO_ERROR:
            return "I/O error";
        case SONARMAP_OUT_OF_RANGE:
            return "out of range";
        case SONARMAP_INTERNAL:
            return "internal error";
        case SONARMAP_OUT_OF_MEMORY:
            return "out of memory";
        case SONARMAP_BUFFER_TOO_SMALL:
            return "buffer too small";
        case SONARMAP_WRONG_STATE:
            return "call out of order";
    }
    return "unknown status";
}

void sonarmap_config_init(sonarmap_config* config) {
    if (config == nullptr) return;
    const engine_ns::PipelineConfig defaults;
    std::memset(config, 0, sizeof(*config));
    config->struct_size = sizeof(sonarmap_config);
    config->mode = SONARMAP_MODE_SONAR;
    config->depth = defaults.depth ? 1 : 0;
    config->loops = defaults.loops ? 1 : 0;
    config->volume = defaults.volume ? 1 : 0;
    config->voxel_size_m = defaults.volume_config.voxel_size_m;
    config->z_surface_m = defaults.z_surface_m;
    c_api::PoseToArray(defaults.T_sonar_camera, config->T_sonar_camera);
    config->sensor.width = defaults.sensor.width;
    config->sensor.height = defaults.sensor.height;
    config->sensor.fov_horizontal_deg = defaults.sensor.fov_horizontal_deg;
    config->sensor.fov_vertical_deg = defaults.sensor.fov_vertical_deg;
    config->sensor.range_min_m = defaults.sensor.range_min_m;
    config->sensor.range_max_m = defaults.sensor.range_max_m;
    config->sensor.rate_hz = defaults.sensor.rate_hz;
    config->sensor.beam_width_horizontal_deg = defaults.sensor.beam_width_horizontal_deg;
    config->sensor.beam_width_vertical_deg = defaults.sensor.beam_width_vertical_deg;
    config->odometry_config_path = nullptr;
}

void sonarmap_range_image_init(sonarmap_range_image* image) {
    if (image == nullptr) return;
    std::memset(image, 0, sizeof(*image));
    image->struct_size = sizeof(sonarmap_range_image);
}

sonarmap_status sonarmap_engine_create(const sonarmap_config* config, sonarmap_engine* engine_out) {
    // No handle yet: errors go to the thread's record.
    std::string* error = &c_api::ThreadError();
    try {
        error->clear();
        if (engine_out == nullptr) {
            return Fail(SONARMAP_INVALID_ARGUMENT, "sonarmap_engine_create: engine_out is NULL",
                        error);
        }
        *engine_out = nullptr;
        if (config == nullptr) {
            return Fail(SONARMAP_INVALID_ARGUMENT, "sonarmap_engine_create: config is NULL", error);
        }
        engine_ns::PipelineConfig pipeline_config;
        const sonarmap_status converted = c_api::ConfigFromC(*config, &pipeline_config, error);
        if (converted != SONARMAP_OK) return converted;
        return c_api::MakeEngine(pipeline_config, engine_out, error);
    } catch (const std::bad_alloc&) {
        return Fail(SONARMAP_OUT_OF_MEMORY, "sonarmap_engine_create: out of memory", error);
    } catch (...) {
        return Fail(SONARMAP_INTERNAL, "sonarmap_engine_create: internal error", error);
    }
}

sonarmap_status sonarmap_engine_create_from_file(const char* path, sonarmap_engine* engine_out) {
    std::string* error = &c_api::ThreadError();
    try {
        error->clear();
        if (engine_out == nullptr || path == nullptr) {
            return Fail(SONARMAP_INVALID_ARGUMENT,
                        "sonarmap_engine_create_from_file: path or engine_out is NULL", error);
        }
        *engine_out = nullptr;
        sonarmap::Result<engine_ns::PipelineConfig> config = engine_ns::LoadPipelineConfig(path);
        if (!config.ok()) return Report(config.status(), error);
        return c_api::MakeEngine(*config, engine_out, error);
    } catch (const std::bad_alloc&) {
        return Fail(SONARMAP_OUT_OF_MEMORY, "sonarmap_engine_create_from_file: out of memory",
                    error);
    } catch (...) {
        return Fail(SONARMAP_INTERNAL, "sonarmap_engine_create_from_file: internal error", error);
    }
}

void sonarmap_engine_release(sonarmap_engine engine) { delete engine; }

const char* sonarmap_engine_last_error(sonarmap_engine engine) {
    return engine != nullptr ? engine->last_error.c_str() : c_api::ThreadError().c_str();
}

sonarmap_status sonarmap_engine_set_log_callback(sonarmap_engine engine,
                                                 sonarmap_log_callback callback, void* user) {
    return Guard(engine, "sonarmap_engine_set_log_callback", [&](std::string*) {
        engine->log_callback = callback;
        engine->log_user = user;
        c_api::InstallLog(engine);
        return SONARMAP_OK;
    });
}

}  // extern "C"
