#include "volume/meshing.hpp"

#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

#include "volume/grids.hpp"

namespace sonarmap::volume {
namespace {

// The TSDF leaves that overlap the world box [a, b] and hold a voxel of weight >= min_weight,
// copied whole: much cheaper than clipping voxel by voxel (tools::clip builds a mask grid). The
// mesh may reach up to one leaf (8 voxels) beyond the box. A leaf left out cannot matter: every
// cell with a corner in it fails the weight gate.
openvdb::FloatGrid::Ptr LeavesInBox(const Grids& grids, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, float min_weight) {
    const openvdb::FloatGrid& grid = *grids.tsdf;
    using LeafT = openvdb::FloatTree::LeafNodeType;
    openvdb::FloatGrid::Ptr out = openvdb::FloatGrid::create(grid.background());
    out->setTransform(grid.transform().copy());
    // volumeToMesh orients by the class: without the level-set class the normals of a box's
    // mesh pointed into the surface, away from the sonar (tests/volume: the box test checks it).
    out->setGridClass(grid.getGridClass());
    const openvdb::math::Transform& xform = grid.transform();
    const openvdb::CoordBBox box(
        xform.worldToIndexCellCentered(openvdb::Vec3d(a.x(), a.y(), a.z())),
        xform.worldToIndexCellCentered(openvdb::Vec3d(b.x(), b.y(), b.z())));
    auto weight_acc = grids.weight->getConstAccessor();
    const auto copy_if_confident = [&](const LeafT& leaf) {
        const LeafT* weight = weight_acc.probeConstLeaf(leaf.origin());
        if (weight == nullptr) return;
        bool confident = false;
        for (auto w = weight->cbeginValueOn(); w && !confident; ++w) confident = *w >= min_weight;
        if (confident) out->tree().addLeaf(new LeafT(leaf));  // the tree takes ownership
    };
    // Probe the box leaf by leaf when it holds fewer leaf slots than the map has leaves (a long
    // dive), else walk the map's leaves: either way the cost is the smaller of the two.
    const openvdb::Coord lo = box.min() & ~(LeafT::DIM - 1), hi = box.max() & ~(LeafT::DIM - 1);
    const int dim = static_cast<int>(LeafT::DIM);
    const openvdb::Coord span = hi - lo;
    const double box_slots =
        double(span.x() / dim + 1) * double(span.y() / dim + 1) * double(span.z() / dim + 1);
    if (box_slots < static_cast<double>(grid.tree().leafCount())) {
        auto tsdf_acc = grid.getConstAccessor();
        for (int x = lo.x(); x <= hi.x(); x += dim) {
            for (int y = lo.y(); y <= hi.y(); y += dim) {
                for (int z = lo.z(); z <= hi.z(); z += dim) {
                    const LeafT* leaf = tsdf_acc.probeConstLeaf(openvdb::Coord(x, y, z));
                    if (leaf != nullptr) copy_if_confident(*leaf);
                }
            }
        }
    } else {
        for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
            if (box.hasOverlap(leaf->getNodeBoundingBox())) copy_if_confident(*leaf);
        }
    }
    return out;
}

}  // namespace

TriangleMesh ExtractMeshFromGrids(const Grids& grids, const MeshOptions& options) {
    TriangleMesh mesh;
    openvdb::FloatGrid::ConstPtr source = grids.tsdf;
    if (options.region) {
        source = LeavesInBox(grids, options.region->first, options.region->second,
                             static_cast<float>(options.min_weight));
    }
    if (source->tree().activeVoxelCount() == 0) return mesh;
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*source, points, triangles, quads, 0.0, 0.0);

    // Gate and score each vertex by the 8 corners of its cell (header, Eq. 6).
    std::vector<float> confidence(points.size(), -1.0f);
    const openvdb::math::Transform& xform = grids.tsdf->transform();
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, points.size(), 1024),
        [&](const tbb::blocked_range<size_t>& range) {
            auto w_acc = grids.weight->getConstAccessor();
            auto o_acc = grids.occupancy->getConstAccessor();
            for (size_t i = range.begin(); i != range.end(); ++i) {
                const openvdb::Vec3d ijk = xform.worldToIndex(points[i]);
                const openvdb::Coord base(static_cast<int>(std::floor(ijk.x())),
                                          static_cast<int>(std::floor(ijk.y())),
                                          static_cast<int>(std::floor(ijk.z())));
                float w_min = 1e30f, l_max = -1e30f;
                for (int c = 0; c < 8; ++c) {
                    const openvdb::Coord q = base.offsetBy(c & 1, (c >> 1) & 1, (c >> 2) & 1);
                    w_min = std::min(w_min, w_acc.getValue(q));
                    l_max = std::max(l_max, o_acc.getValue(q));
                }
                if (w_min < options.min_weight) continue;
                if (options.gate_occupancy && l_max < options.min_log_odds) continue;
                confidence[i] =
                    static_cast<float>((1.0 - std::exp(-w_min / options.confidence_weight)) /
                                       (1.0 + std::exp(-static_cast<double>(l_max))));
            }
        });

    std::vector<int> remap(points.size(), -1);
    std::vector<float>& out_confidence = mesh.vertex_attributes["confidence"];
    auto vertex = [&](unsigned v) {
        if (remap[v] < 0) {
            remap[v] = static_cast<int>(mesh.vertices.size());
            mesh.vertices.emplace_back(points[v].x(), points[v].y(), points[v].z());
            out_confidence.push_back(confidence[v]);
        }
        return remap[v];
    };
    auto add = [&](unsigned a, unsigned b, unsigned c) {
        if (confidence[a] < 0.0f || confidence[b] < 0.0f || confidence[c] < 0.0f) return;
        // Reversed so that normals point to the free (positive) side, towards the sonar
        // (tests/volume: PlaneSeenFromSeveralPosesIsMeshedWithinAVoxel checks it).
        mesh.triangles.emplace_back(vertex(a), vertex(c), vertex(b));
    };
    for (const openvdb::Vec3I& t : triangles) add(t[0], t[1], t[2]);
    for (const openvdb::Vec4I& q : quads) {
        add(q[0], q[1], q[2]);
        add(q[0], q[2], q[3]);
    }
    return mesh;
}

}  // namespace sonarmap::volume
