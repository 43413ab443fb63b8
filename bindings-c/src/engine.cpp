// sonarmap_engine_*: engine::Pipeline behind the C ABI. Each entry point validates what the
// C types cannot (NULL pointers, sizes, geometry), converts, and reports through Guard.
#include <cmath>
#include <cstring>

#include "bindings-c/src/handles.hpp"
#include "io/tum.hpp"

// GCC 12 reports moving a Scan whose std::optional<ByteImage> is empty as a read of
// uninitialised memory (a known false positive of -Wmaybe-uninitialized with std::optional at
// -O2); the scans below are fully constructed.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace sonarmap::c_api {
namespace {

constexpr double kGeometryToleranceDeg = 1e-6;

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
    if (c.odometry_config_path != nullptr) {
        Result<frontend::OdometryConfig> odometry =
            frontend::LoadOdometryConfig(c.odometry_config_path);
        if (!odometry.ok()) return Report(odometry.status(), error);
        config->odometry = *odometry;
    }
    return SONARMAP_OK;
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

// The pipeline's errors on pushes: after Finish() they are a state error, otherwise the data's.
sonarmap_status PushResult(const Status& status, const engine::Pipeline& pipeline,
                           std::string* error) {
    if (!status.ok() && pipeline.finished()) {
        return Fail(SONARMAP_WRONG_STATE, status.ToString(), error);
    }
    return Report(status, error);
}

}  // namespace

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

sonarmap_status sonarmap_engine_push_prior(sonarmap_engine engine, double stamp_s,
                                           const double pose[7]) {
    return Guard(engine, "sonarmap_engine_push_prior", [&](std::string* error) {
        if (pose == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "prior pose is NULL", error);
        if (engine->pipeline->finished()) {
            return Fail(SONARMAP_WRONG_STATE, "prior pose pushed after finish", error);
        }
        Eigen::Isometry3d T_odom_camera;
        if (!c_api::PoseFromArray(pose, &T_odom_camera)) {
            return Fail(SONARMAP_INVALID_ARGUMENT,
                        "prior pose at " + std::to_string(stamp_s) +
                            " s: not finite, or the quaternion is not a unit one",
                        error);
        }
        return c_api::PushResult(engine->pipeline->PushPrior(stamp_s, T_odom_camera),
                                 *engine->pipeline, error);
    });
}

sonarmap_status sonarmap_engine_push_depth(sonarmap_engine engine, double stamp_s, double depth_m) {
    return Guard(engine, "sonarmap_engine_push_depth", [&](std::string* error) {
        return c_api::PushResult(engine->pipeline->PushDepth(stamp_s, depth_m), *engine->pipeline,
                                 error);
    });
}

sonarmap_status sonarmap_engine_push_range_image(sonarmap_engine engine,
                                                 const sonarmap_range_image* image) {
    return Guard(engine, "sonarmap_engine_push_range_image", [&](std::string* error) {
        if (image == nullptr || image->range_m == nullptr) {
            return Fail(SONARMAP_INVALID_ARGUMENT, "the range image or its ranges are NULL", error);
        }
        if (image->struct_size < sizeof(sonarmap_range_image)) {
            return Fail(SONARMAP_INVALID_ARGUMENT,
                        "sonarmap_range_image: struct_size is not set (call "
                        "sonarmap_range_image_init first)",
                        error);
        }
        const sonarmap::SensorModel& sensor = engine->config.sensor;
        if (image->width != sensor.width || image->height != sensor.height ||
            !(std::abs(image->fov_horizontal_deg - sensor.fov_horizontal_deg) <=
              c_api::kGeometryToleranceDeg) ||
            !(std::abs(image->fov_vertical_deg - sensor.fov_vertical_deg) <=
              c_api::kGeometryToleranceDeg)) {
            return Fail(
                SONARMAP_INVALID_ARGUMENT,
                "range image at " + std::to_string(image->stamp_s) +
                    " s: " + std::to_string(image->width) + " x " + std::to_string(image->height) +
                    " px, " + std::to_string(image->fov_horizontal_deg) + " x " +
                    std::to_string(image->fov_vertical_deg) + " deg; the engine's sensor is " +
                    std::to_string(sensor.width) + " x " + std::to_string(sensor.height) + " px, " +
                    std::to_string(sensor.fov_horizontal_deg) + " x " +
                    std::to_string(sensor.fov_vertical_deg) + " deg",
                error);
        }
        const size_t pixels = static_cast<size_t>(sensor.width) * sensor.height;
        if (image->range_count != pixels) {
            return Fail(SONARMAP_INVALID_ARGUMENT,
                        "range image at " + std::to_string(image->stamp_s) + " s: range_count " +
                            std::to_string(image->range_count) + ", width * height is " +
                            std::to_string(pixels),
                        error);
        }
        sonarmap::Scan scan;
        scan.stamp_s = image->stamp_s;
        scan.range = sonarmap::RangeImage(sensor.width, sensor.height);
        std::memcpy(scan.range.range_m.data(), image->range_m, pixels * sizeof(float));
        const auto step = engine->pipeline->PushScan(std::move(scan));
        return c_api::PushResult(step.status(), *engine->pipeline, error);
    });
}

