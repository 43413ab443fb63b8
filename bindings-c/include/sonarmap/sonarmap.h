/* sonarmap C API: the engine (odometry, loop closure, pose graph and volume of a 3D-sonar dive)
 * behind a stable C ABI, for autonomy stacks in C, Python (ctypes) and others.
 *
 * Conventions (every function):
 * - Handles are opaque. Each create has a release; release(NULL) is a no-op.
 * - Functions return a sonarmap_status (SONARMAP_OK = 0; values are never renumbered). On an
 *   error, sonarmap_engine_last_error(engine) says what went wrong; errors of calls without a
 *   usable engine (creation, a NULL engine) are kept per thread and read with
 *   sonarmap_engine_last_error(NULL).
 * - No C++ exception crosses the ABI: failures are OUT_OF_MEMORY or INTERNAL.
 * - Thread safety: one engine is used by one thread at a time (calls on one engine must be
 *   serialised by the caller); different engines may be used concurrently. A mesh handle is
 *   immutable: its accessors may be called from any thread until it is released.
 * - Buffers passed in are borrowed for the call only; pointers the library returns are owned by
 *   the library and valid as each function says.
 * - Poses are 7 doubles [tx, ty, tz, qx, qy, qz, qw]: translation in metres, then the unit
 *   quaternion in x, y, z, w order (Hamilton), of T_a_b mapping frame-b points into frame a.
 * - Frames: world z up; sonar x forward, y right, z down. Stamps are seconds (any epoch, one
 *   clock for all sensors).
 * - The API grows by new functions and by new fields at the end of argument structs that have
 *   an init function (which sets struct_size); shipped signatures do not change.
 */
#ifndef SONARMAP_SONARMAP_H_
#define SONARMAP_SONARMAP_H_

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#if defined(SONARMAP_C_BUILDING)
#define SONARMAP_API __declspec(dllexport)
#else
#define SONARMAP_API __declspec(dllimport)
#endif
#else
#define SONARMAP_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Version of this header; sonarmap_version() gives the library's at run time. */
#define SONARMAP_VERSION_MAJOR 0
#define SONARMAP_VERSION_MINOR 1
#define SONARMAP_VERSION_PATCH 0
#define SONARMAP_VERSION_STRING "0.1.0"

typedef enum sonarmap_status {
    SONARMAP_OK = 0,
    SONARMAP_INVALID_ARGUMENT = 1, /* NULL where a value is needed, NaN, wrong size, bad order */
    SONARMAP_NOT_FOUND = 2,        /* a file that must exist does not */
    SONARMAP_PARSE_ERROR = 3,      /* a file exists but its content is malformed */
    SONARMAP_IO_ERROR = 4,         /* the operating system refused a read or a write */
    SONARMAP_OUT_OF_RANGE = 5,     /* a value outside what the model supports */
    SONARMAP_INTERNAL = 6,         /* a bug in sonarmap */
    SONARMAP_OUT_OF_MEMORY = 7,
    SONARMAP_BUFFER_TOO_SMALL = 8, /* the caller's buffer is too small; the size is returned */
    SONARMAP_WRONG_STATE = 9       /* a call out of order (no scan yet, pushed after finish) */
} sonarmap_status;

typedef enum sonarmap_mode {
    SONARMAP_MODE_SONAR = 0, /* constant-velocity prior, sonar odometry, loops */
    SONARMAP_MODE_FUSION = 1 /* VIO prior (sonarmap_engine_push_prior), sonar odometry, loops */
} sonarmap_mode;

typedef enum sonarmap_log_level {
    SONARMAP_LOG_DEBUG = 0,
    SONARMAP_LOG_INFO = 1,
    SONARMAP_LOG_WARNING = 2
} sonarmap_log_level;

typedef struct sonarmap_engine_s* sonarmap_engine;
typedef struct sonarmap_mesh_s* sonarmap_mesh;

/* The library's version, "MAJOR.MINOR.PATCH". Static storage. Thread-safe. */
SONARMAP_API const char* sonarmap_version(void);

