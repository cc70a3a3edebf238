#include "base/rng.h"

#include <set>

#include "gtest/gtest.h"

namespace rmarl {
namespace {

TEST(RngTest, SameSeedAndStreamGiveTheSameSequence) {
  Rng a(42, 3), b(42, 3);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.NextU64(), b.NextU64());
}

TEST(RngTest, DifferentSeedsOrStreamsGiveDifferentSequences) {
  Rng base(42, 1), other_seed(43, 1), other_stream(42, 2);
  const uint64_t x = base.NextU64();
  EXPECT_NE(x, other_seed.NextU64());
  EXPECT_NE(x, other_stream.NextU64());
}

TEST(RngTest, ReseedingRestartsTheSequenceAndDropsTheCachedNormal) {
  Rng rng(5);
  const double first = rng.Normal();
  rng.Normal();
  rng.Normal();  // Leaves a cached spare behind.
  rng.Seed(5);
  EXPECT_EQ(rng.Normal(), first);
}

TEST(RngTest, UniformStaysInItsHalfOpenRange) {
  Rng rng(1);
  double lo = 1, hi = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = rng.Uniform(-0.9, 0.9);
    ASSERT_GE(u, -0.9);
    ASSERT_LT(u, 0.9);
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  EXPECT_LT(lo, -0.899);
  EXPECT_GT(hi, 0.899);
}

TEST(RngTest, UniformIntCoversExactlyItsRange) {
  Rng rng(2);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 30000; ++i) {
    const uint64_t k = rng.UniformInt(3);
    ASSERT_LT(k, 3u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

TEST(RngTest, DerivedSeedsAreDistinct) {
  std::set<uint64_t> seen;
  for (uint64_t base : {0ULL, 1ULL, 12345ULL}) {
    for (uint64_t k = 0; k < 1000; ++k) seen.insert(DeriveSeed(base, k));
  }
  EXPECT_EQ(seen.size(), 3000u);
}

}  // namespace
}  // namespace rmarl
