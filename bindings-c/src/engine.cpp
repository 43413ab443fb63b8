// sonarmap_engine_* on an engine: pushes, queries, finish, reset, saving. Each entry point
// validates what the C types cannot (NULL pointers, sizes, geometry), converts, and reports
// through Guard.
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

// The pipeline's errors on pushes: after Finish() they are a state error, otherwise the data's.
sonarmap_status PushResult(const Status& status, const engine::Pipeline& pipeline,
                           std::string* error) {
    if (!status.ok() && pipeline.finished()) {
        return Fail(SONARMAP_WRONG_STATE, status.ToString(), error);
    }
    return Report(status, error);
}

}  // namespace
}  // namespace sonarmap::c_api

using sonarmap::c_api::Fail;
using sonarmap::c_api::Guard;
using sonarmap::c_api::Report;
namespace c_api = sonarmap::c_api;
namespace engine_ns = sonarmap::engine;

extern "C" {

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

sonarmap_status sonarmap_engine_push_gyro(sonarmap_engine engine, double stamp_s,
                                          const double rate_rad_s[3]) {
    return Guard(engine, "sonarmap_engine_push_gyro", [&](std::string* error) {
        if (rate_rad_s == nullptr)
            return Fail(SONARMAP_INVALID_ARGUMENT, "gyro rate is NULL", error);
        const Eigen::Vector3d rate(rate_rad_s[0], rate_rad_s[1], rate_rad_s[2]);
        return c_api::PushResult(engine->pipeline->PushGyro(stamp_s, rate), *engine->pipeline,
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
