#pragma once
// Deterministic random numbers for the simulation. std::mt19937_64's output
// sequence is fixed by the C++ standard; the distributions are written here
// (not std::normal_distribution, whose algorithm is implementation-defined),
// so a seed gives the same numbers with any standard library. No allocation.

#include <cmath>
#include <cstdint>
#include <random>

namespace backdrive::hal::sim {

class SimRng {
 public:
  explicit SimRng(std::uint64_t seed = 1) noexcept : engine_(seed) {}
  void seed(std::uint64_t s) noexcept { engine_.seed(s); }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept {
    return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
  }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Standard normal by Box-Muller (one value per call, two uniforms consumed).
  double gaussian() noexcept {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  std::uint64_t next() noexcept { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

/// A seed derived from a base seed and a stream id (SplitMix64), so that each
/// consumer of the run's seed (sensors, environment) gets its own stream.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) noexcept {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace backdrive::hal::sim
