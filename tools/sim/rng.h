#pragma once
// Deterministic random numbers for the simulator. std::*_distribution differ between standard
// libraries, so the simulator draws everything from these few formulas: a dataset rendered
// from one seed is byte-identical wherever it is built. Per-pixel noise uses the counter-based
// hash, so it does not depend on how rows are split between threads.

#include <cmath>
#include <cstdint>

namespace pv::sim {

constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

constexpr std::uint64_t hash64(std::uint64_t a, std::uint64_t b) { return mix64(mix64(a) ^ (b + 0x632be59bd9b4e019ULL)); }

// Uniform in [0, 1) from a 64-bit hash.
inline double unitFromBits(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(mix64(seed)) {}

  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix64(state_);
  }
  double uniform() { return unitFromBits(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Integer in [lo, hi], both inclusive.
  int uniformInt(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1)); }
  bool chance(double p) { return uniform() < p; }
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // An independent stream for a sub-task (one box, one image), stable whatever is drawn here.
  Rng fork(std::uint64_t tag) const { return Rng(hash64(state_, tag)); }

 private:
  std::uint64_t state_;
};

}  // namespace pv::sim
