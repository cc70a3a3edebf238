// SleepWatchingChannel, the retry loops' backoff: it ends at its deadline, and at once when
// its stop condition holds, whatever the channel's state.
#include <atomic>

#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "rpc/channel.h"

namespace rmarl {
namespace {

// Nothing listens on port 1 of loopback: the channel fails its connects and keeps retrying.
std::shared_ptr<grpc::Channel> DeadChannel() { return MakeChannel("127.0.0.1:1"); }

TEST(SleepWatchingChannelTest, SleepsUntilItsDeadline) {
  auto channel = DeadChannel();
  const absl::Time until = absl::Now() + absl::Milliseconds(300);
  SleepWatchingChannel(*channel, until);
  EXPECT_GE(absl::Now(), until);
}

TEST(SleepWatchingChannelTest, StopEndsItBeforeTheDeadline) {
  auto channel = DeadChannel();
  std::atomic<int> asked{0};
  const absl::Time until = absl::Now() + absl::Hours(1);  // The test's timeout, were it ignored.
  SleepWatchingChannel(*channel, until, [&] { return ++asked >= 3; });
  EXPECT_EQ(asked.load(), 3);  // Asked again after each watch slice, and not after it held.
  EXPECT_LT(absl::Now(), until);
}

TEST(SleepWatchingChannelTest, APastDeadlineDoesNotWait) {
  auto channel = DeadChannel();
  int asked = 0;
  SleepWatchingChannel(*channel, absl::Now() - absl::Seconds(1), [&] { return ++asked > 100; });
  EXPECT_EQ(asked, 0);  // The deadline is checked first: nothing to do, not even a stop check.
}

}  // namespace
}  // namespace rmarl
