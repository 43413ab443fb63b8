// Triangle meshes and point clouds, the geometry that readers, writers, the simulator and the
// raycaster exchange. Named per-vertex / per-point float attributes (confidence, intensity)
// travel with them into PLY.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace sonarmap {

struct TriangleMesh {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<Eigen::Vector3i> triangles;       // vertex indices, counter-clockwise
    std::vector<Eigen::Vector3f> vertex_normals;  // empty, or one per vertex
    std::vector<int> triangle_labels;             // empty, or one per triangle (material id)
    std::map<std::string, std::vector<float>> vertex_attributes;  // each one per vertex

    bool empty() const { return triangles.empty(); }
    // Appends `other`, offsetting its indices; labels of `other` (or `label` when it has
    // none and label >= 0) are kept when this mesh has labels or is empty.
    void Append(const TriangleMesh& other, int label = -1);
    // Unit normal of triangle i (zero for a degenerate triangle).
    Eigen::Vector3f TriangleNormal(size_t i) const;
    // Sum of triangle areas, m^2.
    double SurfaceAreaM2() const;
    // Indices in range, attributes of the right length, all coordinates finite.
    [[nodiscard]] bool IsValid(std::string* why) const;
};

struct PointCloud {
    std::vector<Eigen::Vector3f> points;
    std::map<std::string, std::vector<float>> attributes;  // each one per point
};

}  // namespace sonarmap
