// write_meshes IN.ply OUT_DIR: the mesh of IN.ply (a `sonarmap map` output) written again by
// sonarmap's writers in every format they have: mesh_binary.ply (with the per-vertex
// confidence), mesh_ascii.ply, mesh.obj and mesh.stl, for a third-party reader to check
// (open3d_read_meshes.py). Prints "vertices V triangles T"; exit 1 with one line on an error.
#include <cstdio>
#include <string>

#include "io/mesh_writers.hpp"
#include "io/ply.hpp"

namespace {

int Fail(const sonarmap::Status& status) {
    std::fprintf(stderr, "write_meshes: %s\n", status.ToString().c_str());
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: write_meshes IN.ply OUT_DIR\n");
        return 2;
    }
    const std::string out = std::string(argv[2]) + "/";
    const sonarmap::Result<sonarmap::TriangleMesh> mesh = sonarmap::io::ReadPlyMesh(argv[1]);
    if (!mesh.ok()) return Fail(mesh.status());
    if (mesh->vertex_attributes.count("confidence") == 0) {
        return Fail(sonarmap::InvalidArgument(std::string(argv[1]) + ": no confidence property"));
    }
    using sonarmap::io::PlyEncoding;
    for (const sonarmap::Status& status :
         {sonarmap::io::WritePlyMesh(out + "mesh_binary.ply", *mesh,
                                     PlyEncoding::kBinaryLittleEndian),
          sonarmap::io::WritePlyMesh(out + "mesh_ascii.ply", *mesh, PlyEncoding::kAscii),
          sonarmap::io::WriteObjMesh(out + "mesh.obj", *mesh),
          sonarmap::io::WriteStlMesh(out + "mesh.stl", *mesh)}) {
        if (!status.ok()) return Fail(status);
    }
    std::printf("vertices %zu triangles %zu\n", mesh->vertices.size(), mesh->triangles.size());
    return 0;
}
