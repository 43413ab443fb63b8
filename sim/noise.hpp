// Seeded 3D value noise for rough surfaces (cave walls, pillars, seabeds).
//
// Value noise: a pseudo-random value in [-1, 1] at every integer lattice point (a hash of the
// point and the seed), blended inside each unit cell with the quintic fade
//   f(t) = 6 t^5 - 15 t^4 + 10 t^3,
// which makes the field C2 (no creases on the mesh). Fbm sums octaves i = 0..n-1 of frequency
// 2^i and amplitude 2^-i, divided by the sum of amplitudes so the result stays in [-1, 1]
// (typical values within +-0.5). The hash is our own splitmix64 mix, so the same seed gives
// the same surface with every compiler and standard library.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace sonarmap::sim {

class ValueNoise {
  public:
    explicit ValueNoise(std::uint64_t seed) : seed_(seed) {}

    // Noise at `p` (lattice spacing 1), in [-1, 1].
    double Sample(const Eigen::Vector3d& p) const;
    // Sum of `octaves` octaves, normalised to [-1, 1]; each octave is shifted so octaves are
    // uncorrelated.
    double Fbm(const Eigen::Vector3d& p, int octaves) const;

  private:
    double Lattice(std::int64_t x, std::int64_t y, std::int64_t z) const;

    std::uint64_t seed_;
};

}  // namespace sonarmap::sim
