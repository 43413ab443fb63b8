// Shaded pictures of a triangle mesh, ray cast with Embree (core/raycaster.hpp): one ray a
// pixel, Lambert shading times a colour by height or by a per-vertex attribute.
//
// Shading of a hit with unit normal n (facing the ray), ray direction d and unit direction to
// the light l (world frame):
//   shade = ambient + (1 - ambient) (w_l max(0, n.l) + (1 - w_l) |n.d|)                    (3)
// (a fixed light for relief plus a headlight so that no wall is black), times the colour map
// of the value: z of the hit point (height), or the attribute interpolated with the hit's
// barycentric coordinates (confidence), mapped linearly from [value_min, value_max] to [0, 1].
//
// Back faces: the volume's meshes face the free space (volume/meshing.cpp), so a cave seen
// from outside shows the back of its ceiling. With cull_back_faces the ray passes through back
// faces (up to a few layers) and the picture is a cut-away: the floor and the inner walls seen
// through the ceiling, what a surveyor's plan shows.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "core/raycaster.hpp"
#include "core/status.hpp"
#include "core/triangle_mesh.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"

namespace sonarmap::render {

enum class ColorBy { kHeight, kConfidence };

// "height" / "confidence".
const char* ColorByName(ColorBy color_by);

struct ShadeOptions {
    ColorBy color_by = ColorBy::kHeight;
    std::string attribute = "confidence";  // the vertex attribute kConfidence reads
    // Colour scale; NaN = automatic (height: 1st to 99th percentile of the vertex heights;
    // confidence: 0 to 1).
    double value_min = std::numeric_limits<double>::quiet_NaN();
    double value_max = std::numeric_limits<double>::quiet_NaN();
    bool cull_back_faces = true;
    Eigen::Vector3d light_direction_world = Eigen::Vector3d(-0.5, 0.6, 1.0).normalized();
    double ambient = 0.25;       // Eq. (3)
    double light_weight = 0.65;  // w_l of Eq. (3)
    Rgb background = {250, 250, 250};

    [[nodiscard]] bool IsValid(std::string* why) const;
};

// Colour of `t` in [0, 1] (clamped): turbo for height, red - yellow - green for confidence.
Rgb ColorMap(ColorBy color_by, double t);

struct MeshRender {
    Image image;
    // Per pixel (row-major like the image), depth of the visible surface along the camera's
    // z axis in metres; +infinity where the ray hit nothing (background).
    std::vector<float> depth_m;
    double value_min = 0.0;  // the colour scale used
    double value_max = 1.0;
    size_t hit_pixels = 0;
};

class MeshRenderer {
  public:
    // Builds the BVH over `mesh` (kept by the renderer). Errors: an invalid mesh (indices,
    // attribute sizes, a NaN coordinate: TriangleMesh::IsValid), no triangles.
    [[nodiscard]] static Result<MeshRenderer> Create(TriangleMesh mesh);

    const TriangleMesh& mesh() const { return mesh_; }
    // The automatic colour scale of Eq. (3) for `options.color_by`.
    [[nodiscard]] Result<std::pair<double, double>> ValueRange(const ShadeOptions& options) const;

    // Renders through `camera` (thread-parallel over pixels). Errors: an invalid camera or
    // options, colour by an attribute the mesh does not carry.
    [[nodiscard]] Result<MeshRender> Render(const Camera& camera,
                                            const ShadeOptions& options) const;

  private:
    MeshRenderer(TriangleMesh mesh, Raycaster raycaster)
        : mesh_(std::move(mesh)), raycaster_(std::move(raycaster)) {}

    TriangleMesh mesh_;
    Raycaster raycaster_;
};

}  // namespace sonarmap::render
