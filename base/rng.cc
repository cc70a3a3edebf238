#include "base/rng.h"

#include <cmath>

namespace rmarl {

uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

uint64_t DeriveSeed(uint64_t base, uint64_t index) {
  uint64_t state = base;
  const uint64_t a = SplitMix64(&state);
  state = a ^ (index * 0xd1342543de82ef95ULL + 0x2545f4914f6cdd1dULL);
  return SplitMix64(&state);
}

void Rng::Seed(uint64_t seed, uint64_t stream) {
  uint64_t state = seed ^ (stream * 0xa0761d6478bd642fULL);
  // Mix the stream in twice so that (seed, stream) and (seed', stream') rarely collide.
  state = SplitMix64(&state) ^ stream;
  for (uint64_t& word : s_) word = SplitMix64(&state);
  has_spare_ = false;
  spare_ = 0.0;
}

double Rng::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * Uniform() - 1.0;
    v = 2.0 * Uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double scale = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * scale;
  has_spare_ = true;
  return u * scale;
}

}  // namespace rmarl
