#include "core/triangle_mesh.hpp"

#include <sstream>

namespace sonarmap {

void TriangleMesh::Append(const TriangleMesh& other, int label) {
    const bool was_empty = triangles.empty() && vertices.empty();
    const int offset = static_cast<int>(vertices.size());
    vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
    if (was_empty || !vertex_normals.empty()) {
        if (other.vertex_normals.size() == other.vertices.size() && !other.vertices.empty()) {
            vertex_normals.insert(vertex_normals.end(), other.vertex_normals.begin(),
                                  other.vertex_normals.end());
        } else {
            vertex_normals.clear();
        }
    }
    const bool keep_labels = was_empty || !triangle_labels.empty();
    for (size_t i = 0; i < other.triangles.size(); ++i) {
        triangles.push_back(other.triangles[i] + Eigen::Vector3i::Constant(offset));
    }
    if (keep_labels) {
        if (!other.triangle_labels.empty()) {
            triangle_labels.insert(triangle_labels.end(), other.triangle_labels.begin(),
                                   other.triangle_labels.end());
        } else if (label >= 0) {
            triangle_labels.insert(triangle_labels.end(), other.triangles.size(), label);
        } else {
            triangle_labels.clear();
        }
    }
    // Attributes survive only when both sides carry them.
    for (auto it = vertex_attributes.begin(); it != vertex_attributes.end();) {
        const auto found = other.vertex_attributes.find(it->first);
        if (found == other.vertex_attributes.end()) {
            it = vertex_attributes.erase(it);
        } else {
            it->second.insert(it->second.end(), found->second.begin(), found->second.end());
            ++it;
        }
    }
    if (was_empty) vertex_attributes = other.vertex_attributes;
}

Eigen::Vector3f TriangleMesh::TriangleNormal(size_t i) const {
    const Eigen::Vector3i& t = triangles[i];
    const Eigen::Vector3f n =
        (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    const float norm = n.norm();
    return norm > 0.0f ? Eigen::Vector3f(n / norm) : Eigen::Vector3f::Zero();
}

double TriangleMesh::SurfaceAreaM2() const {
    double area = 0.0;
    for (const Eigen::Vector3i& t : triangles) {
        const Eigen::Vector3d a = vertices[t[0]].cast<double>();
        area += 0.5 *
                (vertices[t[1]].cast<double>() - a).cross(vertices[t[2]].cast<double>() - a).norm();
    }
    return area;
}

bool TriangleMesh::IsValid(std::string* why) const {
    std::ostringstream problem;
    const int n = static_cast<int>(vertices.size());
    for (size_t i = 0; i < vertices.size() && problem.tellp() == 0; ++i) {
        if (!vertices[i].allFinite()) problem << "vertex " << i << " is not finite";
    }
    for (size_t i = 0; i < triangles.size() && problem.tellp() == 0; ++i) {
        const Eigen::Vector3i& t = triangles[i];
        if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
            problem << "triangle " << i << " refers to a vertex outside [0, " << n << ")";
        }
    }
    if (problem.tellp() == 0 && !vertex_normals.empty() &&
        vertex_normals.size() != vertices.size()) {
        problem << vertex_normals.size() << " normals for " << n << " vertices";
    }
    if (problem.tellp() == 0 && !triangle_labels.empty() &&
        triangle_labels.size() != triangles.size()) {
        problem << triangle_labels.size() << " labels for " << triangles.size() << " triangles";
    }
    for (const auto& [name, values] : vertex_attributes) {
        if (problem.tellp() == 0 && values.size() != vertices.size()) {
            problem << "attribute '" << name << "' has " << values.size() << " values for " << n
                    << " vertices";
        }
    }
    if (why != nullptr) *why = problem.str();
    return problem.tellp() == 0;
}

}  // namespace sonarmap
