/* The C API from C: misuse (NULL handles, wrong sizes, NaN data, calls out of order, a missing
 * config file) gives the documented status and a message, never a crash; a short synthetic
 * dive streams through and saves a mesh. Usage: c_api_test SCRATCH_DIR */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sonarmap/sonarmap.h"

static int failures = 0;

#define CHECK(condition)                                                                  \
    do {                                                                                  \
        if (!(condition)) {                                                               \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #condition); \
            ++failures;                                                                   \
        }                                                                                 \
    } while (0)

/* `got` is `expected`, and an error leaves a message naming `needle` (NULL: any message). */
static void CheckStatus(sonarmap_status got, sonarmap_status expected, const char* message,
                        const char* needle, const char* call, int line) {
    if (got != expected) {
        fprintf(stderr, "%s:%d: %s returned %s (%s), expected %s\n", __FILE__, line, call,
                sonarmap_status_string(got), message, sonarmap_status_string(expected));
        ++failures;
    } else if (expected != SONARMAP_OK &&
               (message[0] == '\0' || (needle != NULL && strstr(message, needle) == NULL))) {
        fprintf(stderr, "%s:%d: %s: message '%s' does not name '%s'\n", __FILE__, line, call,
                message, needle != NULL ? needle : "");
        ++failures;
    }
}

#define CHECK_STATUS(call, expected, engine, needle)                                      \
    do {                                                                                  \
        const sonarmap_status status_ = (call);                                           \
        CheckStatus(status_, expected, sonarmap_engine_last_error(engine), needle, #call, \
                    __LINE__);                                                            \
    } while (0)

#define WIDTH 256
#define HEIGHT 64
static float ranges[WIDTH * HEIGHT];

/* A flat wall `distance_m` ahead of the sonar, seen by every pixel. */
static void WallImage(double distance_m, double stamp_s, sonarmap_range_image* image) {
    const double pi = 3.14159265358979323846;
    int px, py;
    for (py = 0; py < HEIGHT; ++py) {
        for (px = 0; px < WIDTH; ++px) {
            const double yaw = ((double)px / (WIDTH - 1) * 90.0 - 45.0) * pi / 180.0;
            const double pitch = ((double)py / (HEIGHT - 1) * 40.0 - 20.0) * pi / 180.0;
            ranges[py * WIDTH + px] = (float)(distance_m / (cos(pitch) * cos(yaw)));
        }
    }
    sonarmap_range_image_init(image);
    image->stamp_s = stamp_s;
    image->width = WIDTH;
    image->height = HEIGHT;
    image->fov_horizontal_deg = 90.0;
    image->fov_vertical_deg = 40.0;
    image->range_m = ranges;
    image->range_count = WIDTH * HEIGHT;
}

static void TestVersionAndStatusStrings(void) {
    CHECK(strcmp(sonarmap_version(), SONARMAP_VERSION_STRING) == 0);
    CHECK(strcmp(sonarmap_status_string(SONARMAP_OK), "ok") == 0);
    CHECK(strcmp(sonarmap_status_string(SONARMAP_WRONG_STATE), "call out of order") == 0);
    CHECK(strcmp(sonarmap_status_string((sonarmap_status)999), "unknown status") == 0);
}

