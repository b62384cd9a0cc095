// Seeded randomness for the simulator: every random draw in engine/sim comes
// from here, so one seed gives the same scenario and the same frames, bit for
// bit, on every run (never std::random_device, never the time).
//
//   SplitMix64   Steele, Lea and Flood, "Fast splittable pseudorandom number
//                generators" (OOPSLA 2014); used to expand a seed into state.
//   Rng          xoshiro256** 1.0, Blackman and Vigna, "Scrambled linear
//                pseudorandom number generators" (ACM TOMS 2021).
//   GaussianTable  2^12 standard-normal quantiles at the bin midpoints, so a
//                normal draw is one table look-up indexed by 12 random bits
//                (16 KB: it stays in L1 while four draws per pixel hit it).
//
// Value types; not thread-safe (each renderer or builder owns its Rng).
#ifndef ANCHORING_SIM_SRC_RANDOM_H_
#define ANCHORING_SIM_SRC_RANDOM_H_

#include <array>
#include <cstdint>
#include <string_view>

namespace anchoring::sim {

/// One step of SplitMix64: advances `state` and returns a well-mixed word.
inline std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Mixes several words into one seed (order matters).
inline std::uint64_t MixSeed(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) {
  std::uint64_t s = a;
  std::uint64_t h = SplitMix64(s);
  s = h ^ b;
  h = SplitMix64(s);
  s = h ^ c;
  return SplitMix64(s);
}

/// FNV-1a of a name, to give each scenario its own random stream.
inline std::uint64_t NameHash(std::string_view name) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : name) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return h;
}

/// xoshiro256**: 256 bits of state, period 2^256 - 1, passes BigCrush.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    std::uint64_t s = seed;
    for (auto& word : state_) word = SplitMix64(s);
  }

  std::uint64_t Next() {
    const std::uint64_t result = Rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = Rotl(state_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [lo, hi], both included.
  int Int(int lo, int hi) { return lo + static_cast<int>(Next() % static_cast<std::uint64_t>(hi - lo + 1)); }
  /// True with probability p.
  bool Chance(double p) { return Uniform() < p; }
  /// -1 or +1.
  float Sign() { return (Next() >> 63) ? 1.0f : -1.0f; }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> state_;
};

/// Standard-normal samples by table look-up: entry i is the normal quantile of
/// (i + 0.5) / kSize, rescaled so that the table's variance is exactly 1.
/// The tails are cut at 3.4 sigma (0.07% of draws would lie beyond), which
/// neither the depth nor the colour noise needs.
class GaussianTable {
 public:
  static constexpr int kBits = 12;
  static constexpr int kSize = 1 << kBits;
  static constexpr std::uint64_t kMask = kSize - 1;

  /// The one shared table, built on first use (thread-safe static init).
  static const GaussianTable& Get();

  /// The sample that the low kBits random bits select.
  float operator[](std::uint64_t bits) const { return values_[bits & kMask]; }

 private:
  GaussianTable();
  std::array<float, kSize> values_;
};

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SRC_RANDOM_H_