/* A constant English name of a status ("invalid argument"); "unknown status" for values this
 * version does not know. Static storage. Thread-safe. */
SONARMAP_API const char* sonarmap_status_string(sonarmap_status status);

/* The sonar's imaging geometry (defaults: Water Linked Sonar 3D-15, navigation mode). */
typedef struct sonarmap_sensor {
    int32_t width;             /* pixels per row (yaw), 256 */
    int32_t height;            /* rows (pitch), 64 */
    double fov_horizontal_deg; /* 90 */
    double fov_vertical_deg;   /* 40 */
    double range_min_m;        /* 0.3 */
    double range_max_m;        /* 15 */
    double rate_hz;            /* 5 */
    /* -3 dB two-way beam widths: the footprint of each pixel's cone in the volume */
    double beam_width_horizontal_deg; /* 0.6 (across yaw) */
    double beam_width_vertical_deg;   /* 2.4 (across pitch) */
} sonarmap_sensor;

/* Engine configuration. Always call sonarmap_config_init() first, then change fields. */
typedef struct sonarmap_config {
    uint32_t struct_size;     /* set by sonarmap_config_init; do not change */
    sonarmap_mode mode;       /* SONARMAP_MODE_SONAR */
    int32_t depth;            /* 0: pressure depth unused; 1: in odometry and pose graph */
    int32_t loops;            /* 1: loop closure on */
    int32_t volume;           /* 1: integrate the volume (mesh, map); 0: trajectory only */
    double voxel_size_m;      /* 0.10; valid 0.02 .. 0.5 */
    double z_surface_m;       /* z_world = z_surface_m - depth_m; 0 */
    double T_sonar_camera[7]; /* camera -> sonar extrinsic of the VIO prior; identity */
    sonarmap_sensor sensor;
    /* Optional odometry YAML (the `sonarmap map --config` format); NULL: defaults. Borrowed for
     * the create call only. */
    const char* odometry_config_path;
} sonarmap_config;

/* Fills `config` with the defaults above. NULL is ignored. Thread-safe. */
SONARMAP_API void sonarmap_config_init(sonarmap_config* config);

/* Creates an engine from `config` (borrowed). On success *engine_out is a new engine the caller
 * releases; on error it is NULL and sonarmap_engine_last_error(NULL) says why (which field).
 * Thread-safe. */
SONARMAP_API sonarmap_status sonarmap_engine_create(const sonarmap_config* config,
                                                    sonarmap_engine* engine_out);

/* Creates an engine from a pipeline YAML file (keys: mode, depth, loops, volume, voxel_size_m,
 * z_surface_m, T_sonar_camera, sensor, odometry_config; see docs or engine/pipeline_config.hpp).
 * A missing file is SONARMAP_NOT_FOUND. Otherwise as sonarmap_engine_create. Thread-safe. */
SONARMAP_API sonarmap_status sonarmap_engine_create_from_file(const char* path,
                                                              sonarmap_engine* engine_out);

/* Releases an engine and everything it owns (not meshes already extracted: those live on until
 * their own release). NULL is a no-op. Not concurrently with other calls on `engine`. */
SONARMAP_API void sonarmap_engine_release(sonarmap_engine engine);

/* The last error message of a call on `engine` ("" after a success): owned by the engine,
 * valid until the next call on it. With NULL: the last error of this thread's calls that had
 * no engine (creation, a NULL handle), valid until this thread's next such call. Never NULL. */
SONARMAP_API const char* sonarmap_engine_last_error(sonarmap_engine engine);

/* Log messages (loops accepted, the map re-fused, scans the volume cannot use) go to
 * `callback(level, message, user)` on the thread calling the engine; `message` is valid during
 * the callback only; the callback must not call the engine. NULL callback: no logging. */
typedef void (*sonarmap_log_callback)(sonarmap_log_level level, const char* message, void* user);
SONARMAP_API sonarmap_status sonarmap_engine_set_log_callback(sonarmap_engine engine,
                                                              sonarmap_log_callback callback,
                                                              void* user);