sonarmap_status sonarmap_engine_push_points(sonarmap_engine engine, double stamp_s,
                                            const float* xyz, size_t point_count) {
    return Guard(engine, "sonarmap_engine_push_points", [&](std::string* error) {
        if (xyz == nullptr && point_count > 0) {
            return Fail(SONARMAP_INVALID_ARGUMENT, "xyz is NULL", error);
        }
        sonarmap::Scan scan;
        scan.stamp_s = stamp_s;
        scan.points.resize(point_count);
        for (size_t i = 0; i < point_count; ++i) {
            scan.points[i] = Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        }
        const auto step = engine->pipeline->PushScan(std::move(scan));
        return c_api::PushResult(step.status(), *engine->pipeline, error);
    });
}

sonarmap_status sonarmap_engine_current_pose(sonarmap_engine engine, double pose_out[7]) {
    return Guard(engine, "sonarmap_engine_current_pose", [&](std::string* error) {
        if (pose_out == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "pose_out is NULL", error);
        const auto pose = engine->pipeline->CurrentPose();
        if (!pose) return Fail(SONARMAP_WRONG_STATE, "no scan pushed yet: no pose", error);
        c_api::PoseToArray(*pose, pose_out);
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_engine_scan_count(sonarmap_engine engine, size_t* count_out) {
    return Guard(engine, "sonarmap_engine_scan_count", [&](std::string* error) {
        if (count_out == nullptr)
            return Fail(SONARMAP_INVALID_ARGUMENT, "count_out is NULL", error);
        *count_out = engine->pipeline->ScanCount();
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_engine_trajectory(sonarmap_engine engine, double* stamps_s, double* poses,
                                           size_t capacity, size_t* count_out) {
    return Guard(engine, "sonarmap_engine_trajectory", [&](std::string* error) {
        if (count_out == nullptr)
            return Fail(SONARMAP_INVALID_ARGUMENT, "count_out is NULL", error);
        const size_t count = engine->pipeline->ScanCount();
        *count_out = count;
        if (capacity == 0) return SONARMAP_OK;  // the size query
        if (stamps_s == nullptr || poses == nullptr) {
            return Fail(SONARMAP_INVALID_ARGUMENT, "stamps_s or poses is NULL", error);
        }
        if (capacity < count) {
            return Fail(
                SONARMAP_BUFFER_TOO_SMALL,
                "capacity " + std::to_string(capacity) + " for " + std::to_string(count) + " poses",
                error);
        }
        const sonarmap::Trajectory trajectory = engine->pipeline->CorrectedTrajectory();
        for (size_t i = 0; i < trajectory.size(); ++i) {
            stamps_s[i] = trajectory[i].stamp_s;
            c_api::PoseToArray(trajectory[i].pose, poses + 7 * i);
        }
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_engine_finish(sonarmap_engine engine) {
    return Guard(engine, "sonarmap_engine_finish", [&](std::string* error) {
        if (engine->pipeline->finished()) {
            return Fail(SONARMAP_WRONG_STATE, "finish was already called", error);
        }
        if (engine->pipeline->ScanCount() == 0) {
            return Fail(SONARMAP_WRONG_STATE, "no scan pushed yet: nothing to finish", error);
        }
        return Report(engine->pipeline->Finish(), error);
    });
}

sonarmap_status sonarmap_engine_reset(sonarmap_engine engine) {
    return Guard(engine, "sonarmap_engine_reset", [&](std::string* error) {
        sonarmap::Result<engine_ns::Pipeline> fresh = engine_ns::Pipeline::Create(engine->config);
        if (!fresh.ok()) return Report(fresh.status(), error);
        engine->pipeline.emplace(std::move(fresh).value());
        c_api::InstallLog(engine);
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_engine_save(sonarmap_engine engine, const char* out_dir) {
    return Guard(engine, "sonarmap_engine_save", [&](std::string* error) {
        if (out_dir == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "out_dir is NULL", error);
        if (engine->pipeline->ScanCount() == 0) {
            return Fail(SONARMAP_WRONG_STATE, "no scan pushed yet: nothing to save", error);
        }
        return Report(engine->pipeline->Save(out_dir), error);
    });
}

sonarmap_status sonarmap_engine_save_trajectory(sonarmap_engine engine, const char* path) {
    return Guard(engine, "sonarmap_engine_save_trajectory", [&](std::string* error) {
        if (path == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "path is NULL", error);
        return Report(sonarmap::io::WriteTum(path, engine->pipeline->CorrectedTrajectory()), error);
    });
}

sonarmap_status sonarmap_engine_save_map(sonarmap_engine engine, const char* path) {
    return Guard(engine, "sonarmap_engine_save_map", [&](std::string* error) {
        if (path == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "path is NULL", error);
        const sonarmap::volume::SonarVolume* volume = engine->pipeline->volume();
        if (volume == nullptr) {
            return Fail(SONARMAP_WRONG_STATE, "the engine was configured without a volume", error);
        }
        return Report(volume->Save(path), error);
    });
}

sonarmap_status sonarmap_engine_extract_mesh(sonarmap_engine engine, sonarmap_mesh* mesh_out) {
    return Guard(engine, "sonarmap_engine_extract_mesh", [&](std::string* error) {
        if (mesh_out == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "mesh_out is NULL", error);
        *mesh_out = nullptr;
        if (engine->pipeline->volume() == nullptr) {
            return Fail(SONARMAP_WRONG_STATE, "the engine was configured without a volume", error);
        }
        auto mesh = std::make_unique<sonarmap_mesh_s>();
        mesh->mesh = engine->pipeline->ExtractMesh();
        *mesh_out = mesh.release();
        return SONARMAP_OK;
    });
}

}  // extern "C"
