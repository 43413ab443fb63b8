#include "core/raycaster.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cassert>
#include <string>
#include <utility>
#include <vector>

namespace sonarmap {
namespace {

constexpr size_t kPacket = 16;

void RecordDeviceError(void* user, RTCError code, const char* text) {
    auto* last = static_cast<std::string*>(user);
    *last = "Embree error " + std::to_string(static_cast<int>(code)) + ": " +
            (text != nullptr ? text : "");
}

}  // namespace

struct Raycaster::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    bool committed = false;
    size_t triangles = 0;
    std::uint32_t next_id = 0;
    std::string last_error;
    // Embree's copies of each geometry's buffers (owned by the scene), for point queries.
    std::vector<std::pair<const float*, const unsigned*>> buffers;

    ~Impl() {
        if (scene != nullptr) rtcReleaseScene(scene);
        if (device != nullptr) rtcReleaseDevice(device);
    }
};

Raycaster::Raycaster() : impl_(std::make_unique<Impl>()) {
    impl_->device = rtcNewDevice(nullptr);
    if (impl_->device != nullptr) {
        rtcSetDeviceErrorFunction(impl_->device, RecordDeviceError, &impl_->last_error);
        impl_->scene = rtcNewScene(impl_->device);
        rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
        rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
    }
}

Raycaster::~Raycaster() = default;
Raycaster::Raycaster(Raycaster&&) noexcept = default;
Raycaster& Raycaster::operator=(Raycaster&&) noexcept = default;

bool Raycaster::committed() const { return impl_->committed; }
size_t Raycaster::TriangleCount() const { return impl_->triangles; }

Result<std::uint32_t> Raycaster::AddMesh(const TriangleMesh& mesh) {
    if (impl_->scene == nullptr) {
        return Status(ErrorCode::kInternal, "Embree device could not be created");
    }
    if (impl_->committed) return InvalidArgument("AddMesh after Commit");
    std::string why;
    if (!mesh.IsValid(&why)) return InvalidArgument("mesh for the raycaster: " + why);
    if (mesh.triangles.empty()) return InvalidArgument("mesh for the raycaster has no triangles");

    RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), mesh.vertices.size()));
    auto* indices = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), mesh.triangles.size()));
    if (vertices == nullptr || indices == nullptr) {
        rtcReleaseGeometry(geometry);
        return Status(ErrorCode::kInternal, "Embree buffers: " + impl_->last_error);
    }
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        std::copy_n(mesh.vertices[i].data(), 3, vertices + 3 * i);
    }
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
        for (int k = 0; k < 3; ++k)
            indices[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcCommitGeometry(geometry);
    impl_->buffers.emplace_back(vertices, indices);
    const std::uint32_t id = impl_->next_id++;
    rtcAttachGeometryByID(impl_->scene, geometry, id);
    rtcReleaseGeometry(geometry);
    impl_->triangles += mesh.triangles.size();
    return id;
}

Status Raycaster::Commit() {
    if (impl_->scene == nullptr) {
        return Status(ErrorCode::kInternal, "Embree device could not be created");
    }
    impl_->last_error.clear();
    rtcCommitScene(impl_->scene);
    if (!impl_->last_error.empty()) return Status(ErrorCode::kInternal, impl_->last_error);
    impl_->committed = true;
    return Status::Ok();
}

namespace {

void FillHit(const Eigen::Vector3f& direction, float tfar, float ng_x, float ng_y, float ng_z,
             unsigned geom_id, unsigned prim_id, RayHit* hit) {
    *hit = RayHit{};
    if (geom_id == RTC_INVALID_GEOMETRY_ID) return;
    Eigen::Vector3f n(ng_x, ng_y, ng_z);
    const float norm = n.norm();
    if (norm > 0.0f) n /= norm;
    // Embree's Ng is the (unnormalised) cross product (v1 - v0) x (v2 - v0) of a
    // counter-clockwise triangle; flip it to face the ray.
    hit->back_face = n.dot(direction) > 0.0f;
    hit->normal = hit->back_face ? Eigen::Vector3f(-n) : n;
    hit->range_m = tfar;
    hit->geometry_id = geom_id;
    hit->primitive_id = prim_id;
}

// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection, 5.1.5): find the
// Voronoi region of p among the vertices, edges and face, then project.
Eigen::Vector3f ClosestPointOnTriangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                       const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
    const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
    const float d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0.0f && d2 <= 0.0f) return a;
    const Eigen::Vector3f bp = p - b;
    const float d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0.0f && d4 <= d3) return b;
    const float vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) return a + d1 / (d1 - d3) * ab;
    const Eigen::Vector3f cp = p - c;
    const float d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0.0f && d5 <= d6) return c;
    const float vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) return a + d2 / (d2 - d6) * ac;
    const float va = d3 * d6 - d5 * d4;
    if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f) {
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
    }
    const float denom = 1.0f / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