/* A VIO sample: T_odom_camera (7 doubles, layout above) at stamp_s. Stamps strictly increase;
 * NaN, a non-unit quaternion (norm outside 0.9 .. 1.1; it is normalised otherwise) or an
 * out-of-order stamp is SONARMAP_INVALID_ARGUMENT. Push the first sample at or after a scan's
 * stamp before the scan, so the prior can be interpolated at it. `pose` is borrowed. */
SONARMAP_API sonarmap_status sonarmap_engine_push_prior(sonarmap_engine engine, double stamp_s,
                                                        const double pose[7]);

/* A pressure depth sample, metres, positive down. Same ordering rules as the prior; NaN, infinity
 * or a depth outside -100 .. 12000 m is SONARMAP_INVALID_ARGUMENT. */
SONARMAP_API sonarmap_status sonarmap_engine_push_depth(sonarmap_engine engine, double stamp_s,
                                                        double depth_m);

/* A gyro sample: the sonar's angular rate, rad/s, in the sonar frame (3 doubles x, y, z;
 * borrowed). Same ordering rules as the prior; NULL, NaN, infinity or a rate over 100 rad/s on
 * an axis (no gyro measures that) is SONARMAP_INVALID_ARGUMENT. Gives the rotation of scans without
 * a VIO increment (the odometry config's prior.gyro_in_vio_gaps, prior.gyro_without_vio). */
SONARMAP_API sonarmap_status sonarmap_engine_push_gyro(sonarmap_engine engine, double stamp_s,
                                                       const double rate_rad_s[3]);

/* One range image. */
typedef struct sonarmap_range_image {
    uint32_t struct_size; /* set by sonarmap_range_image_init */
    double stamp_s;       /* time of the ping */
    int32_t width;        /* must equal the configured sensor's */
    int32_t height;
    double fov_horizontal_deg; /* must equal the configured sensor's (within 1e-6 deg) */
    double fov_vertical_deg;
    /* width * height ranges in metres, row-major (index = row * width + column), 0 = no
     * return; finite and >= 0. Borrowed for the call. */
    const float* range_m;
    size_t range_count; /* entries in range_m: width * height */
} sonarmap_range_image;

/* Sets struct_size and zeroes the rest. NULL is ignored. Thread-safe. */
SONARMAP_API void sonarmap_range_image_init(sonarmap_range_image* image);

/* Registers the scan (odometry), runs the loop search when it becomes a keyframe, and
 * integrates it into the volume. Errors (SONARMAP_INVALID_ARGUMENT, the engine unchanged): a
 * NULL image or ranges, a geometry or size other than the configured sensor's, a NaN or
 * negative range, a stamp not after the previous scan's. SONARMAP_WRONG_STATE after finish. */
SONARMAP_API sonarmap_status sonarmap_engine_push_range_image(sonarmap_engine engine,
                                                              const sonarmap_range_image* image);

/* One scan as points in the sonar frame: `xyz` holds point_count * 3 floats (x0 y0 z0 x1 ...),
 * metres, finite; borrowed. Used by the odometry and loops; the volume needs range images.
 * Errors as for range images. */
SONARMAP_API sonarmap_status sonarmap_engine_push_points(sonarmap_engine engine, double stamp_s,
                                                         const float* xyz, size_t point_count);

/* The last scan's pose T_world_sonar, corrected by the loops so far, into pose_out (7 doubles,
 * caller-owned). SONARMAP_WRONG_STATE before the first scan. */
SONARMAP_API sonarmap_status sonarmap_engine_current_pose(sonarmap_engine engine,
                                                          double pose_out[7]);

/* Number of scans pushed so far into *count_out. */
SONARMAP_API sonarmap_status sonarmap_engine_scan_count(sonarmap_engine engine, size_t* count_out);

