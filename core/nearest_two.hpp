// The running nearest and second-nearest squared distance of a nearest-point search that
// offers its candidates one at a time (frontend::VoxelHashMap, backend::SurfelMap). The second
// distance bounds every other candidate, which the searches' memos need; a tie with the nearest
// becomes the second (so a tie leaves a memo no margin), and of equal candidates the first
// offered stays the nearest. Branch-free: the searches' inner loops run it per point.
#pragma once

#include <algorithm>

namespace sonarmap {

template <typename Real>
struct NearestTwo {
    Real best2;
    Real second2;

    // True when d2 is the new nearest (strictly nearer than the one so far).
    bool Offer(Real d2) {
        const bool nearer = d2 < best2;
        second2 = std::min(second2, std::max(best2, d2));
        best2 = std::min(best2, d2);
        return nearer;
    }
    // A lower bound on the candidates a search skips (a voxel wholly farther than best2).
    void Bound(Real bound2) { second2 = std::min(second2, bound2); }
};

}  // namespace sonarmap
