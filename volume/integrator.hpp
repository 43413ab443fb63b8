// Internal to volume/: integrates one prepared scan into the grids (docs/volume.md, Eqs. 1-7).
#pragma once

#include <cstddef>

#include "core/sensor_model.hpp"
#include "volume/beam_cone.hpp"
#include "volume/block_classifier.hpp"
#include "volume/prepared_scan.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

struct Grids;

struct BlockCounts {
    size_t fine_blocks = 0;    // 8^3 blocks updated voxel by voxel
    size_t coarse_blocks = 0;  // 8^3 blocks updated as one free-space tile
    size_t voxels_updated = 0;
};

// Parallel over blocks in the calling TBB arena. Leaves are created serially first; each
// parallel task then writes only the leaves of its own block, so no tree is shared for writing.
// `shortcuts` (volume/block_classifier.hpp) change the work, not the grids.
BlockCounts IntegrateScan(const PreparedScan& scan, const SensorModel& sensor,
                          const VolumeConfig& config, const BeamCone& cone, Grids* grids,
                          const Shortcuts& shortcuts = {});

}  // namespace sonarmap::volume
