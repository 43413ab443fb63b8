/* Streams a sonarmap dataset folder through the C API as a vehicle would (VIO poses up to each
 * scan's stamp, then the scan), finishes the map and saves it with a mesh. The trajectory
 * equals `sonarmap map DATASET` (sonar mode, depth off) to 1e-6 m.
 *
 *     stream_dataset DATASET OUT_DIR [VOXEL_M]
 *
 * C11; reads the 16-bit range PNGs with libpng. dataset.yaml is read flatly (the few fields
 * needed), not with a YAML parser. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sonarmap/sonarmap.h"

#define MAX_PATH 4096

typedef struct {
    double range_scale_m;
    double T_sonar_camera[16]; /* row-major 4 x 4 */
    int has_extrinsic;
} DatasetInfo;

static int Fail(sonarmap_engine engine, sonarmap_status status, const char* what) {
    fprintf(stderr, "stream_dataset: %s: %s: %s\n", what, sonarmap_status_string(status),
            sonarmap_engine_last_error(engine));
    return 1;
}

static int ReadInfo(const char* dataset, DatasetInfo* info) {
    char path[MAX_PATH], line[1024];
    FILE* file;
    snprintf(path, sizeof(path), "%s/dataset.yaml", dataset);
    file = fopen(path, "r");
    if (file == NULL) return 0;
    info->range_scale_m = 50.0 / 65536.0;
    info->has_extrinsic = 0;
    while (fgets(line, sizeof(line), file) != NULL) {
        const char* extrinsic = strstr(line, "T_sonar_camera: [");
        double value;
        if (sscanf(line, " range_scale_m: %lf", &value) == 1) info->range_scale_m = value;
        if (extrinsic != NULL) {
            const char* p = extrinsic + strlen("T_sonar_camera: [");
            int i;
            for (i = 0; i < 16; ++i) {
                char* end;
                info->T_sonar_camera[i] = strtod(p, &end);
                if (end == p) break;
                p = end + 1; /* the comma */
            }
            info->has_extrinsic = i == 16;
        }
    }
    fclose(file);
    return 1;
}

/* A row-major rigid 4 x 4 -> [tx ty tz qx qy qz qw]. */
static void MatrixToPose(const double m[16], double pose[7]) {
    const double trace = m[0] + m[5] + m[10];
    double q[4]; /* x y z w */
    if (trace > 0.0) {
        const double s = 2.0 * sqrt(trace + 1.0);
        q[0] = (m[9] - m[6]) / s;
        q[1] = (m[2] - m[8]) / s;
        q[2] = (m[4] - m[1]) / s;
        q[3] = 0.25 * s;
    } else if (m[0] > m[5] && m[0] > m[10]) {
        const double s = 2.0 * sqrt(1.0 + m[0] - m[5] - m[10]);
        q[0] = 0.25 * s;
        q[1] = (m[1] + m[4]) / s;
        q[2] = (m[2] + m[8]) / s;
        q[3] = (m[9] - m[6]) / s;
    } else if (m[5] > m[10]) {
        const double s = 2.0 * sqrt(1.0 + m[5] - m[0] - m[10]);
        q[0] = (m[1] + m[4]) / s;
        q[1] = 0.25 * s;
        q[2] = (m[6] + m[9]) / s;
        q[3] = (m[2] - m[8]) / s;
    } else {
        const double s = 2.0 * sqrt(1.0 + m[10] - m[0] - m[5]);
        q[0] = (m[2] + m[8]) / s;
        q[1] = (m[6] + m[9]) / s;
        q[2] = 0.25 * s;
        q[3] = (m[4] - m[1]) / s;
    }
    pose[0] = m[3];
    pose[1] = m[7];
    pose[2] = m[11];
    memcpy(pose + 3, q, sizeof(q));
}

/* A 16-bit greyscale PNG of width x height into ranges (metres). */
static int ReadRangePng(const char* path, int width, int height, double scale, float* ranges) {
    FILE* file = fopen(path, "rb");
    png_structp png;
    png_infop info;
    png_bytep row;
    int y, x, ok = 0;
    if (file == NULL) return 0;
    png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    info = png != NULL ? png_create_info_struct(png) : NULL;
    row = (png_bytep)malloc((size_t)width * 2);
    if (png == NULL || info == NULL || row == NULL || setjmp(png_jmpbuf(png))) goto done;
    png_init_io(png, file);
    png_read_info(png, info);
    if ((int)png_get_image_width(png, info) != width ||
        (int)png_get_image_height(png, info) != height || png_get_bit_depth(png, info) != 16 ||
        png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY) {
        goto done;
    }
    for (y = 0; y < height; ++y) {
        png_read_row(png, row, NULL);
        for (x = 0; x < width; ++x) {
            const unsigned raw = ((unsigned)row[2 * x] << 8) | row[2 * x + 1]; /* big-endian */
            ranges[y * width + x] = (float)(raw * scale);
        }
    }
    ok = 1;
done:
    png_destroy_read_struct(png != NULL ? &png : NULL, info != NULL ? &info : NULL, NULL);
    free(row);
    fclose(file);
    return ok;
}

typedef struct {
    FILE* file;
    int has_next;
    double stamp_s;
    double pose[7];
} PriorReader;