/* Every scan's corrected pose T_world_sonar. Size query first: with capacity 0 (buffers may
 * then be NULL) *count_out receives the number of poses and SONARMAP_OK is returned. Then
 * stamps_s (capacity doubles) and poses (capacity * 7 doubles, one pose after the other) are
 * filled with *count_out poses; a capacity below the count is SONARMAP_BUFFER_TOO_SMALL with
 * *count_out set and nothing written. Buffers are caller-owned. */
SONARMAP_API sonarmap_status sonarmap_engine_trajectory(sonarmap_engine engine, double* stamps_s,
                                                        double* poses, size_t capacity,
                                                        size_t* count_out);

/* Final optimisation; the volume then follows the optimised keyframes (no doubled walls). Once;
 * later pushes are SONARMAP_WRONG_STATE. Without any scan: SONARMAP_WRONG_STATE. */
SONARMAP_API sonarmap_status sonarmap_engine_finish(sonarmap_engine engine);

/* Forgets the dive: back to a fresh engine with the same configuration and log callback. */
SONARMAP_API sonarmap_status sonarmap_engine_reset(sonarmap_engine engine);

/* Writes into the folder out_dir (created if needed), each file atomically: trajectory.tum,
 * odometry.tum, keyframes.csv, loops.csv, report.json and, with the volume on, mesh.ply and
 * map.vdb. Call after finish for the final map. */
SONARMAP_API sonarmap_status sonarmap_engine_save(sonarmap_engine engine, const char* out_dir);

/* The corrected trajectory as a TUM file ("stamp tx ty tz qx qy qz qw" a line). */
SONARMAP_API sonarmap_status sonarmap_engine_save_trajectory(sonarmap_engine engine,
                                                             const char* path);

/* The volume as an OpenVDB file (.vdb), atomically, ending in sonarmap's checksum line (other
 * VDB tools never read it; `sonarmap mesh` refuses a file whose checksum does not match).
 * SONARMAP_WRONG_STATE when the volume is off. */
SONARMAP_API sonarmap_status sonarmap_engine_save_map(sonarmap_engine engine, const char* path);

/* Extracts the volume's current surface as a new mesh handle (*mesh_out, released by the
 * caller, independent of the engine afterwards). SONARMAP_WRONG_STATE when the volume is off;
 * an engine without scans gives an empty mesh. */
SONARMAP_API sonarmap_status sonarmap_engine_extract_mesh(sonarmap_engine engine,
                                                          sonarmap_mesh* mesh_out);

/* Releases a mesh. NULL is a no-op. */
SONARMAP_API void sonarmap_mesh_release(sonarmap_mesh mesh);

/* Counts of vertices and triangles. */
SONARMAP_API sonarmap_status sonarmap_mesh_vertex_count(sonarmap_mesh mesh, size_t* count_out);
SONARMAP_API sonarmap_status sonarmap_mesh_triangle_count(sonarmap_mesh mesh, size_t* count_out);

/* The vertices: *xyz_out points at vertex_count * 3 floats (x0 y0 z0 x1 ...), world metres,
 * owned by the mesh and valid until its release (NULL for an empty mesh). */
SONARMAP_API sonarmap_status sonarmap_mesh_vertices(sonarmap_mesh mesh, const float** xyz_out);

/* The triangles: *indices_out points at triangle_count * 3 vertex indices (counter-clockwise),
 * owned by the mesh and valid until its release (NULL for an empty mesh). */
SONARMAP_API sonarmap_status sonarmap_mesh_triangles(sonarmap_mesh mesh,
                                                     const int32_t** indices_out);

/* Writes the mesh: .ply (binary, with per-vertex confidence), .obj or .stl by the extension. */
SONARMAP_API sonarmap_status sonarmap_mesh_save(sonarmap_mesh mesh, const char* path);

/* The last error of a call on `mesh` ("" after a success); as sonarmap_engine_last_error. */
SONARMAP_API const char* sonarmap_mesh_last_error(sonarmap_mesh mesh);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* SONARMAP_SONARMAP_H_ */
