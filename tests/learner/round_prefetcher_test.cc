// The learner's round prefetcher against an in-process replay server on loopback.
#include "learner/round_prefetcher.h"

#include <atomic>
#include <filesystem>

#include "config/config.h"
#include "gtest/gtest.h"
#include "replay/server.h"
#include "tests/replay/test_util.h"
#include "tests/testing/tcp_proxy.h"

namespace rmarl::learner {
namespace {

using replay::ReplayServer;
using replay::ReplayServerOptions;
using replay::testing::MakeChunk;
using replay::testing::SchemaFor;
using replay::testing::Soon;
using replay::testing::View;

std::unique_ptr<ReplayServer> StartReplay(const std::string& name, int port = 0) {
  const std::string dir = ::testing::TempDir() + "rmarl_prefetch_" + name;
  std::filesystem::remove_all(dir);
  ReplayServerOptions options;
  // A limiter that never ends a blocked call on its own (timeout_ms: 10 minutes), so only a
  // working cancel lets Stop() return.
  options.config = *ParseExperimentConfig(
      "", {"replay.capacity=10000", "replay.max_chunk_transitions=1000",
           "replay.rate_limiter.min_size_to_sample=10", "replay.rate_limiter.error_buffer=1e9",
           "replay.rate_limiter.timeout_ms=600000", "limits.max_timeout_ms=600000",
           "replay.checkpoint_interval_s=0",
           "actors.chunk_transitions=100", "algorithm.batch_size=10",
           "algorithm.learning_starts=10"});
  options.listen = "127.0.0.1:" + std::to_string(port);
  options.checkpoint_dir = dir;
  absl::StatusOr<std::unique_ptr<ReplayServer>> server = ReplayServer::Start(options);
  return server.ok() ? *std::move(server) : nullptr;
}

void Fill(ReplayServer& server, int64_t rows) {
  const v1::TransitionChunk chunk = MakeChunk(SchemaFor("simple_spread"), 1, 0, rows, 0.f);
  ASSERT_TRUE(server.table().Insert({1, 1, 0}, false, View(chunk), Soon()).ok());
}

uint64_t Sampled(ReplayServer& server) {
  v1::ReplayInfo info;
  server.table().FillInfo(&info);
  return info.total_sampled();
}

std::string Address(const ReplayServer& server) {
  return "127.0.0.1:" + std::to_string(server.port());
}

TEST(RoundPrefetcherTest, DeliversRoundsOfTheRequestedRowsAndReportsTableInserts) {
  std::unique_ptr<ReplayServer> server = StartReplay("rounds");
  ASSERT_NE(server, nullptr);
  Fill(*server, 500);
  std::atomic<uint64_t> inserts{0};
  RoundPrefetcher prefetcher({Address(*server), 30}, [&](uint64_t n) { inserts = n; });
  prefetcher.Start();
  const std::vector<ColumnSpec> specs = ColumnsOf(SchemaFor("simple_spread"));
  for (int round = 0; round < 5; ++round) {
    std::shared_ptr<v1::SampleBatch> b = prefetcher.Pop(absl::Seconds(30));
    ASSERT_NE(b, nullptr) << "round " << round;
    const std::vector<const v1::Tensor*> tensors = TensorsOf(b->columns());
    ASSERT_EQ(tensors.size(), specs.size());
    for (size_t c = 0; c < specs.size(); ++c) {
      EXPECT_EQ(tensors[c]->data().size(), 30u * specs[c].width * sizeof(float)) << c;
    }
    EXPECT_EQ(b->table_inserts(), 500u);
  }
  EXPECT_EQ(inserts.load(), 500u);
  prefetcher.Stop();
  EXPECT_EQ(prefetcher.Pop(absl::ZeroDuration()), nullptr);  // Nothing after Stop.
}

TEST(RoundPrefetcherTest, NeverDrawsMoreThanQueueDepthPlusOneRoundsAhead) {
  std::unique_ptr<ReplayServer> server = StartReplay("ahead");
  ASSERT_NE(server, nullptr);
  Fill(*server, 1000);  // Enough for 33 rounds: only the prefetcher's bound stops it.
  RoundPrefetcher prefetcher({Address(*server), 30, /*queue_depth=*/2}, nullptr);
  prefetcher.Start();
  // The queue fills (two rounds) and the thread holds a third, waiting for room.
  for (int i = 0; i < 2000 && Sampled(*server) < 90; ++i) absl::SleepFor(absl::Milliseconds(5));
  ASSERT_EQ(Sampled(*server), 90u);
  absl::SleepFor(absl::Milliseconds(300));  // Time to overrun, if it would.
  EXPECT_EQ(Sampled(*server), 90u);
  // Each round taken lets exactly one more be drawn.
  ASSERT_NE(prefetcher.Pop(absl::Seconds(30)), nullptr);
  for (int i = 0; i < 2000 && Sampled(*server) < 120; ++i) absl::SleepFor(absl::Milliseconds(5));
  absl::SleepFor(absl::Milliseconds(300));
  EXPECT_EQ(Sampled(*server), 120u);
}

TEST(RoundPrefetcherTest, StopCancelsACallTheRateLimiterHolds) {
  std::unique_ptr<ReplayServer> server = StartReplay("cancel");
  ASSERT_NE(server, nullptr);  // Empty: every Sample waits in the limiter (10 minutes).
  RoundPrefetcher prefetcher({Address(*server), 30}, nullptr);
  prefetcher.Start();
  EXPECT_EQ(prefetcher.Pop(absl::Milliseconds(100)), nullptr);
  prefetcher.Stop();  // Returns only if the blocked call is cancelled (else ctest times out).
  EXPECT_EQ(prefetcher.reconnects(), 0u);  // A cancel is not an error to back off from.
}

TEST(RoundPrefetcherTest, ReconnectsUntilTheReplayServerIsBack) {
  std::unique_ptr<ReplayServer> first = StartReplay("back1");
  ASSERT_NE(first, nullptr);
  const int port = first->port();
  ASSERT_TRUE(first->Shutdown().ok());
  first.reset();
  RoundPrefetcherOptions options{"127.0.0.1:" + std::to_string(port), 30};
  options.min_backoff = absl::Milliseconds(10);
  options.max_backoff = absl::Milliseconds(50);
  RoundPrefetcher prefetcher(options, nullptr);
  prefetcher.Start();
  for (int i = 0; i < 2000 && prefetcher.reconnects() == 0; ++i) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  ASSERT_GT(prefetcher.reconnects(), 0u);
  std::unique_ptr<ReplayServer> again = StartReplay("back2", port);
  ASSERT_NE(again, nullptr) << "port " << port << " could not be bound again";
  Fill(*again, 100);
  EXPECT_NE(prefetcher.Pop(absl::Seconds(30)), nullptr);
}

TEST(RoundPrefetcherTest, AHalfOpenConnectionIsNoticedWithinTheDeadlineAndTrainingRecovers) {
  std::unique_ptr<ReplayServer> server = StartReplay("halfopen");
  ASSERT_NE(server, nullptr);
  Fill(*server, 1000);
  rmarl::testing::TcpProxy proxy(server->port());
  RoundPrefetcherOptions options{"127.0.0.1:" + std::to_string(proxy.port()), 30,
                                 /*queue_depth=*/1};
  options.call_timeout = absl::Seconds(2);
  options.rpc.keepalive_time = absl::Milliseconds(500);
  options.rpc.keepalive_timeout = absl::Milliseconds(500);
  options.min_backoff = absl::Milliseconds(10);
  options.max_backoff = absl::Milliseconds(100);
  RoundPrefetcher prefetcher(options, nullptr);
  prefetcher.Start();
  ASSERT_NE(prefetcher.Pop(absl::Seconds(30)), nullptr);
  proxy.Freeze();  // Nothing moves, nothing closes: the link is half-open.
  // Drain what was already on its way, then the next call hangs on the dead link until its
  // deadline or keepalive ends it (without either it would wait forever).
  for (int i = 0; i < 10 && prefetcher.Pop(absl::Milliseconds(100)) != nullptr; ++i) {
  }
  ASSERT_EQ(prefetcher.Pop(absl::Milliseconds(300)), nullptr) << "the proxy still forwards";
  for (int i = 0; i < 300 && prefetcher.failed_calls() == 0; ++i) {
    absl::SleepFor(absl::Milliseconds(100));  // 30 s at most: far past the 2 s deadline.
  }
  ASSERT_GT(prefetcher.failed_calls(), 0u);
  proxy.Thaw();
  EXPECT_NE(prefetcher.Pop(absl::Seconds(30)), nullptr);  // Rounds flow again.
}

}  // namespace
}  // namespace rmarl::learner