static void TestNullHandles(void) {
    double pose[7] = {0, 0, 0, 0, 0, 0, 1};
    const double rate[3] = {0, 0, 0};
    size_t count = 0;
    sonarmap_range_image image;
    sonarmap_mesh mesh = NULL;
    const float* xyz = NULL;
    WallImage(5.0, 0.0, &image);
    sonarmap_engine_release(NULL); /* no-op */
    sonarmap_mesh_release(NULL);
    CHECK_STATUS(sonarmap_engine_push_range_image(NULL, &image), SONARMAP_INVALID_ARGUMENT, NULL,
                 "NULL");
    CHECK_STATUS(sonarmap_engine_push_prior(NULL, 0.0, pose), SONARMAP_INVALID_ARGUMENT, NULL,
                 "NULL");
    CHECK_STATUS(sonarmap_engine_push_depth(NULL, 0.0, 1.0), SONARMAP_INVALID_ARGUMENT, NULL,
                 "NULL");
    CHECK_STATUS(sonarmap_engine_push_gyro(NULL, 0.0, rate), SONARMAP_INVALID_ARGUMENT, NULL,
                 "NULL");
    CHECK_STATUS(sonarmap_engine_current_pose(NULL, pose), SONARMAP_INVALID_ARGUMENT, NULL, "NULL");
    CHECK_STATUS(sonarmap_engine_trajectory(NULL, NULL, NULL, 0, &count), SONARMAP_INVALID_ARGUMENT,
                 NULL, "NULL");
    CHECK_STATUS(sonarmap_engine_finish(NULL), SONARMAP_INVALID_ARGUMENT, NULL, "NULL");
    CHECK_STATUS(sonarmap_engine_reset(NULL), SONARMAP_INVALID_ARGUMENT, NULL, "NULL");
    CHECK_STATUS(sonarmap_engine_save(NULL, "/tmp"), SONARMAP_INVALID_ARGUMENT, NULL, "NULL");
    CHECK_STATUS(sonarmap_engine_extract_mesh(NULL, &mesh), SONARMAP_INVALID_ARGUMENT, NULL,
                 "NULL");
    CHECK_STATUS(sonarmap_mesh_vertex_count(NULL, &count), SONARMAP_INVALID_ARGUMENT, NULL, "NULL");
    CHECK_STATUS(sonarmap_mesh_vertices(NULL, &xyz), SONARMAP_INVALID_ARGUMENT, NULL, "NULL");
    CHECK(sonarmap_mesh_last_error(NULL)[0] != '\0');
}

static void TestCreation(const char* scratch) {
    sonarmap_config config;
    sonarmap_engine engine = (sonarmap_engine)1; /* must be reset to NULL on failure */
    char path[512];
    CHECK_STATUS(sonarmap_engine_create(NULL, &engine), SONARMAP_INVALID_ARGUMENT, NULL,
                 "config is NULL");
    CHECK(engine == NULL);
    memset(&config, 0, sizeof(config)); /* no sonarmap_config_init */
    CHECK_STATUS(sonarmap_engine_create(&config, &engine), SONARMAP_INVALID_ARGUMENT, NULL,
                 "sonarmap_config_init");
    sonarmap_config_init(&config);
    config.voxel_size_m = 5.0;
    CHECK_STATUS(sonarmap_engine_create(&config, &engine), SONARMAP_INVALID_ARGUMENT, NULL,
                 "voxel");
    sonarmap_config_init(&config);
    CHECK(config.sensor.beam_width_horizontal_deg == 0.6);
    CHECK(config.sensor.beam_width_vertical_deg == 2.4);
    config.sensor.beam_width_vertical_deg = NAN;
    CHECK_STATUS(sonarmap_engine_create(&config, &engine), SONARMAP_INVALID_ARGUMENT, NULL,
                 "beam_width_vertical_deg");
    CHECK(engine == NULL);
    sonarmap_config_init(&config);
    config.T_sonar_camera[0] = NAN;
    CHECK_STATUS(sonarmap_engine_create(&config, &engine), SONARMAP_INVALID_ARGUMENT, NULL,
                 "T_sonar_camera");
    snprintf(path, sizeof(path), "%s/does_not_exist.yaml", scratch);
    CHECK_STATUS(sonarmap_engine_create_from_file(path, &engine), SONARMAP_NOT_FOUND, NULL,
                 "does_not_exist.yaml");
    CHECK(engine == NULL);
    sonarmap_config_init(&config);
    config.odometry_config_path = path;
    CHECK_STATUS(sonarmap_engine_create(&config, &engine), SONARMAP_NOT_FOUND, NULL,
                 "does_not_exist.yaml");

    /* A config file that exists, with a bad key, then a good one. */
    {
        FILE* file;
        snprintf(path, sizeof(path), "%s/pipeline.yaml", scratch);
        file = fopen(path, "w");
        CHECK(file != NULL);
        if (file == NULL) return;
        fputs("mode: fusion\nvoxels: 0.2\n", file);
        fclose(file);
        CHECK_STATUS(sonarmap_engine_create_from_file(path, &engine), SONARMAP_PARSE_ERROR, NULL,
                     "voxels");
        file = fopen(path, "w");
        fputs("mode: fusion\nvoxel_size_m: 0.2\nloops: false\n", file);
        fclose(file);
        CHECK_STATUS(sonarmap_engine_create_from_file(path, &engine), SONARMAP_OK, NULL, NULL);
        CHECK(engine != NULL);
        sonarmap_engine_release(engine);
    }
}

