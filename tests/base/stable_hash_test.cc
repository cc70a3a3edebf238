// Stable hashes: the published FNV-1a test vectors, and actor ids that survive restarts.
#include "base/stable_hash.h"

#include "gtest/gtest.h"

namespace rmarl {
namespace {

TEST(StableHashTest, Fnv1a64MatchesThePublishedVectors) {
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ULL);  // The offset basis.
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ULL);
}

TEST(StableHashTest, ActorIdsAreOddBelow2To47AndDependOnlyOnTheHost) {
  // (0xaf63dc4c8601ec8c & (2^47 - 1)) | 1, by hand.
  EXPECT_EQ(StableActorId("a"), 0x5c4c8601ec8dULL);
  EXPECT_EQ(StableActorId("actor-0"), StableActorId("actor-0"));
  EXPECT_NE(StableActorId("actor-0"), StableActorId("actor-1"));
  for (const char* host : {"", "x", "rmarl-actor-7", "a-much-longer-host-name.cluster.local"}) {
    EXPECT_EQ(StableActorId(host) % 2, 1u) << host;
    EXPECT_LT(StableActorId(host), uint64_t{1} << 47) << host;
  }
}

}  // namespace
}  // namespace rmarl
