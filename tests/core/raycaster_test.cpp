#include "core/raycaster.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace sonarmap {
namespace {

// A UV sphere of radius r around c; vertices lie on the sphere, so the mesh is inside it by
// at most the chord sagitta r (1 - cos(pi / rings)).
TriangleMesh Sphere(const Eigen::Vector3f& c, float r, int rings, int segments) {
    TriangleMesh mesh;
    for (int i = 0; i <= rings; ++i) {
        const double theta = M_PI * i / rings;
        for (int j = 0; j < segments; ++j) {
            const double phi = 2.0 * M_PI * j / segments;
            mesh.vertices.push_back(c + r * Eigen::Vector3f(std::sin(theta) * std::cos(phi),
                                                            std::sin(theta) * std::sin(phi),
                                                            std::cos(theta)));
        }
    }
    for (int i = 0; i < rings; ++i) {
        for (int j = 0; j < segments; ++j) {
            const int a = i * segments + j, b = i * segments + (j + 1) % segments;
            const int c2 = a + segments, d = b + segments;
            // Counter-clockwise seen from outside: normals point out.
            mesh.triangles.push_back({a, c2, b});
            mesh.triangles.push_back({b, c2, d});
        }
    }
    return mesh;
}

// The plane z = height over [-size, size]^2, normal +z.
TriangleMesh Plane(float height, float size) {
    TriangleMesh mesh;
    mesh.vertices = {
        {-size, -size, height}, {size, -size, height}, {size, size, height}, {-size, size, height}};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    return mesh;
}

TEST(RaycasterTest, HitsAPlaneAtTheAnalyticRange) {
    Raycaster raycaster;
    ASSERT_TRUE(raycaster.AddMesh(Plane(-2.0f, 100.0f)).ok());
    ASSERT_TRUE(raycaster.Commit().ok());
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> angle(0.05f, 1.4f), azimuth(-3.1f, 3.1f);
    for (int i = 0; i < 200; ++i) {
        const float elevation = angle(rng), heading = azimuth(rng);
        Ray ray;
        ray.origin = {0.5f, -0.25f, 0.0f};
        ray.direction = {std::cos(elevation) * std::cos(heading),
                         std::cos(elevation) * std::sin(heading), -std::sin(elevation)};
        const RayHit hit = raycaster.Cast(ray);
        ASSERT_TRUE(hit.hit());
        EXPECT_NEAR(hit.range_m, 2.0 / std::sin(elevation), 1e-4 * hit.range_m);
        EXPECT_NEAR((hit.normal - Eigen::Vector3f::UnitZ()).norm(), 0.0, 1e-5);
        EXPECT_FALSE(hit.back_face);  // the plane's winding normal is +z, facing the ray
    }
    // From below, the same plane is hit on its back face and the normal still faces the ray.
    Ray up;
    up.origin = {0, 0, -5};
    up.direction = {0, 0, 1};
    const RayHit below = raycaster.Cast(up);
    ASSERT_TRUE(below.hit());
    EXPECT_NEAR(below.range_m, 3.0f, 1e-5);
    EXPECT_TRUE(below.back_face);
    EXPECT_NEAR(below.normal.z(), -1.0f, 1e-6);
    // Looking away misses; a short t_far misses too.
    Ray away;
    away.direction = {0, 0, 1};
    EXPECT_FALSE(raycaster.Cast(away).hit());
    Ray short_ray;
    short_ray.direction = {0, 0, -1};
    short_ray.t_far_m = 1.5f;
    EXPECT_FALSE(raycaster.Cast(short_ray).hit());
}

TEST(RaycasterTest, HitsASphereWithinTessellationError) {
    const Eigen::Vector3f centre(3.0f, 1.0f, -1.0f);
    const float radius = 1.5f;
    const int rings = 64, segments = 128;
    const float sagitta = radius * (1.0f - std::cos(static_cast<float>(M_PI) / rings));
    Raycaster raycaster;
    ASSERT_TRUE(raycaster.AddMesh(Sphere(centre, radius, rings, segments)).ok());
    ASSERT_TRUE(raycaster.Commit().ok());
    std::mt19937 rng(11);
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    int checked = 0;
    for (int i = 0; i < 500; ++i) {
        // Aim at a random point on the sphere's visible cap.
        Eigen::Vector3f target(gauss(rng), gauss(rng), gauss(rng));
        target = centre + radius * 0.9f * target.normalized();
        Ray ray;
        ray.origin = Eigen::Vector3f::Zero();
        ray.direction = target.normalized();
        // Analytic: |o + t d - c| = r, nearest root.
        const float b = ray.direction.dot(ray.origin - centre);
        const float c = (ray.origin - centre).squaredNorm() - radius * radius;
        const float disc = b * b - c;
        if (disc <= 0.0f) continue;
        const float t = -b - std::sqrt(disc);
        const RayHit hit = raycaster.Cast(ray);
        ASSERT_TRUE(hit.hit());
        // The mesh lies between the sphere and sagitta inside it: the hit is at most
        // sagitta / cos(incidence) beyond the analytic range.
        const Eigen::Vector3f n_true = (ray.origin + t * ray.direction - centre).normalized();
        const float cos_incidence = std::abs(n_true.dot(ray.direction));
        if (cos_incidence < 0.2f) continue;
        EXPECT_GE(hit.range_m, t - 1e-4f);
        EXPECT_LE(hit.range_m, t + sagitta / cos_incidence + 1e-4f);
        EXPECT_GT(hit.normal.dot(n_true), 0.99f);
        EXPECT_FALSE(hit.back_face);
        ++checked;
    }
    EXPECT_GT(checked, 200);
}

TEST(RaycasterTest, BatchesMatchSingleCastsAndReportGeometryIds) {
    Raycaster raycaster;
    const auto floor = raycaster.AddMesh(Plane(-2.0f, 50.0f));
    const auto ball = raycaster.AddMesh(Sphere({4, 0, 0}, 1.0f, 16, 32));
    ASSERT_TRUE(floor.ok() && ball.ok());
    EXPECT_EQ(*floor, 0u);
    EXPECT_EQ(*ball, 1u);
    ASSERT_TRUE(raycaster.Commit().ok());
    EXPECT_EQ(raycaster.TriangleCount(), 2u + 2u * 16 * 32);

    std::vector<Ray> rays;
    for (int i = 0; i < 1000; ++i) {  // not a multiple of the 16-ray packet
        Ray ray;
        const float a = -1.2f + 2.4f * i / 999.0f;
        ray.direction = Eigen::Vector3f(std::cos(a), std::sin(a), -0.15f).normalized();
        rays.push_back(ray);
    }
    std::vector<RayHit> hits(rays.size());
    raycaster.CastBatch(rays.data(), rays.size(), hits.data());
    int on_ball = 0, on_floor = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        const RayHit single = raycaster.Cast(rays[i]);
        ASSERT_EQ(single.geometry_id, hits[i].geometry_id) << i;
        ASSERT_EQ(single.primitive_id, hits[i].primitive_id) << i;
        EXPECT_NEAR(single.range_m, hits[i].range_m, 1e-5f);
        on_ball += hits[i].geometry_id == 1u;
        on_floor += hits[i].geometry_id == 0u;
    }
    EXPECT_GT(on_ball, 50);
    EXPECT_GT(on_floor, 500);
}

