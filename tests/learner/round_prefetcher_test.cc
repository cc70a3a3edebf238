// The learner's round prefetcher against an in-process replay server: over loopback (the Sample
// RPC), and drawing from the server's table directly (a replay server the learner hosts).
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

// Over the Sample RPC, or from the table of a replay server in the same process.
enum class Feed { kRpc, kLocalTable };

class RoundPrefetcherFeedTest : public ::testing::TestWithParam<Feed> {
 protected:
  static RoundPrefetcherOptions Options(ReplayServer& server, int64_t rows, size_t depth = 2) {
    RoundPrefetcherOptions o{Address(server), rows, depth};
    if (GetParam() == Feed::kLocalTable) o.local_table = &server.table();
    return o;
  }
};

INSTANTIATE_TEST_SUITE_P(Feeds, RoundPrefetcherFeedTest, ::testing::Values(Feed::kRpc, Feed::kLocalTable),
                         [](const ::testing::TestParamInfo<Feed>& i) {
                           return i.param == Feed::kRpc ? "Rpc" : "LocalTable";
                         });

TEST_P(RoundPrefetcherFeedTest, DeliversRoundsOfTheRequestedRowsAndReportsTableInserts) {
  std::unique_ptr<ReplayServer> server = StartReplay("rounds");
  ASSERT_NE(server, nullptr);
  Fill(*server, 500);  // Row r holds r + 0.0 in every value column.
  std::atomic<uint64_t> inserts{0};
  auto prefetcher =
      std::make_unique<RoundPrefetcher>(Options(*server, 30), [&](uint64_t n) { inserts = n; });
  prefetcher->Start();
  const std::vector<ColumnSpec> specs = ColumnsOf(SchemaFor("simple_spread"));
  std::shared_ptr<v1::SampleBatch> last;
  for (int round = 0; round < 12; ++round) {  // More than the recycling pool holds.
    std::shared_ptr<v1::SampleBatch> b = prefetcher->Pop(absl::Seconds(30));
    ASSERT_NE(b, nullptr) << "round " << round;
    const std::vector<const v1::Tensor*> tensors = TensorsOf(b->columns());
    ASSERT_EQ(tensors.size(), specs.size());
    for (size_t c = 0; c < specs.size(); ++c) {
      EXPECT_EQ(tensors[c]->data().size(), 30u * specs[c].width * sizeof(float)) << c;
    }
    // Every row is one whole table row: each value column holds its row's number.
    const float* first = reinterpret_cast<const float*>(tensors[0]->data().data());
    for (int64_t r = 0; r < 30; ++r) {
      const float row = first[r * specs[0].width];
      ASSERT_TRUE(row >= 0 && row < 500 && row == static_cast<int64_t>(row)) << row;
      for (size_t c = 0; c + 2 < specs.size(); ++c) {
        const float* v = reinterpret_cast<const float*>(tensors[c]->data().data());
        for (int j = 0; j < specs[c].width; ++j) {
          ASSERT_EQ(v[r * specs[c].width + j], row) << "round " << round << " row " << r;
        }
      }
    }
    EXPECT_EQ(b->table_inserts(), 500u);
    EXPECT_EQ(b->table_size(), 500);
    last = std::move(b);
  }
  EXPECT_EQ(inserts.load(), 500u);
  prefetcher->Stop();
  EXPECT_EQ(prefetcher->Pop(absl::ZeroDuration()), nullptr);  // Nothing after Stop.
  prefetcher.reset();  // A round the learner still holds outlives the prefetcher.
  EXPECT_EQ(TensorsOf(last->columns())[0]->data().size(), 30u * specs[0].width * sizeof(float));
}

TEST_P(RoundPrefetcherFeedTest, NeverDrawsMoreThanQueueDepthPlusOneRoundsAhead) {
  std::unique_ptr<ReplayServer> server = StartReplay("ahead");
  ASSERT_NE(server, nullptr);
  Fill(*server, 1000);  // Enough for 33 rounds: only the prefetcher's bound stops it.
  RoundPrefetcher prefetcher(Options(*server, 30, /*queue_depth=*/2), nullptr);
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

TEST_P(RoundPrefetcherFeedTest, StopCancelsACallTheRateLimiterHolds) {
  std::unique_ptr<ReplayServer> server = StartReplay("cancel");
  ASSERT_NE(server, nullptr);  // Empty: every Sample waits in the limiter (10 minutes).
  RoundPrefetcher prefetcher(Options(*server, 30), nullptr);
  prefetcher.Start();
  EXPECT_EQ(prefetcher.Pop(absl::Milliseconds(100)), nullptr);
  prefetcher.Stop();  // Returns only if the blocked call is cancelled (else ctest times out).
  EXPECT_EQ(prefetcher.reconnects(), 0u);  // A cancel is not an error to back off from.
}

// The hosted server shutting down first (its table closed) is retried with backoff, as a
// replay server away is, and Stop() still returns at once.
TEST(RoundPrefetcherTest, ALocalTableThatClosesIsRetriedAndStopStillReturns) {
  std::unique_ptr<ReplayServer> server = StartReplay("closed");
  ASSERT_NE(server, nullptr);
  RoundPrefetcherOptions o{Address(*server), 30};
  o.local_table = &server->table();
  o.min_backoff = absl::Milliseconds(5);
  o.max_backoff = absl::Milliseconds(20);
  RoundPrefetcher prefetcher(o, nullptr);
  prefetcher.Start();
  ASSERT_TRUE(server->Shutdown().ok());  // Wakes the draw the empty table's limiter holds.
  for (int i = 0; i < 2000 && prefetcher.reconnects() < 2; ++i) absl::SleepFor(absl::Milliseconds(5));
  EXPECT_GE(prefetcher.reconnects(), 2u);
  EXPECT_EQ(prefetcher.Pop(absl::Milliseconds(10)), nullptr);
  prefetcher.Stop();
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
