// The actor's replay writer against an in-process replay server on loopback: acks, queueing
// while the server is away and resending in order, accept_gap after a server that lost acked
// chunks, and a permanent refusal.
#include "actor/writer.h"

#include <filesystem>

#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "replay/server.h"
#include "tests/replay/test_util.h"

namespace rmarl::actor {
namespace {

using replay::ReplayServer;
using replay::testing::MakeChunk;
using replay::testing::SchemaFor;
using ::testing::HasSubstr;

constexpr uint64_t kActor = 7, kIncarnation = 99;

std::string Dir(const std::string& name) {
  return ::testing::TempDir() + "rmarl_writer_" + name;
}

std::unique_ptr<ReplayServer> StartReplay(const std::string& dir, int port = 0) {
  replay::ReplayServerOptions options;
  options.config = *ParseExperimentConfig(
      "", {"replay.capacity=10000", "replay.max_chunk_transitions=1000",
           "replay.rate_limiter.min_size_to_sample=10", "replay.rate_limiter.error_buffer=1e9",
           "replay.checkpoint_interval_s=0", "actors.chunk_transitions=10",
           "algorithm.batch_size=10", "algorithm.learning_starts=10"});
  options.listen = "127.0.0.1:" + std::to_string(port);
  options.checkpoint_dir = dir;
  absl::StatusOr<std::unique_ptr<ReplayServer>> server = ReplayServer::Start(options);
  return server.ok() ? *std::move(server) : nullptr;
}

// A port nothing listens on (a server bound it, then stopped).
int FreePort(const std::string& dir) {
  std::unique_ptr<ReplayServer> s = StartReplay(dir);
  const int port = s->port();
  EXPECT_TRUE(s->Shutdown().ok());
  std::filesystem::remove_all(dir);
  return port;
}

WriterOptions Options(int port) {
  WriterOptions o;
  o.address = "127.0.0.1:" + std::to_string(port);
  o.actor_id = kActor;
  o.incarnation = kIncarnation;
  o.backoff_initial = absl::Milliseconds(10);
  o.backoff_max = absl::Milliseconds(100);
  return o;
}

absl::Status WriteRows(Writer& w, int64_t rows, const std::string& scenario = "simple_spread") {
  v1::TransitionChunk chunk = MakeChunk(SchemaFor(scenario), 0, 0, rows, 1.f);
  return w.Write(&chunk, absl::Now() + absl::Seconds(30));
}

absl::Time In30s() { return absl::Now() + absl::Seconds(30); }

TEST(WriterTest, AcksEveryChunkInOrderAndCountsItsTransitions) {
  std::filesystem::remove_all(Dir("acks"));
  std::unique_ptr<ReplayServer> server = StartReplay(Dir("acks"));
  ASSERT_NE(server, nullptr);
  Writer w(Options(server->port()));
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(WriteRows(w, 10).ok());
  ASSERT_TRUE(w.Flush(In30s()).ok());
  const WriterStats s = w.stats();
  EXPECT_EQ(s.chunks_acked, 5u);
  EXPECT_EQ(s.transitions_acked, 50u);
  EXPECT_EQ(s.unacked, 0);
  EXPECT_EQ(w.next_sequence(), 5u);
  EXPECT_EQ(server->table().size(), 50);
  EXPECT_EQ(server->table().NextExpectedSequence(kActor, kIncarnation), 5u);
}

TEST(WriterTest, QueuesWhileTheServerIsAwayAndResendsInOrderWhenItComes) {
  const int port = FreePort(Dir("away0"));
  Writer w(Options(port));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(WriteRows(w, 10).ok());  // Queued: room for 16.
  EXPECT_TRUE(absl::IsDeadlineExceeded(w.Flush(absl::Now() + absl::Milliseconds(200))));
  EXPECT_EQ(w.stats().unacked, 3);
  std::filesystem::remove_all(Dir("away"));
  std::unique_ptr<ReplayServer> server = StartReplay(Dir("away"), port);
  ASSERT_NE(server, nullptr) << "port " << port << " could not be bound again";
  ASSERT_TRUE(w.Flush(In30s()).ok());
  EXPECT_EQ(w.stats().chunks_acked, 3u);
  EXPECT_GE(w.stats().reconnects, 1u);
  EXPECT_EQ(server->table().size(), 30);
  EXPECT_EQ(server->table().NextExpectedSequence(kActor, kIncarnation), 3u);
}

TEST(WriterTest, AServerThatLostAckedChunksGetsTheNextOneWithAcceptGap) {
  const std::string dir = Dir("gap");
  std::filesystem::remove_all(dir);
  std::unique_ptr<ReplayServer> server = StartReplay(dir);
  ASSERT_NE(server, nullptr);
  const int port = server->port();
  Writer w(Options(port));
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(WriteRows(w, 10).ok());
  ASSERT_TRUE(w.Flush(In30s()).ok());
  ASSERT_TRUE(server->Checkpoint().ok());  // Knows sequences 0 and 1.
  std::filesystem::copy_file(dir + "/replay.ckpt", dir + "/old.ckpt");
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(WriteRows(w, 10).ok());
  ASSERT_TRUE(w.Flush(In30s()).ok());  // 2 and 3 acked...
  ASSERT_TRUE(server->Shutdown().ok());
  server.reset();
  std::filesystem::rename(dir + "/old.ckpt", dir + "/replay.ckpt");  // ...and lost.
  server = StartReplay(dir, port);
  ASSERT_NE(server, nullptr) << "port " << port << " could not be bound again";
  ASSERT_EQ(server->table().NextExpectedSequence(kActor, kIncarnation), 2u);
  ASSERT_TRUE(WriteRows(w, 10).ok());  // Sequence 4: a gap for this server.
  ASSERT_TRUE(w.Flush(In30s()).ok());
  EXPECT_EQ(w.stats().gaps_accepted, 1u);
  EXPECT_EQ(w.stats().chunks_acked, 5u);
  EXPECT_EQ(server->table().NextExpectedSequence(kActor, kIncarnation), 5u);
  EXPECT_EQ(server->table().size(), 30);
}

TEST(WriterTest, APermanentRefusalStopsTheWriterWithTheServersReason) {
  std::filesystem::remove_all(Dir("refused"));
  std::unique_ptr<ReplayServer> server = StartReplay(Dir("refused"));
  ASSERT_NE(server, nullptr);
  Writer w(Options(server->port()));
  ASSERT_TRUE(WriteRows(w, 10, "simple_push").ok());  // Another scenario's schema.
  const absl::Status flushed = w.Flush(In30s());
  EXPECT_EQ(flushed.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(flushed.message(), HasSubstr("replay server refused chunk 0"));
  EXPECT_EQ(WriteRows(w, 10).code(), absl::StatusCode::kInvalidArgument);  // And stays so.
  EXPECT_EQ(server->table().size(), 0);
}

TEST(WriterTest, WriteBlocksAtMaxUnackedAndReportsBackpressure) {
  const int port = FreePort(Dir("full0"));
  WriterOptions o = Options(port);
  o.max_unacked_chunks = 2;
  Writer w(o);
  ASSERT_TRUE(WriteRows(w, 10).ok());
  ASSERT_TRUE(WriteRows(w, 10).ok());
  v1::TransitionChunk third = MakeChunk(SchemaFor("simple_spread"), 0, 0, 10, 1.f);
  const absl::Status s = w.Write(&third, absl::Now() + absl::Milliseconds(100));
  EXPECT_TRUE(absl::IsDeadlineExceeded(s)) << s;
  EXPECT_THAT(s.message(), HasSubstr("backpressure"));
  EXPECT_TRUE(third.has_columns());  // Not moved out: the caller still holds it.
  EXPECT_EQ(w.next_sequence(), 2u);
}

}  // namespace
}  // namespace rmarl::actor