static void Logged(sonarmap_log_level level, const char* message, void* user) {
    (void)level;
    if (strstr(message, "no range image") != NULL) ++*(int*)user;
}

static void TestStream(const char* scratch) {
    sonarmap_config config;
    sonarmap_engine engine = NULL;
    sonarmap_range_image image;
    sonarmap_mesh mesh = NULL;
    double pose[7], small_stamps[2], small_poses[14];
    double* stamps;
    double* poses;
    size_t count = 0, vertices = 0, triangles = 0, i;
    const float* xyz = NULL;
    const int32_t* indices = NULL;
    int warnings = 0;
    char path[512];
    float points[6] = {5, 0, 0, 5, 1, 0};
    double rate[3] = {0, 0, 0};

    sonarmap_config_init(&config);
    config.voxel_size_m = 0.2;
    CHECK_STATUS(sonarmap_engine_create(&config, &engine), SONARMAP_OK, NULL, NULL);
    if (engine == NULL) return;
    CHECK_STATUS(sonarmap_engine_set_log_callback(engine, Logged, &warnings), SONARMAP_OK, engine,
                 NULL);

    /* Out of order: nothing to ask before a scan. */
    CHECK_STATUS(sonarmap_engine_current_pose(engine, pose), SONARMAP_WRONG_STATE, engine,
                 "no scan");
    CHECK_STATUS(sonarmap_engine_finish(engine), SONARMAP_WRONG_STATE, engine, "no scan");
    CHECK_STATUS(sonarmap_engine_save(engine, scratch), SONARMAP_WRONG_STATE, engine, "no scan");
    CHECK_STATUS(sonarmap_engine_trajectory(engine, NULL, NULL, 0, &count), SONARMAP_OK, engine,
                 NULL);
    CHECK(count == 0);

    /* Wrong sizes and NaN data, each rejected without changing the engine. */
    WallImage(5.0, 0.0, &image);
    image.width = 128;
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_INVALID_ARGUMENT,
                 engine, "128 x 64");
    WallImage(5.0, 0.0, &image);
    image.range_count = 100;
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_INVALID_ARGUMENT,
                 engine, "range_count 100");
    WallImage(5.0, 0.0, &image);
    image.fov_horizontal_deg = 40.0;
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_INVALID_ARGUMENT,
                 engine, "deg");
    WallImage(5.0, 0.0, &image);
    image.range_m = NULL;
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_INVALID_ARGUMENT,
                 engine, "NULL");
    image.struct_size = 0;
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, NULL), SONARMAP_INVALID_ARGUMENT, engine,
                 "NULL");
    WallImage(5.0, 0.0, &image);
    ranges[10] = NAN;
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_INVALID_ARGUMENT,
                 engine, "pixel (10, 0)");
    WallImage(5.0, NAN, &image);
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_INVALID_ARGUMENT,
                 engine, "stamp");
    pose[0] = NAN;
    pose[1] = pose[2] = pose[3] = pose[4] = pose[5] = 0.0;
    pose[6] = 1.0;
    CHECK_STATUS(sonarmap_engine_push_prior(engine, 0.0, pose), SONARMAP_INVALID_ARGUMENT, engine,
                 "prior pose");
    CHECK_STATUS(sonarmap_engine_push_prior(engine, 0.0, NULL), SONARMAP_INVALID_ARGUMENT, engine,
                 "NULL");
    CHECK_STATUS(sonarmap_engine_push_depth(engine, 0.0, NAN), SONARMAP_INVALID_ARGUMENT, engine,
                 "depth");
    CHECK_STATUS(sonarmap_engine_push_depth(engine, 0.0, 1e308), SONARMAP_INVALID_ARGUMENT, engine,
                 "m is no depth");
    CHECK_STATUS(sonarmap_engine_push_gyro(engine, 0.0, NULL), SONARMAP_INVALID_ARGUMENT, engine,
                 "NULL");
    rate[1] = NAN;
    CHECK_STATUS(sonarmap_engine_push_gyro(engine, 0.0, rate), SONARMAP_INVALID_ARGUMENT, engine,
                 "the rate is not finite");
    rate[1] = 1e20;
    CHECK_STATUS(sonarmap_engine_push_gyro(engine, 0.0, rate), SONARMAP_INVALID_ARGUMENT, engine,
                 "y rate 1e+20 rad/s is beyond any gyro");
    rate[1] = 0.0;
    CHECK_STATUS(sonarmap_engine_push_gyro(engine, NAN, rate), SONARMAP_INVALID_ARGUMENT, engine,
                 "stamp");
    CHECK_STATUS(sonarmap_engine_push_gyro(engine, -0.1, rate), SONARMAP_OK, engine, NULL);
    CHECK_STATUS(sonarmap_engine_push_gyro(engine, -0.1, rate), SONARMAP_INVALID_ARGUMENT, engine,
                 "not after the previous");
    CHECK_STATUS(sonarmap_engine_push_points(engine, 0.0, NULL, 2), SONARMAP_INVALID_ARGUMENT,
                 engine, "NULL");
    CHECK_STATUS(sonarmap_engine_push_points(engine, 0.0, points, 0), SONARMAP_INVALID_ARGUMENT,
                 engine, "empty");
    CHECK_STATUS(sonarmap_engine_scan_count(engine, &count), SONARMAP_OK, engine, NULL);
    CHECK(count == 0);

    /* A short dive: the sonar approaches the wall 5 cm a scan at 5 Hz. */
    for (i = 0; i < 20; ++i) {
        WallImage(6.0 - 0.05 * (double)i, 0.2 * (double)i, &image);
        CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_OK, engine, NULL);
    }
    WallImage(5.0, 1.0, &image); /* before the last scan's stamp */
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_INVALID_ARGUMENT,
                 engine, "scan 20");
    CHECK_STATUS(sonarmap_engine_push_points(engine, 4.0, points, 2), SONARMAP_OK, engine, NULL);
    CHECK(warnings == 1);
    CHECK_STATUS(sonarmap_engine_current_pose(engine, pose), SONARMAP_OK, engine, NULL);
    CHECK(isfinite(pose[0]) && fabs(pose[3] * pose[3] + pose[4] * pose[4] + pose[5] * pose[5] +
                                    pose[6] * pose[6] - 1.0) < 1e-9);

    /* The trajectory: size query, too small, then the whole. */
    CHECK_STATUS(sonarmap_engine_trajectory(engine, NULL, NULL, 0, &count), SONARMAP_OK, engine,
                 NULL);
    CHECK(count == 21);
    CHECK_STATUS(sonarmap_engine_trajectory(engine, small_stamps, small_poses, 2, &count),
                 SONARMAP_BUFFER_TOO_SMALL, engine, "capacity 2");
    CHECK(count == 21);
    CHECK_STATUS(sonarmap_engine_trajectory(engine, NULL, NULL, 21, &count),
                 SONARMAP_INVALID_ARGUMENT, engine, "NULL");
    stamps = (double*)malloc(count * sizeof(double));
    poses = (double*)malloc(count * 7 * sizeof(double));
    CHECK_STATUS(sonarmap_engine_trajectory(engine, stamps, poses, count, &count), SONARMAP_OK,
                 engine, NULL);
    CHECK(stamps[0] == 0.0 && stamps[19] == 0.2 * 19.0 && stamps[20] == 4.0);
    CHECK(memcmp(poses + 7 * 20, pose, sizeof(pose)) == 0); /* the current pose is the last */
    free(stamps);
    free(poses);

    /* Finish, then pushes are out of order. */
    CHECK_STATUS(sonarmap_engine_finish(engine), SONARMAP_OK, engine, NULL);
    CHECK_STATUS(sonarmap_engine_finish(engine), SONARMAP_WRONG_STATE, engine, "already");
    WallImage(5.0, 10.0, &image);
    CHECK_STATUS(sonarmap_engine_push_range_image(engine, &image), SONARMAP_WRONG_STATE, engine,
                 "after Finish");
    pose[0] = 0.0;
    CHECK_STATUS(sonarmap_engine_push_prior(engine, 11.0, pose), SONARMAP_WRONG_STATE, engine,
                 "after finish");

    /* The mesh: a library-owned handle that outlives the engine. */
    CHECK_STATUS(sonarmap_engine_extract_mesh(engine, &mesh), SONARMAP_OK, engine, NULL);
    snprintf(path, sizeof(path), "%s/c_api_out", scratch);
    CHECK_STATUS(sonarmap_engine_save(engine, path), SONARMAP_OK, engine, NULL);
    snprintf(path, sizeof(path), "%s/c_api_map.vdb", scratch);
    CHECK_STATUS(sonarmap_engine_save_map(engine, path), SONARMAP_OK, engine, NULL);
    snprintf(path, sizeof(path), "%s/c_api_trajectory.tum", scratch);
    CHECK_STATUS(sonarmap_engine_save_trajectory(engine, path), SONARMAP_OK, engine, NULL);
    CHECK_STATUS(sonarmap_engine_reset(engine), SONARMAP_OK, engine, NULL);
    CHECK_STATUS(sonarmap_engine_scan_count(engine, &count), SONARMAP_OK, engine, NULL);
    CHECK(count == 0);
    sonarmap_engine_release(engine);

    CHECK_STATUS(sonarmap_mesh_vertex_count(mesh, &vertices), SONARMAP_OK, NULL, NULL);
    CHECK_STATUS(sonarmap_mesh_triangle_count(mesh, &triangles), SONARMAP_OK, NULL, NULL);
    CHECK(vertices > 0 && triangles > 0);
    CHECK(sonarmap_mesh_vertices(mesh, &xyz) == SONARMAP_OK && xyz != NULL);
    CHECK(sonarmap_mesh_triangles(mesh, &indices) == SONARMAP_OK && indices != NULL);
    for (i = 0; i < triangles * 3 && indices != NULL; ++i) {
        CHECK(indices[i] >= 0 && (size_t)indices[i] < vertices);
        if (failures > 0) break;
    }
    CHECK(sonarmap_mesh_vertices(mesh, NULL) == SONARMAP_INVALID_ARGUMENT);
    CHECK(sonarmap_mesh_last_error(mesh)[0] != '\0');
    snprintf(path, sizeof(path), "%s/c_api_mesh.xyz", scratch);
    CHECK(sonarmap_mesh_save(mesh, path) == SONARMAP_INVALID_ARGUMENT);
    snprintf(path, sizeof(path), "%s/c_api_mesh.ply", scratch);
    CHECK(sonarmap_mesh_save(mesh, path) == SONARMAP_OK);
    sonarmap_mesh_release(mesh);
}

int main(int argc, char** argv) {
    const char* scratch = argc > 1 ? argv[1] : "/tmp";
    TestVersionAndStatusStrings();
    TestNullHandles();
    TestCreation(scratch);
    TestStream(scratch);
    if (failures > 0) {
        fprintf(stderr, "c_api_test: %d checks failed\n", failures);
        return 1;
    }
    printf("c_api_test: all checks passed\n");
    return 0;
}
