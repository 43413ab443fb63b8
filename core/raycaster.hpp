// Ray casting against triangle meshes with an Embree 3 BVH.
//
// Build: AddMesh() once per mesh (each becomes one Embree geometry whose id is the order of
// addition, 0, 1, 2, ...: callers look materials up by it), then Commit(). After Commit() the
// object is immutable and every Cast* call is thread-safe.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>

#include "core/status.hpp"
#include "core/triangle_mesh.hpp"

namespace sonarmap {

struct Ray {
    Eigen::Vector3f origin = Eigen::Vector3f::Zero();
    Eigen::Vector3f direction = Eigen::Vector3f::UnitX();  // unit length: ranges are in metres
    float t_near_m = 0.0f;
    float t_far_m = std::numeric_limits<float>::infinity();
};

struct RayHit {
    static constexpr std::uint32_t kNoGeometry = std::numeric_limits<std::uint32_t>::max();

    float range_m = std::numeric_limits<float>::infinity();  // distance along the ray
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit geometric normal, facing the ray
    bool back_face = false;  // the ray hit the side opposite the triangle's winding normal
    std::uint32_t geometry_id = kNoGeometry;   // which AddMesh() call the triangle came from
    std::uint32_t primitive_id = kNoGeometry;  // triangle index within that mesh

    bool hit() const { return geometry_id != kNoGeometry; }
};

class Raycaster {
  public:
    Raycaster();
    ~Raycaster();
    Raycaster(Raycaster&&) noexcept;
    Raycaster& operator=(Raycaster&&) noexcept;
    Raycaster(const Raycaster&) = delete;
    Raycaster& operator=(const Raycaster&) = delete;

    // Copies the mesh into the BVH; returns its geometry id. Fails on an invalid mesh or after
    // Commit().
    [[nodiscard]] Result<std::uint32_t> AddMesh(const TriangleMesh& mesh);
    // Builds the BVH. Casting before Commit() is a programming error.
    [[nodiscard]] Status Commit();
    bool committed() const;
    size_t TriangleCount() const;

    RayHit Cast(const Ray& ray) const;
    // Casts `count` rays into `hits` (both arrays of `count`), in packets of 16, spread over
    // the threads of the calling TBB arena. Rays of one packet should be coherent (neighbouring
    // pixels) for speed; results do not depend on it.
    void CastBatch(const Ray* rays, size_t count, RayHit* hits) const;
    // The same on the calling thread only (for callers that parallelise themselves).
    void CastBatchSerial(const Ray* rays, size_t count, RayHit* hits) const;

    // The closest surface point within `max_distance_m` of `point` (a BVH point query).
    struct Closest {
        float distance_m = std::numeric_limits<float>::infinity();
        Eigen::Vector3f point = Eigen::Vector3f::Zero();
        std::uint32_t geometry_id = RayHit::kNoGeometry;
        std::uint32_t primitive_id = RayHit::kNoGeometry;
        bool found() const { return geometry_id != RayHit::kNoGeometry; }
    };
    Closest ClosestPoint(const Eigen::Vector3f& point, float max_distance_m) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace sonarmap
