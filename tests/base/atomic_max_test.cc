#include "base/atomic_max.h"

#include <cstdint>
#include <thread>
#include <vector>

#include "gtest/gtest.h"

namespace rmarl {
namespace {

TEST(AtomicMaxTest, RaisesNeverLowers) {
  std::atomic<uint64_t> v{10};
  EXPECT_EQ(AtomicMax<uint64_t>(&v, 7), 10u);
  EXPECT_EQ(v.load(), 10u);
  EXPECT_EQ(AtomicMax<uint64_t>(&v, 12), 12u);
  EXPECT_EQ(v.load(), 12u);
}

// Two threads raise the same counter through interleaved values; a plain read-then-write
// "keep the maximum" can store a smaller value after a larger one. AtomicMax never does.
TEST(AtomicMaxTest, ConcurrentRaisesEndAtTheMaximumAndNeverGoBack) {
  std::atomic<uint64_t> v{0};
  std::atomic<bool> went_back{false};
  auto raise = [&](uint64_t start) {
    for (uint64_t k = start; k < 200000; k += 2) {
      const uint64_t after = AtomicMax<uint64_t>(&v, k);
      if (after < k) went_back = true;
    }
  };
  std::thread a(raise, 0), b(raise, 1);
  a.join();
  b.join();
  EXPECT_EQ(v.load(), 199999u);
  EXPECT_FALSE(went_back.load());
}

}  // namespace
}  // namespace rmarl
