#include "sim/noise.hpp"

#include <cmath>

#include "sim/random.hpp"

namespace sonarmap::sim {
namespace {

double Fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

}  // namespace

double ValueNoise::Lattice(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::uint64_t key =
        StreamKey(seed_, static_cast<std::uint64_t>(x), static_cast<std::uint64_t>(y),
                  static_cast<std::uint64_t>(z));
    return static_cast<double>(key >> 11) * 0x1.0p-52 - 1.0;
}

double ValueNoise::Sample(const Eigen::Vector3d& p) const {
    const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
    const auto ix = static_cast<std::int64_t>(fx);
    const auto iy = static_cast<std::int64_t>(fy);
    const auto iz = static_cast<std::int64_t>(fz);
    const double u = Fade(p.x() - fx), v = Fade(p.y() - fy), w = Fade(p.z() - fz);
    // Trilinear blend of the 8 corner values with faded weights.
    double sum = 0.0;
    for (int dz = 0; dz < 2; ++dz) {
        for (int dy = 0; dy < 2; ++dy) {
            for (int dx = 0; dx < 2; ++dx) {
                const double weight = (dx ? u : 1.0 - u) * (dy ? v : 1.0 - v) * (dz ? w : 1.0 - w);
                sum += weight * Lattice(ix + dx, iy + dy, iz + dz);
            }
        }
    }
    return sum;
}

double ValueNoise::Fbm(const Eigen::Vector3d& p, int octaves) const {
    double sum = 0.0, norm = 0.0, amplitude = 1.0, frequency = 1.0;
    for (int i = 0; i < octaves; ++i) {
        // A fixed irrational shift per octave decorrelates the lattices.
        const Eigen::Vector3d shift = Eigen::Vector3d(17.31, -41.77, 29.13) * i;
        sum += amplitude * Sample(p * frequency + shift);
        norm += amplitude;
        amplitude *= 0.5;
        frequency *= 2.0;
    }
    return norm > 0.0 ? sum / norm : 0.0;
}

}  // namespace sonarmap::sim