static void NextPrior(PriorReader* reader) {
    char line[512];
    reader->has_next = 0;
    while (reader->file != NULL && fgets(line, sizeof(line), reader->file) != NULL) {
        double* p = reader->pose;
        if (line[0] == '#') continue;
        if (sscanf(line, "%lf %lf %lf %lf %lf %lf %lf %lf", &reader->stamp_s, &p[0], &p[1], &p[2],
                   &p[3], &p[4], &p[5], &p[6]) == 8) {
            reader->has_next = 1;
            return;
        }
    }
}

int main(int argc, char** argv) {
    const char* dataset;
    const char* out_dir;
    char path[MAX_PATH], line[1024], file_name[512];
    DatasetInfo info;
    sonarmap_config config;
    sonarmap_engine engine = NULL;
    sonarmap_range_image image;
    sonarmap_mesh mesh = NULL;
    sonarmap_status status;
    PriorReader priors = {NULL, 0, 0.0, {0}};
    double last_pushed_prior_s = -INFINITY;
    FILE* index;
    float* ranges;
    size_t scans = 0, vertices = 0, triangles = 0;
    int index_value, pushed_any_prior = 0;
    double stamp_s;

    if (argc < 3) {
        fprintf(stderr, "usage: stream_dataset DATASET OUT_DIR [VOXEL_M]\n");
        return 2;
    }
    dataset = argv[1];
    out_dir = argv[2];
    if (!ReadInfo(dataset, &info)) {
        fprintf(stderr, "stream_dataset: %s/dataset.yaml: cannot read\n", dataset);
        return 1;
    }
    sonarmap_config_init(&config);
    if (argc > 3) config.voxel_size_m = atof(argv[3]);
    if (info.has_extrinsic) MatrixToPose(info.T_sonar_camera, config.T_sonar_camera);
    status = sonarmap_engine_create(&config, &engine);
    if (status != SONARMAP_OK) return Fail(NULL, status, "create");

    snprintf(path, sizeof(path), "%s/prior_odometry.tum", dataset);
    priors.file = fopen(path, "r"); /* optional */
    NextPrior(&priors);
    ranges = (float*)malloc(sizeof(float) * (size_t)config.sensor.width * config.sensor.height);
    snprintf(path, sizeof(path), "%s/scans/index.csv", dataset);
    index = fopen(path, "r");
    if (index == NULL || ranges == NULL || fgets(line, sizeof(line), index) == NULL) {
        fprintf(stderr, "stream_dataset: %s: cannot read\n", path);
        return 1;
    }
    while (fgets(line, sizeof(line), index) != NULL) {
        if (sscanf(line, "%d,%lf,%511s", &index_value, &stamp_s, file_name) != 3) continue;
        /* Up to and including the first VIO sample at or after the scan. */
        while (priors.has_next && (!pushed_any_prior || last_pushed_prior_s < stamp_s)) {
            status = sonarmap_engine_push_prior(engine, priors.stamp_s, priors.pose);
            if (status != SONARMAP_OK) return Fail(engine, status, "prior");
            last_pushed_prior_s = priors.stamp_s;
            pushed_any_prior = 1;
            NextPrior(&priors);
        }
        snprintf(path, sizeof(path), "%s/%s", dataset, file_name);
        if (!ReadRangePng(path, config.sensor.width, config.sensor.height, info.range_scale_m,
                          ranges)) {
            fprintf(stderr, "stream_dataset: %s: not a %d x %d 16-bit PNG\n", path,
                    config.sensor.width, config.sensor.height);
            return 1;
        }
        sonarmap_range_image_init(&image);
        image.stamp_s = stamp_s;
        image.width = config.sensor.width;
        image.height = config.sensor.height;
        image.fov_horizontal_deg = config.sensor.fov_horizontal_deg;
        image.fov_vertical_deg = config.sensor.fov_vertical_deg;
        image.range_m = ranges;
        image.range_count = (size_t)image.width * image.height;
        status = sonarmap_engine_push_range_image(engine, &image);
        if (status != SONARMAP_OK) return Fail(engine, status, file_name);
        ++scans;
    }
    fclose(index);
    if (priors.file != NULL) fclose(priors.file);
    free(ranges);

    if ((status = sonarmap_engine_finish(engine)) != SONARMAP_OK) {
        return Fail(engine, status, "finish");
    }
    if ((status = sonarmap_engine_save(engine, out_dir)) != SONARMAP_OK) {
        return Fail(engine, status, "save");
    }
    if ((status = sonarmap_engine_extract_mesh(engine, &mesh)) != SONARMAP_OK) {
        return Fail(engine, status, "mesh");
    }
    sonarmap_mesh_vertex_count(mesh, &vertices);
    sonarmap_mesh_triangle_count(mesh, &triangles);
    snprintf(path, sizeof(path), "%s/mesh.stl", out_dir);
    status = sonarmap_mesh_save(mesh, path);
    sonarmap_mesh_release(mesh);
    sonarmap_engine_release(engine);
    if (status != SONARMAP_OK) return Fail(NULL, status, "mesh save");
    printf("sonarmap %s: %zu scans, mesh of %zu vertices and %zu triangles in %s\n",
           sonarmap_version(), scans, vertices, triangles, out_dir);
    return 0;
}
