// Rng: a small, fast, seedable pseudo-random generator for the particle games.
//
// xoshiro256** (Blackman & Vigna) seeded through splitmix64, so that any uint64 seed, and any
// (seed, stream) pair, gives an independent well-mixed state. Value type; not thread-safe
// (each env owns its own). The sequence for a given seed is fixed across platforms: it uses
// only integer arithmetic plus exact conversions to double (numpy parity is not a goal).
#ifndef RMARL_BASE_RNG_H_
#define RMARL_BASE_RNG_H_

#include <cstdint>

namespace rmarl {

// One splitmix64 step: advances *state and returns a well-mixed 64-bit value.
uint64_t SplitMix64(uint64_t* state);

// Derives the seed of sub-stream `index` from `base` (e.g. env k of a VectorEnv).
uint64_t DeriveSeed(uint64_t base, uint64_t index);

class Rng {
 public:
  explicit Rng(uint64_t seed = 0, uint64_t stream = 0) { Seed(seed, stream); }

  void Seed(uint64_t seed, uint64_t stream = 0);

  uint64_t NextU64() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // Uniform double in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

  // Uniform double in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

  // Uniform integer in [0, n) for n >= 1 (Lemire's multiply-shift; bias < n / 2^64).
  uint64_t UniformInt(uint64_t n) {
    __extension__ using U128 = unsigned __int128;
    return static_cast<uint64_t>((static_cast<U128>(NextU64()) * n) >> 64);
  }

  // Standard normal N(0, 1) (Marsaglia polar method; caches the second value).
  double Normal();

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace rmarl

#endif  // RMARL_BASE_RNG_H_
