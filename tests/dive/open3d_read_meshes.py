#!/usr/bin/env python3
"""Opens sonarmap's meshes with a third-party reader, Open3D (Debian's python3-open3d).

usage: open3d_read_meshes.py REPORT_JSON MAP_MESH_PLY MESH_DIR

The vertex and triangle counts `sonarmap map` reports (report.json) must be what
open3d.io.read_triangle_mesh finds in the map's mesh.ply and in the binary PLY, ASCII PLY,
OBJ and STL that write_meshes wrote into MESH_DIR; the PLY's per-vertex confidence must be
there too (Open3D's tensor reader keeps custom properties). Exits 77 (ctest SKIP_RETURN_CODE)
when open3d cannot be imported.
"""
import json
import sys


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    report_path, map_mesh, mesh_dir = sys.argv[1:]
    try:
        import open3d as o3d
    except ImportError as error:
        print(f"SKIP: open3d is not importable by {sys.executable} ({error}); "
              "install python3-open3d (scripts/install-deps.sh)")
        return 77
    with open(report_path, encoding="utf-8") as f:
        report = json.load(f)
    vertices, triangles = report["mesh_vertices"], report["mesh_triangles"]
    if triangles == 0:
        print(f"FAIL: {report_path} reports an empty mesh; nothing to compare")
        return 1
    failures = 0
    files = [map_mesh] + [f"{mesh_dir}/{name}" for name in
                          ("mesh_binary.ply", "mesh_ascii.ply", "mesh.obj", "mesh.stl")]
    for path in files:
        mesh = o3d.io.read_triangle_mesh(path)
        got_v, got_t = len(mesh.vertices), len(mesh.triangles)
        want_v = vertices
        if path.endswith(".stl"):
            # STL stores three corners a triangle and no shared vertices (Open3D reads
            # 3 x triangles of them); corners at equal positions are one vertex.
            if got_v != 3 * got_t:
                print(f"FAIL {path}: {got_v} corners for {got_t} triangles")
                failures += 1
            got_v = len(mesh.remove_duplicated_vertices().vertices)
        ok = got_v == want_v and got_t == triangles
        failures += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {path}: open3d {got_v} vertices, {got_t} triangles; "
              f"sonarmap {want_v}, {triangles}")
    for path in (map_mesh, f"{mesh_dir}/mesh_binary.ply", f"{mesh_dir}/mesh_ascii.ply"):
        cloud = o3d.t.io.read_point_cloud(path)
        if "confidence" not in cloud.point:
            print(f"FAIL {path}: open3d finds no per-vertex confidence property")
            failures += 1
            continue
        confidence = cloud.point["confidence"].numpy().ravel()
        ok = len(confidence) == vertices and 0.0 <= confidence.min() and confidence.max() <= 1.0
        failures += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {path}: {len(confidence)} confidence values in "
              f"[{confidence.min():.3f}, {confidence.max():.3f}]")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
