// sonarmap_mesh_*: a library-owned copy of a mesh and its accessors.
#include "bindings-c/src/handles.hpp"
#include "io/mesh_writers.hpp"

using sonarmap::c_api::Fail;
using sonarmap::c_api::Guard;
using sonarmap::c_api::Report;

extern "C" {

void sonarmap_mesh_release(sonarmap_mesh mesh) { delete mesh; }

sonarmap_status sonarmap_mesh_vertex_count(sonarmap_mesh mesh, size_t* count_out) {
    return Guard(mesh, "sonarmap_mesh_vertex_count", [&](std::string* error) {
        if (count_out == nullptr)
            return Fail(SONARMAP_INVALID_ARGUMENT, "count_out is NULL", error);
        *count_out = mesh->mesh.vertices.size();
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_mesh_triangle_count(sonarmap_mesh mesh, size_t* count_out) {
    return Guard(mesh, "sonarmap_mesh_triangle_count", [&](std::string* error) {
        if (count_out == nullptr)
            return Fail(SONARMAP_INVALID_ARGUMENT, "count_out is NULL", error);
        *count_out = mesh->mesh.triangles.size();
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_mesh_vertices(sonarmap_mesh mesh, const float** xyz_out) {
    return Guard(mesh, "sonarmap_mesh_vertices", [&](std::string* error) {
        if (xyz_out == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "xyz_out is NULL", error);
        // Eigen::Vector3f is three packed floats: the vector is x0 y0 z0 x1 ...
        static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "packed vertices");
        *xyz_out = mesh->mesh.vertices.empty() ? nullptr : mesh->mesh.vertices.front().data();
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_mesh_triangles(sonarmap_mesh mesh, const int32_t** indices_out) {
    return Guard(mesh, "sonarmap_mesh_triangles", [&](std::string* error) {
        if (indices_out == nullptr) {
            return Fail(SONARMAP_INVALID_ARGUMENT, "indices_out is NULL", error);
        }
        static_assert(sizeof(Eigen::Vector3i) == 3 * sizeof(int32_t), "packed triangles");
        *indices_out = mesh->mesh.triangles.empty() ? nullptr : mesh->mesh.triangles.front().data();
        return SONARMAP_OK;
    });
}

sonarmap_status sonarmap_mesh_save(sonarmap_mesh mesh, const char* path) {
    return Guard(mesh, "sonarmap_mesh_save", [&](std::string* error) {
        if (path == nullptr) return Fail(SONARMAP_INVALID_ARGUMENT, "path is NULL", error);
        const std::string problem = sonarmap::io::MeshFormatProblem(path);
        if (!problem.empty()) return Fail(SONARMAP_INVALID_ARGUMENT, problem, error);
        return Report(sonarmap::io::WriteMesh(path, mesh->mesh), error);
    });
}

const char* sonarmap_mesh_last_error(sonarmap_mesh mesh) {
    return mesh != nullptr ? mesh->last_error.c_str() : sonarmap::c_api::ThreadError().c_str();
}

}  // extern "C"
