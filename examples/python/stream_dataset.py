#!/usr/bin/env python3
"""Streams a sonarmap dataset folder through the C API (ctypes, standard library only) the way
a vehicle would: VIO poses and depth up to each scan's stamp, then the scan; then finishes the
map and saves it. The trajectory equals `sonarmap map DATASET` (same mode) to 1e-6 m.

    stream_dataset.py LIBSONARMAP_C DATASET OUT_DIR [--mode sonar|fusion] [--depth]
                      [--voxel-m V]
"""
import argparse
import ctypes as C
import math
import os
import re
import struct
import sys
import zlib


class Sensor(C.Structure):
    _fields_ = [("width", C.c_int32), ("height", C.c_int32),
                ("fov_horizontal_deg", C.c_double), ("fov_vertical_deg", C.c_double),
                ("range_min_m", C.c_double), ("range_max_m", C.c_double),
                ("rate_hz", C.c_double), ("beam_width_horizontal_deg", C.c_double),
                ("beam_width_vertical_deg", C.c_double)]


class Config(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("mode", C.c_int), ("depth", C.c_int32),
                ("loops", C.c_int32), ("volume", C.c_int32), ("voxel_size_m", C.c_double),
                ("z_surface_m", C.c_double), ("T_sonar_camera", C.c_double * 7),
                ("sensor", Sensor), ("odometry_config_path", C.c_char_p)]


class RangeImage(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("stamp_s", C.c_double), ("width", C.c_int32),
                ("height", C.c_int32), ("fov_horizontal_deg", C.c_double),
                ("fov_vertical_deg", C.c_double), ("range_m", C.POINTER(C.c_float)),
                ("range_count", C.c_size_t)]


def load_library(path):
    lib = C.CDLL(path)
    engine_p, mesh_p = C.c_void_p, C.c_void_p
    signatures = {
        "sonarmap_version": (C.c_char_p, []),
        "sonarmap_status_string": (C.c_char_p, [C.c_int]),
        "sonarmap_config_init": (None, [C.POINTER(Config)]),
        "sonarmap_range_image_init": (None, [C.POINTER(RangeImage)]),
        "sonarmap_engine_create": (C.c_int, [C.POINTER(Config), C.POINTER(engine_p)]),
        "sonarmap_engine_release": (None, [engine_p]),
        "sonarmap_engine_last_error": (C.c_char_p, [engine_p]),
        "sonarmap_engine_push_prior": (C.c_int, [engine_p, C.c_double, C.c_double * 7]),
        "sonarmap_engine_push_depth": (C.c_int, [engine_p, C.c_double, C.c_double]),
        "sonarmap_engine_push_gyro": (C.c_int, [engine_p, C.c_double, C.c_double * 3]),
        "sonarmap_engine_push_range_image": (C.c_int, [engine_p, C.POINTER(RangeImage)]),
        "sonarmap_engine_finish": (C.c_int, [engine_p]),
        "sonarmap_engine_save": (C.c_int, [engine_p, C.c_char_p]),
        "sonarmap_engine_trajectory": (C.c_int, [engine_p, C.POINTER(C.c_double),
                                                 C.POINTER(C.c_double), C.c_size_t,
                                                 C.POINTER(C.c_size_t)]),
        "sonarmap_engine_extract_mesh": (C.c_int, [engine_p, C.POINTER(mesh_p)]),
        "sonarmap_mesh_vertex_count": (C.c_int, [mesh_p, C.POINTER(C.c_size_t)]),
        "sonarmap_mesh_triangle_count": (C.c_int, [mesh_p, C.POINTER(C.c_size_t)]),
        "sonarmap_mesh_save": (C.c_int, [mesh_p, C.c_char_p]),
        "sonarmap_mesh_release": (None, [mesh_p]),
    }
    for name, (restype, argtypes) in signatures.items():
        function = getattr(lib, name)
        function.restype, function.argtypes = restype, argtypes
    return lib


class SonarmapError(RuntimeError):
    pass


def check(lib, status, engine, what):
    if status != 0:
        raise SonarmapError("%s: %s: %s" % (what, lib.sonarmap_status_string(status).decode(),
                                            lib.sonarmap_engine_last_error(engine).decode()))


