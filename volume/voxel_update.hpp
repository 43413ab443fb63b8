// Internal to volume/: Eqs. (2)-(4) of docs/volume.md applied to voxels of one block's three
// leaves (occupancy, TSDF, weight), through the leaves' raw buffers (the per-voxel getValue /
// setValueOn calls of the leaf API cost more than the arithmetic). Writes only the given
// leaves: callers in parallel tasks own disjoint blocks.
#pragma once

#include <algorithm>

#include "volume/grids.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

using LeafT = openvdb::FloatTree::LeafNodeType;

struct BlockLeaves {
    BlockLeaves(LeafT* tsdf_leaf, LeafT* weight_leaf, LeafT* occupancy_leaf)
        : tsdf(tsdf_leaf),
          weight(weight_leaf),
          occupancy(occupancy_leaf),
          D(tsdf_leaf->buffer().data()),
          W(weight_leaf->buffer().data()),
          L(occupancy_leaf->buffer().data()) {}

    LeafT* tsdf;
    LeafT* weight;
    LeafT* occupancy;
    float* D;  // the leaves' values, indexed by openvdb::Index offset
    float* W;
    float* L;
};

class VoxelUpdate {
  public:
    explicit VoxelUpdate(const VolumeConfig& config)
        : l_min_(static_cast<float>(config.log_odds_min)),
          l_max_(static_cast<float>(config.log_odds_max)),
          w_max_(static_cast<float>(config.max_weight)),
          decay_below_(static_cast<float>(config.decay_below_log_odds)),
          truncation_m_(static_cast<float>(config.TruncationM())),
          free_decay_(static_cast<float>(config.free_decay)),
          gating_(config.volumetric_multipath) {}

    // Occupancy change `dl` (Eq. 2); a TSDF sample `sdf` of weight `w` (Eq. 3; none when
    // w <= 0); then occupancy gating (Eq. 4).
    void Apply(const BlockLeaves& b, openvdb::Index off, float dl, float w, float sdf) const {
        const float l = std::clamp(b.L[off] + dl, l_min_, l_max_);
        b.L[off] = l;
        b.occupancy->setActiveState(off, true);
        float W = b.W[off];
        float D = b.D[off];
        if (w > 0.0f) {  // Eq. (3)
            D = (W * D + w * sdf) / (W + w);
            W = std::min(W + w, w_max_);
        } else if (W <= 0.0f) {
            return;
        }
        // Eq. (4): free by occupancy but behind a surface by the TSDF. Voxels in front of a
        // surface (D >= 0) are free on both counts and keep the positive side of real walls.
        if (gating_ && l < decay_below_ && D < 0.0f) W *= free_decay_;
        const bool keep = W >= 1e-3f;
        b.W[off] = keep ? W : 0.0f;
        b.D[off] = keep ? D : truncation_m_;
        b.weight->setActiveState(off, keep);
        b.tsdf->setActiveState(off, keep);
    }

  private:
    float l_min_, l_max_, w_max_, decay_below_, truncation_m_, free_decay_;
    bool gating_;
};

}  // namespace sonarmap::volume
