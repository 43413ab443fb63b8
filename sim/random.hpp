// Deterministic random numbers for the simulator: splitmix64 streams keyed by (seed, purpose,
// index), so a scan's noise does not depend on which thread drew it or in which order. We use
// our own draws rather than std:: distributions, whose output differs between standard
// libraries: the same seed must give a byte-identical dataset everywhere.
#pragma once

#include <cmath>
#include <cstdint>

namespace sonarmap::sim {

inline std::uint64_t SplitMix64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// Keys a stream from a seed and up to three integers (purpose, scan, pixel).
inline std::uint64_t StreamKey(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0,
                               std::uint64_t c = 0) {
    return SplitMix64(SplitMix64(SplitMix64(seed ^ SplitMix64(a)) ^ b) ^ c);
}

class Rng {
  public:
    explicit Rng(std::uint64_t key) : state_(key) {}

    std::uint64_t NextU64() {
        state_ += 0x9E3779B97F4A7C15ull;
        std::uint64_t z = state_;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    // Uniform in [0, 1).
    double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
    double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
    // Standard normal (Box-Muller, one value a call).
    double Gaussian() {
        const double u1 = 1.0 - Uniform();  // (0, 1]
        const double u2 = Uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }
    // Exponential with mean 1.
    double Exponential() { return -std::log(1.0 - Uniform()); }

  private:
    std::uint64_t state_;
};

}  // namespace sonarmap::sim
