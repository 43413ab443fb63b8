#include "io/ply.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "io/ply_format.hpp"
#include "io/text.hpp"

namespace sonarmap::io {
namespace {

// ---- reading -------------------------------------------------------------------------------

// Where the vertex properties we know sit in the vertex element.
struct VertexLayout {
    int xyz[3] = {-1, -1, -1};
    int normal[3] = {-1, -1, -1};
    std::vector<std::pair<int, std::string>> attributes;  // property index, name
};

Result<VertexLayout> MakeVertexLayout(const std::string& path, const PlyElement& vertex,
                                      bool split_normals) {
    VertexLayout layout;
    const char* kXyz[3] = {"x", "y", "z"};
    const char* kNormal[3] = {"nx", "ny", "nz"};
    for (int k = 0; k < 3; ++k) {
        layout.xyz[k] = vertex.PropertyIndex(kXyz[k]);
        if (layout.xyz[k] < 0 || vertex.properties[layout.xyz[k]].is_list) {
            return ParseError(path + ": element vertex has no scalar property '" + kXyz[k] + "'");
        }
        layout.normal[k] = split_normals ? vertex.PropertyIndex(kNormal[k]) : -1;
    }
    const bool normals = layout.normal[0] >= 0 && layout.normal[1] >= 0 && layout.normal[2] >= 0;
    if (!normals) std::fill(layout.normal, layout.normal + 3, -1);
    for (size_t p = 0; p < vertex.properties.size(); ++p) {
        const int index = static_cast<int>(p);
        const bool known = std::count(layout.xyz, layout.xyz + 3, index) > 0 ||
                           std::count(layout.normal, layout.normal + 3, index) > 0;
        if (!known && !vertex.properties[p].is_list) {
            const std::string& name = vertex.properties[p].name;
            for (const auto& other : layout.attributes) {
                if (other.second == name) {
                    return ParseError(path + ": element vertex has property '" + name + "' twice");
                }
            }
            layout.attributes.emplace_back(index, name);
        }
    }
    return layout;
}

Status ReadVertex(const std::string& path, const VertexLayout& layout, std::uint64_t item,
                  const PlyItem& values, std::vector<Eigen::Vector3f>* points,
                  std::vector<Eigen::Vector3f>* normals,
                  std::map<std::string, std::vector<float>>* attributes) {
    const Eigen::Vector3f p(static_cast<float>(values.scalars[layout.xyz[0]]),
                            static_cast<float>(values.scalars[layout.xyz[1]]),
                            static_cast<float>(values.scalars[layout.xyz[2]]));
    if (!p.allFinite()) {
        return ParseError(path + ": vertex " + std::to_string(item) +
                          " has a coordinate that is not finite (NaN, inf or beyond float)");
    }
    points->push_back(p);
    if (layout.normal[0] >= 0) {
        const Eigen::Vector3f n(static_cast<float>(values.scalars[layout.normal[0]]),
                                static_cast<float>(values.scalars[layout.normal[1]]),
                                static_cast<float>(values.scalars[layout.normal[2]]));
        if (!n.allFinite()) {
            return ParseError(path + ": vertex " + std::to_string(item) +
                              " has a normal that is not finite");
        }
        normals->push_back(n);
    }
    for (const auto& [index, name] : layout.attributes) {
        (*attributes)[name].push_back(static_cast<float>(values.scalars[index]));
    }
    return Status::Ok();
}

int FindElement(const PlyHeader& header, const std::string& name) {
    for (size_t e = 0; e < header.elements.size(); ++e) {
        if (header.elements[e].name == name) return static_cast<int>(e);
    }
    return -1;
}

struct Loaded {
    std::string bytes;
    PlyHeader header;
    int vertex = -1;
};

Status Load(const std::string& path, Loaded* loaded) {
    SONARMAP_RETURN_IF_ERROR(ReadFileToString(path, &loaded->bytes));
    Result<PlyHeader> header = ParsePlyHeader(path, loaded->bytes);
    if (!header.ok()) return header.status();
    loaded->header = std::move(header).value();
    loaded->vertex = FindElement(loaded->header, "vertex");
    if (loaded->vertex < 0) return ParseError(path + ": PLY file has no element 'vertex'");
    return Status::Ok();
}

}  // namespace

Result<TriangleMesh> ReadPlyMesh(const std::string& path) {
    Loaded loaded;
    SONARMAP_RETURN_IF_ERROR(Load(path, &loaded));
    const PlyHeader& header = loaded.header;
    Result<VertexLayout> layout = MakeVertexLayout(path, header.elements[loaded.vertex], true);
    if (!layout.ok()) return layout.status();
    const int face = FindElement(header, "face");
    int indices = -1;
    int label = -1;
    if (face >= 0) {
        const PlyElement& element = header.elements[face];
        indices = element.PropertyIndex("vertex_indices");
        if (indices < 0) indices = element.PropertyIndex("vertex_index");
        if (indices < 0 || !element.properties[indices].is_list) {
            return ParseError(path + ": element face has no list property 'vertex_indices'");
        }
        label = element.PropertyIndex("label");
        if (label >= 0 && element.properties[label].is_list) label = -1;
    }
    TriangleMesh mesh;
    const size_t vertex_count = header.elements[loaded.vertex].count;
    mesh.vertices.reserve(vertex_count);
    for (const auto& entry : layout->attributes) mesh.vertex_attributes[entry.second];
    const auto begin = [&](size_t e, const PlyElement&) {
        return static_cast<int>(e) == loaded.vertex || static_cast<int>(e) == face;
    };
    const auto visit = [&](size_t e, std::uint64_t item, const PlyItem& values) -> Status {
        if (static_cast<int>(e) == loaded.vertex) {
            return ReadVertex(path, *layout, item, values, &mesh.vertices, &mesh.vertex_normals,
                              &mesh.vertex_attributes);
        }
        const std::vector<double>& polygon = values.lists[indices];
        if (polygon.size() < 3) {
            return ParseError(path + ": face " + std::to_string(item) + " has " +
                              std::to_string(polygon.size()) + " vertices, expected 3 or more");
        }
        for (double v : polygon) {
            if (!(v >= 0.0 && v < static_cast<double>(vertex_count))) {
                return ParseError(path + ": face " + std::to_string(item) + " refers to vertex " +
                                  FormatDouble(v) + ", expected an index in [0, " +
                                  std::to_string(vertex_count) + ")");
            }
        }
        const double label_value = label >= 0 ? values.scalars[label] : 0.0;
        if (!(std::abs(label_value) < 2147483647.0) || label_value != std::floor(label_value)) {
            return ParseError(path + ": face " + std::to_string(item) + " has label " +
                              FormatDouble(label_value) + ", expected an int");
        }
        // Fan triangulation of a convex polygon: (v0, v[k], v[k+1]).
        for (size_t k = 1; k + 1 < polygon.size(); ++k) {
            mesh.triangles.emplace_back(static_cast<int>(polygon[0]), static_cast<int>(polygon[k]),
                                        static_cast<int>(polygon[k + 1]));
            if (label >= 0) mesh.triangle_labels.push_back(static_cast<int>(label_value));
        }
        return Status::Ok();
    };
    SONARMAP_RETURN_IF_ERROR(ReadPlyElements(path, loaded.bytes, header, begin, visit));
    std::string why;
    if (!mesh.IsValid(&why)) return ParseError(path + ": " + why);
    return mesh;
}

Result<PointCloud> ReadPlyPoints(const std::string& path) {
    Loaded loaded;
    SONARMAP_RETURN_IF_ERROR(Load(path, &loaded));
    Result<VertexLayout> layout =
        MakeVertexLayout(path, loaded.header.elements[loaded.vertex], false);
    if (!layout.ok()) return layout.status();
    PointCloud cloud;
    cloud.points.reserve(loaded.header.elements[loaded.vertex].count);
    for (const auto& entry : layout->attributes) cloud.attributes[entry.second];
    const auto begin = [&](size_t e, const PlyElement&) {
        return static_cast<int>(e) == loaded.vertex;
    };
    const auto visit = [&](size_t, std::uint64_t item, const PlyItem& values) {
        return ReadVertex(path, *layout, item, values, &cloud.points, nullptr, &cloud.attributes);
    };
    SONARMAP_RETURN_IF_ERROR(ReadPlyElements(path, loaded.bytes, loaded.header, begin, visit));
    return cloud;
}

}  // namespace sonarmap::io
