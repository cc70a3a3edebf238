// Hashes that are the same in every process and on every machine (absl::Hash is seeded per
// process, so it must not name anything that outlives one).
#ifndef RMARL_BASE_STABLE_HASH_H_
#define RMARL_BASE_STABLE_HASH_H_

#include <cstdint>
#include <string_view>

namespace rmarl {

// 64-bit FNV-1a.
constexpr uint64_t Fnv1a64(std::string_view bytes) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// An actor id from a host name (one per container or pod replica): the same after every
// restart, odd and below 2^47 (never 0, exact as a double in JSON).
constexpr uint64_t StableActorId(std::string_view host) {
  return (Fnv1a64(host) & 0x7fffffffffffULL) | 1;
}

}  // namespace rmarl

#endif  // RMARL_BASE_STABLE_HASH_H_