def read_png16(path):
    """The pixels of a 16-bit greyscale, non-interlaced PNG (what datasets hold), row-major."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(path + ": not a PNG")
    pos, idat, width, height = 8, [], 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 16 or colour != 0 or interlace != 0:
                raise ValueError(path + ": expected a 16-bit greyscale PNG")
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        pos += 12 + length
    raw = zlib.decompress(b"".join(idat))
    bpp, stride = 2, width * 2
    rows, previous = [], bytearray(stride)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        for i in range(stride):  # PNG filters (RFC 2083, 6.3)
            a = line[i - bpp] if i >= bpp else 0
            b = previous[i]
            c = previous[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 0xFF
            elif kind == 2:
                line[i] = (line[i] + b) & 0xFF
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 0xFF
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                predictor = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + predictor) & 0xFF
        rows.append(line)
        previous = line
    values = []
    for line in rows:
        values.extend(struct.unpack(">%dH" % width, bytes(line)))
    return width, height, values


def matrix_to_pose(m):
    """A row-major 4 x 4 rigid transform -> [tx, ty, tz, qx, qy, qz, qw]."""
    r = [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]]
    trace = r[0][0] + r[1][1] + r[2][2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s, s / 4]
    else:
        i = max(range(3), key=lambda k: r[k][k])
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + r[i][i] - r[j][j] - r[k][k])
        q = [0.0, 0.0, 0.0, (r[k][j] - r[j][k]) / s]
        q[i], q[j], q[k] = s / 4, (r[j][i] + r[i][j]) / s, (r[k][i] + r[i][k]) / s
    return [m[3], m[7], m[11]] + q


def read_dataset_yaml(path):
    """The few fields of dataset.yaml the stream needs (a flat reading, not a YAML parser)."""
    text = open(path).read()
    info = {}
    for key in ("width", "height", "fov_horizontal_deg", "fov_vertical_deg", "range_min_m",
                "range_max_m", "range_scale_m", "rate_hz", "z_surface_m",
                "beam_width_horizontal_deg", "beam_width_vertical_deg"):
        match = re.search(r"^\s+%s:\s*([-+0-9.eE]+)\s*$" % key, text, re.M)
        if match:
            info[key] = float(match.group(1))
    match = re.search(r"T_sonar_camera:\s*\[([^\]]*)\]", text)
    if match:
        info["T_sonar_camera"] = matrix_to_pose([float(v) for v in match.group(1).split(",")])
    info["prior"] = re.search(r"^prior_odometry:", text, re.M) is not None
    info["depth"] = re.search(r"^depth:", text, re.M) is not None
    info["gyro"] = re.search(r"^gyro:", text, re.M) is not None
    match = re.search(r"T_sonar_gyro:\s*\[([^\]]*)\]", text)
    m = [float(v) for v in match.group(1).split(",")] if match else [1, 0, 0, 0, 0, 1, 0, 0,
                                                                      0, 0, 1, 0, 0, 0, 0, 1]
    info["R_sonar_gyro"] = [m[0:3], m[4:7], m[8:11]]
    return info


def read_rows(path, separator):
    rows = []
    for line in open(path):
        line = line.strip()
        if line and not line.startswith("#") and not line[0].isalpha():
            rows.append([float(v) if i < 8 else v for i, v in enumerate(line.split(separator))])
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("library")
    parser.add_argument("dataset")
    parser.add_argument("out_dir")
    parser.add_argument("--mode", choices=["sonar", "fusion"], default="sonar")
    parser.add_argument("--depth", action="store_true")
    parser.add_argument("--voxel-m", type=float, default=0.10)
    args = parser.parse_args()

    lib = load_library(args.library)
    info = read_dataset_yaml(os.path.join(args.dataset, "dataset.yaml"))
    config = Config()
    lib.sonarmap_config_init(C.byref(config))
    config.mode = 1 if args.mode == "fusion" else 0
    config.depth = 1 if args.depth else 0
    config.voxel_size_m = args.voxel_m
    config.z_surface_m = info.get("z_surface_m", 0.0)
    for i, v in enumerate(info.get("T_sonar_camera", [0, 0, 0, 0, 0, 0, 1])):
        config.T_sonar_camera[i] = v
    for key in ("width", "height"):
        setattr(config.sensor, key, int(info[key]))
    for key in ("fov_horizontal_deg", "fov_vertical_deg", "range_min_m", "range_max_m",
                "rate_hz"):
        setattr(config.sensor, key, info[key])
    for key in ("beam_width_horizontal_deg", "beam_width_vertical_deg"):  # optional in the yaml
        if key in info:
            setattr(config.sensor, key, info[key])
    engine = C.c_void_p()
    check(lib, lib.sonarmap_engine_create(C.byref(config), C.byref(engine)), None, "create")
    try:
        priors = read_rows(os.path.join(args.dataset, "prior_odometry.tum"), " ") \
            if info["prior"] else []
        depth = read_rows(os.path.join(args.dataset, "depth.csv"), ",") \
            if info["depth"] and args.depth else []
        # The gyro turns the VIO's gaps (fusion; prior.gyro_in_vio_gaps), as in `sonarmap map`.
        gyro = read_rows(os.path.join(args.dataset, "gyro.csv"), ",") \
            if info["gyro"] and args.mode == "fusion" else []
        R = info["R_sonar_gyro"]
        scans = [line.strip().split(",") for line in
                 open(os.path.join(args.dataset, "scans", "index.csv")).readlines()[1:]]
        scale = info["range_scale_m"]
        next_prior = next_depth = next_gyro = 0
        image = RangeImage()
        for _, stamp, file in scans:
            stamp = float(stamp)
            # Up to and including the first sample at or after the scan (engine/dataset_run.hpp).
            while next_prior < len(priors) and (next_prior == 0 or
                                                priors[next_prior - 1][0] < stamp):
                p = priors[next_prior]
                check(lib, lib.sonarmap_engine_push_prior(engine, p[0], (C.c_double * 7)(*p[1:8])),
                      engine, "prior")
                next_prior += 1
            while next_depth < len(depth) and (next_depth == 0 or
                                               depth[next_depth - 1][0] < stamp):
                d = depth[next_depth]
                check(lib, lib.sonarmap_engine_push_depth(engine, d[0], d[1]), engine, "depth")
                next_depth += 1
            while next_gyro < len(gyro) and (next_gyro == 0 or gyro[next_gyro - 1][0] < stamp):
                g = gyro[next_gyro]
                rate = [sum(R[i][j] * g[1 + j] for j in range(3)) for i in range(3)]
                check(lib, lib.sonarmap_engine_push_gyro(engine, g[0], (C.c_double * 3)(*rate)),
                      engine, "gyro")
                next_gyro += 1
            width, height, values = read_png16(os.path.join(args.dataset, file))
            ranges = (C.c_float * (width * height))(*[v * scale for v in values])
            lib.sonarmap_range_image_init(C.byref(image))
            image.stamp_s, image.width, image.height = stamp, width, height
            image.fov_horizontal_deg = config.sensor.fov_horizontal_deg
            image.fov_vertical_deg = config.sensor.fov_vertical_deg
            image.range_m, image.range_count = ranges, width * height
            check(lib, lib.sonarmap_engine_push_range_image(engine, C.byref(image)), engine,
                  file)
        check(lib, lib.sonarmap_engine_finish(engine), engine, "finish")
        check(lib, lib.sonarmap_engine_save(engine, args.out_dir.encode()), engine, "save")
        count = C.c_size_t()
        check(lib, lib.sonarmap_engine_trajectory(engine, None, None, 0, C.byref(count)),
              engine, "trajectory")
        mesh = C.c_void_p()
        check(lib, lib.sonarmap_engine_extract_mesh(engine, C.byref(mesh)), engine, "mesh")
        try:
            vertices, triangles = C.c_size_t(), C.c_size_t()
            lib.sonarmap_mesh_vertex_count(mesh, C.byref(vertices))
            lib.sonarmap_mesh_triangle_count(mesh, C.byref(triangles))
            check(lib, lib.sonarmap_mesh_save(mesh, os.path.join(args.out_dir, "mesh.obj")
                                              .encode()), None, "mesh save")
        finally:
            lib.sonarmap_mesh_release(mesh)
        print("sonarmap %s: %d scans, %d poses, mesh of %d vertices and %d triangles in %s" %
              (lib.sonarmap_version().decode(), len(scans), count.value, vertices.value,
               triangles.value, args.out_dir))
    finally:
        lib.sonarmap_engine_release(engine)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (SonarmapError, OSError, ValueError) as e:
        print("stream_dataset.py: %s" % e, file=sys.stderr)
        sys.exit(1)