struct PointQueryState {
    const std::vector<std::pair<const float*, const unsigned*>>* buffers;
    Raycaster::Closest* closest;
};

bool ClosestPointCallback(RTCPointQueryFunctionArguments* args) {
    auto* state = static_cast<PointQueryState*>(args->userPtr);
    // Named, not a structured binding: C++17 lambdas cannot capture those (clang rejects it).
    const float* vertices = (*state->buffers)[args->geomID].first;
    const unsigned* indices = (*state->buffers)[args->geomID].second;
    const unsigned* tri = indices + 3 * static_cast<size_t>(args->primID);
    const auto vertex = [&](unsigned i) {
        return Eigen::Vector3f(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    };
    const Eigen::Vector3f p(args->query->x, args->query->y, args->query->z);
    const Eigen::Vector3f q =
        ClosestPointOnTriangle(p, vertex(tri[0]), vertex(tri[1]), vertex(tri[2]));
    const float d = (q - p).norm();
    if (d >= args->query->radius) return false;
    args->query->radius = d;  // shrink the search to what we already have
    *state->closest = {d, q, args->geomID, args->primID};
    return true;
}

}  // namespace

Raycaster::Closest Raycaster::ClosestPoint(const Eigen::Vector3f& point,
                                           float max_distance_m) const {
    assert(impl_->committed && "Raycaster::ClosestPoint before Commit");
    Closest closest;
    RTCPointQuery query;
    query.x = point.x();
    query.y = point.y();
    query.z = point.z();
    query.radius = max_distance_m;
    query.time = 0.0f;
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    PointQueryState state{&impl_->buffers, &closest};
    rtcPointQuery(impl_->scene, &query, &context, ClosestPointCallback, &state);
    return closest;
}

RayHit Raycaster::Cast(const Ray& ray) const {
    assert(impl_->committed && "Raycaster::Cast before Commit");
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    rh.ray.org_x = ray.origin.x();
    rh.ray.org_y = ray.origin.y();
    rh.ray.org_z = ray.origin.z();
    rh.ray.dir_x = ray.direction.x();
    rh.ray.dir_y = ray.direction.y();
    rh.ray.dir_z = ray.direction.z();
    rh.ray.tnear = ray.t_near_m;
    rh.ray.tfar = ray.t_far_m;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &context, &rh);
    RayHit hit;
    FillHit(ray.direction, rh.ray.tfar, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z, rh.hit.geomID,
            rh.hit.primID, &hit);
    return hit;
}

void Raycaster::CastBatchSerial(const Ray* rays, size_t count, RayHit* hits) const {
    assert(impl_->committed && "Raycaster::CastBatch before Commit");
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 packet;
    alignas(64) int valid[kPacket];
    for (size_t begin = 0; begin < count; begin += kPacket) {
        const size_t n = std::min(kPacket, count - begin);
        for (size_t k = 0; k < kPacket; ++k) {
            const Ray& ray = rays[begin + std::min(k, n - 1)];
            valid[k] = k < n ? -1 : 0;
            packet.ray.org_x[k] = ray.origin.x();
            packet.ray.org_y[k] = ray.origin.y();
            packet.ray.org_z[k] = ray.origin.z();
            packet.ray.dir_x[k] = ray.direction.x();
            packet.ray.dir_y[k] = ray.direction.y();
            packet.ray.dir_z[k] = ray.direction.z();
            packet.ray.tnear[k] = ray.t_near_m;
            packet.ray.tfar[k] = ray.t_far_m;
            packet.ray.time[k] = 0.0f;
            packet.ray.mask[k] = 0xFFFFFFFFu;
            packet.ray.id[k] = static_cast<unsigned>(k);
            packet.ray.flags[k] = 0;
            packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, impl_->scene, &context, &packet);
        for (size_t k = 0; k < n; ++k) {
            FillHit(rays[begin + k].direction, packet.ray.tfar[k], packet.hit.Ng_x[k],
                    packet.hit.Ng_y[k], packet.hit.Ng_z[k], packet.hit.geomID[k],
                    packet.hit.primID[k], &hits[begin + k]);
        }
    }
}

void Raycaster::CastBatch(const Ray* rays, size_t count, RayHit* hits) const {
    // Grains of 64 packets keep scheduling overhead small against ~1 us per packet.
    constexpr size_t kGrain = 64 * kPacket;
    const size_t chunks = (count + kGrain - 1) / kGrain;
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, chunks), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t c = r.begin(); c != r.end(); ++c) {
                const size_t begin = c * kGrain;
                CastBatchSerial(rays + begin, std::min(kGrain, count - begin), hits + begin);
            }
        });
}

}  // namespace sonarmap