TEST(RaycasterTest, RefusesBadMeshesAndLateAdds) {
    Raycaster raycaster;
    TriangleMesh bad = Plane(0.0f, 1.0f);
    bad.triangles.push_back({0, 1, 7});
    const auto added = raycaster.AddMesh(bad);
    EXPECT_FALSE(added.ok());
    EXPECT_EQ(added.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_FALSE(raycaster.AddMesh(TriangleMesh{}).ok());
    ASSERT_TRUE(raycaster.AddMesh(Plane(0.0f, 1.0f)).ok());
    ASSERT_TRUE(raycaster.Commit().ok());
    EXPECT_FALSE(raycaster.AddMesh(Plane(1.0f, 1.0f)).ok());
}

TEST(RaycasterTest, ClosestPointFindsTheNearestSurface) {
    Raycaster raycaster;
    ASSERT_TRUE(raycaster.AddMesh(Plane(-2.0f, 10.0f)).ok());
    ASSERT_TRUE(raycaster.AddMesh(Sphere({4, 0, 0}, 1.0f, 32, 64)).ok());
    ASSERT_TRUE(raycaster.Commit().ok());
    // Above the plane, far from the ball: the foot of the perpendicular.
    const auto above = raycaster.ClosestPoint({-3.0f, 1.0f, 0.5f}, 10.0f);
    ASSERT_TRUE(above.found());
    EXPECT_EQ(above.geometry_id, 0u);
    EXPECT_NEAR(above.distance_m, 2.5f, 1e-5f);
    EXPECT_NEAR((above.point - Eigen::Vector3f(-3.0f, 1.0f, -2.0f)).norm(), 0.0f, 1e-5f);
    // Near the ball: 0.5 m outside it (within the tessellation's sagitta).
    const auto near_ball = raycaster.ClosestPoint({5.5f, 0.0f, 0.0f}, 10.0f);
    ASSERT_TRUE(near_ball.found());
    EXPECT_EQ(near_ball.geometry_id, 1u);
    EXPECT_NEAR(near_ball.distance_m, 0.5f, 0.01f);
    // Beyond the search radius: nothing.
    EXPECT_FALSE(raycaster.ClosestPoint({-3.0f, 1.0f, 0.5f}, 1.0f).found());
    // Beyond the plane's edge, the closest point is on the edge.
    const auto edge = raycaster.ClosestPoint({13.0f, 0.0f, -2.0f}, 10.0f);
    ASSERT_TRUE(edge.found());
    EXPECT_NEAR(edge.distance_m, 3.0f, 1e-4f);
}

}  // namespace
}  // namespace sonarmap
