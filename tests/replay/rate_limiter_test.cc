#include "replay/rate_limiter.h"

#include <thread>

#include "absl/synchronization/notification.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "replay/table.h"
#include "tests/replay/test_util.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::replay {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;
using namespace ::rmarl::replay::testing;

TEST(RateLimiterTest, WarmUpAdmitsInsertsUntilMinSizeAndHoldsSamples) {
  RateLimiter l({/*samples_per_insert=*/2.0, /*min_size_to_sample=*/10, /*error_buffer=*/0.0});
  EXPECT_TRUE(l.CanInsert(10, /*table_size=*/0));
  EXPECT_FALSE(l.CanSample(1, /*table_size=*/9));
  l.Inserted(10);
  EXPECT_FALSE(l.CanSample(1, 10));  // diff 20 - 1 < min_diff 20 with no buffer.
  EXPECT_FALSE(l.CanInsert(1, 10));  // (11 * 2) - 0 = 22 > max_diff 20.
}

TEST(RateLimiterTest, KeepsTheSampleToInsertDiffWithinTheErrorBuffer) {
  // offset = 2 * 10 = 20: diff must stay in [15, 25].
  RateLimiter l({2.0, 10, 5.0});
  EXPECT_EQ(l.min_diff(), 15);
  EXPECT_EQ(l.max_diff(), 25);
  l.Inserted(10);
  EXPECT_TRUE(l.CanSample(5, 10));   // 20 - 5 = 15.
  EXPECT_FALSE(l.CanSample(6, 10));  // 14 < 15.
  EXPECT_TRUE(l.CanInsert(2, 10));   // 24 <= 25.
  EXPECT_FALSE(l.CanInsert(3, 10));  // 26 > 25.
  l.Sampled(5);
  EXPECT_TRUE(l.CanInsert(5, 10));  // 30 - 5 = 25.
  EXPECT_FALSE(l.CanSample(1, 10));
}

TEST(RateLimiterTest, NeverSamplesABatchLargerThanTheTable) {
  RateLimiter l({1.0, 1, 1e9});
  l.Inserted(5);
  EXPECT_TRUE(l.CanSample(5, 5));
  EXPECT_FALSE(l.CanSample(6, 5));
}

TEST(RateLimiterTest, ReferenceScheduleIsTenPointTwoFourSamplesPerInsert) {
  RateLimiter l({1024.0 / 100.0, 25'600, 25'600});
  l.Inserted(25'600);
  EXPECT_TRUE(l.CanSample(1024, 25'600));
  // A sampler as fast as it may be, and 100 inserts between its attempts: once the
  // error buffer's slack is used up, every 100 inserts pay for one batch of 1024.
  auto round = [&] {
    while (l.CanSample(1024, 25'600)) l.Sampled(1024);
    ASSERT_TRUE(l.CanInsert(100, 25'600));
    l.Inserted(100);
  };
  for (int i = 0; i < 100; ++i) round();
  const double s0 = l.samples(), i0 = l.inserts();
  for (int i = 0; i < 10'000; ++i) round();
  EXPECT_NEAR((l.samples() - s0) / (l.inserts() - i0), 10.24, 0.01);
  EXPECT_GE(l.diff(), l.min_diff());
  EXPECT_LE(l.diff(), l.max_diff());
}

TEST(RateLimiterTest, OptionsValidateNamesTheField) {
  EXPECT_THAT(RateLimiterOptions({0.0, 1, 0}).Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("samples_per_insert")));
  EXPECT_THAT(RateLimiterOptions({1.0, 0, 0}).Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("min_size_to_sample")));
  EXPECT_THAT(RateLimiterOptions({1.0, 1, -1}).Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("error_buffer")));
}

// The limiter inside a Table: blocked calls wait, wake, and time out.

TEST(TableRateLimitTest, BlockedSampleWakesWhenEnoughIsInserted) {
  auto table = *Table::Create(SmallTable(100, /*spi=*/1.0, /*min_size=*/10));
  Batch batch(table->columns(), 4);
  absl::Notification started, done;
  absl::Status result;
  std::thread sampler([&] {
    started.Notify();
    result = table->Sample(4, absl::Now() + absl::Seconds(30), batch.ptrs).status();
    done.Notify();
  });
  started.WaitForNotification();
  // Bounded poll until the sampler is really blocked in the limiter.
  for (int i = 0; i < 5000; ++i) {
    v1::ReplayInfo info;
    table->FillInfo(&info);
    if (info.rate_limiter().samples_waiting() == 1) break;
    absl::SleepFor(absl::Milliseconds(1));
  }
  EXPECT_FALSE(done.HasBeenNotified());
  const v1::TransitionChunk chunk = MakeChunk(table->options().schema, 1, 0, 10, 0.0f);
  ASSERT_TRUE(table->Insert({1, 1, 0}, false, View(chunk), absl::Now() + absl::Seconds(5)).ok());
  ASSERT_TRUE(done.WaitForNotificationWithTimeout(absl::Seconds(30)));
  sampler.join();
  EXPECT_TRUE(result.ok()) << result;
}

TEST(TableRateLimitTest, InsertsBeyondTheRatioTimeOutWithDeadlineExceeded) {
  auto table = *Table::Create(SmallTable(100, /*spi=*/1.0, /*min_size=*/10, /*eb=*/0.0));
  const v1::Schema& schema = table->options().schema;
  const v1::TransitionChunk first = MakeChunk(schema, 1, 0, 10, 0.0f);
  ASSERT_TRUE(table->Insert({1, 1, 0}, false, View(first), absl::Now() + absl::Seconds(5)).ok());
  const v1::TransitionChunk second = MakeChunk(schema, 1, 1, 1, 0.0f);
  EXPECT_THAT(table->Insert({1, 1, 1}, false, View(second), absl::Now() + absl::Milliseconds(30)),
              StatusIs(absl::StatusCode::kDeadlineExceeded, HasSubstr("rate limiter")));
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.rate_limiter().insert_timeouts(), 1u);
  EXPECT_GE(info.rate_limiter().insert_blocked_ns(), 20'000'000);
  EXPECT_EQ(info.size(), 10);  // Nothing of the timed-out chunk was stored.
  EXPECT_EQ(info.actors(0).last_sequence(), 0u);
}

TEST(TableRateLimitTest, SamplesOfAnEmptyTableTimeOut) {
  auto table = *Table::Create(SmallTable(100));
  Batch batch(table->columns(), 1);
  EXPECT_THAT(table->Sample(1, absl::Now() + absl::Milliseconds(20), batch.ptrs),
              StatusIs(absl::StatusCode::kDeadlineExceeded));
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.rate_limiter().sample_timeouts(), 1u);
}

TEST(TableRateLimitTest, CloseReleasesEveryWaiterWithUnavailable) {
  auto table = *Table::Create(SmallTable(100, 1.0, 10));
  Batch batch(table->columns(), 1);
  absl::Notification started;
  absl::Status result;
  std::thread sampler([&] {
    started.Notify();
    result = table->Sample(1, absl::InfiniteFuture(), batch.ptrs).status();
  });
  started.WaitForNotification();
  table->Close();
  sampler.join();
  EXPECT_THAT(result, StatusIs(absl::StatusCode::kUnavailable, HasSubstr("closed")));
}

}  // namespace
}  // namespace rmarl::replay
