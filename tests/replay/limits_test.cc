// The replay server's hard limits (issue 13): each refusal names its limit, and the server
// goes on serving. In process, on loopback.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/cleanup/cleanup.h"
#include "config/config.h"
#include "gmock/gmock.h"
#include "grpcpp/completion_queue.h"
#include "grpcpp/support/async_stream.h"
#include "gtest/gtest.h"
#include "replay/client.h"
#include "replay/server.h"
#include "tests/replay/test_util.h"
#include "tests/testing/temp_dir.h"

namespace rmarl::replay {
namespace {

using ::testing::HasSubstr;
using namespace ::rmarl::replay::testing;

class LimitsTest : public ::testing::Test {
 protected:
  void Start(std::vector<std::string> extra = {}, std::function<void()> hook = nullptr) {
    dir_ = rmarl::testing::FreshTestDir("rmarl_limits_");
    std::vector<std::string> set = {
        "replay.capacity=100000", "replay.max_chunk_transitions=1000",
        "replay.rate_limiter.samples_per_insert=1", "replay.rate_limiter.min_size_to_sample=10",
        "replay.rate_limiter.error_buffer=1e9", "replay.rate_limiter.timeout_ms=30000",
        "replay.checkpoint_interval_s=0", "actors.chunk_transitions=100",
        "algorithm.batch_size=10", "algorithm.learning_starts=10", "limits.max_sample_rows=500",
        "limits.max_streams_per_method=8", "limits.max_sequence_gap=1000"};
    set.insert(set.end(), extra.begin(), extra.end());
    ReplayServerOptions options;
    options.config = *ParseExperimentConfig("", set);
    options.listen = "127.0.0.1:0";
    options.checkpoint_dir = dir_;
    options.checkpoint_hook = std::move(hook);
    absl::StatusOr<std::unique_ptr<ReplayServer>> s = ReplayServer::Start(options);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = *std::move(s);
    client_ = std::make_unique<ReplayClient>("127.0.0.1:" + std::to_string(server_->port()));
    schema_ = SchemaFor("simple_spread");
  }

  grpc::Status SampleOnce(int64_t batch_size, int64_t timeout_ms = 0) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
    v1::SampleRequest request;
    request.set_batch_size(static_cast<int32_t>(batch_size));
    request.set_num_batches(1);
    request.set_timeout_ms(timeout_ms);
    auto reader = client_->stub().Sample(&context, request);
    v1::SampleBatch batch;
    while (reader->Read(&batch)) {
    }
    return reader->Finish();
  }

  v1::InsertAck Insert(const v1::InsertRequest& r) {
    // The caller an open-mode server authenticates (no TLS, no tokens): an unnamed admin.
    return server_->service().HandleInsert(r, absl::Now() + absl::Seconds(10), Caller{});
  }

  v1::InsertRequest Chunk(uint64_t seq, int64_t rows = 10) {
    v1::InsertRequest r;
    *r.mutable_chunk() = MakeChunk(schema_, 1, seq, rows, 0.f);
    return r;
  }

  std::string dir_;
  std::unique_ptr<ReplayServer> server_;
  std::unique_ptr<ReplayClient> client_;
  v1::Schema schema_;
};

TEST_F(LimitsTest, AHugeSampleIsRefusedBeforeAnyAllocationAndTheServerStaysUp) {
  Start();
  ASSERT_EQ(Insert(Chunk(0, 1000)).status().code(), 0);
  // Within the capacity (1e5) but far past limits.max_sample_rows (500).
  const grpc::Status s = SampleOnce(100'000);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("limits.max_sample_rows"));
  EXPECT_TRUE(SampleOnce(500).ok());  // The next client is served.
  EXPECT_TRUE(client_->Info().ok());
}

TEST_F(LimitsTest, ALongerTimeoutThanTheLimitIsRefused) {
  Start({"limits.max_timeout_ms=60000"});
  const grpc::Status s = SampleOnce(10, 60'001);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("limits.max_timeout_ms"));
}

TEST_F(LimitsTest, SampleBytesAreBoundedToo) {
  Start({"limits.max_sample_bytes=51200"});  // 100 rows of 512 bytes.
  ASSERT_EQ(Insert(Chunk(0, 1000)).status().code(), 0);
  EXPECT_TRUE(SampleOnce(100).ok());
  const grpc::Status s = SampleOnce(101);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("limits.max_sample_bytes"));
}

TEST_F(LimitsTest, TwoHundredStreamsAtOnceGetResourceExhaustedPastTheLimit) {
  Start();  // Empty: every admitted Sample waits in the limiter (30 s).
  // Every stream is started before any is waited on (the async API), so they reach the server
  // together (up to 4 x 8 per connection at a time, the rest as those end) and race for its 8
  // places: exactly 8 may get one, whatever the order the handlers run in.
  constexpr int kStreams = 200, kLimit = 8;
  struct Call {
    grpc::ClientContext context;
    std::unique_ptr<grpc::ClientAsyncReaderInterface<v1::SampleBatch>> reader;
    grpc::Status status;
    bool finished = false;
  };
  grpc::CompletionQueue cq;
  std::vector<std::unique_ptr<Call>> calls;
  // Tags: 2k + 1 for call k's start, 2k + 2 for its finish (never null).
  auto tag = [](int k, bool finish) {
    return reinterpret_cast<void*>(static_cast<intptr_t>(2 * k + (finish ? 2 : 1)));
  };
  int finished = 0;
  // Takes the next event before `deadline`; false once none came.
  auto next = [&](absl::Time deadline) {
    void* got = nullptr;
    bool ok = false;
    if (cq.AsyncNext(&got, &ok, absl::ToChronoTime(deadline)) !=
        grpc::CompletionQueue::GOT_EVENT) {
      return false;
    }
    const intptr_t t = reinterpret_cast<intptr_t>(got);
    if (t % 2 == 0) {
      calls[(t - 2) / 2]->finished = true;
      ++finished;
    }
    return true;
  };
  // However the test ends: the held streams cancelled, every event drained, then the queue shut
  // down (gRPC requires both before the queue and the calls go).
  auto drain = absl::MakeCleanup([&] {
    for (auto& c : calls) c->context.TryCancel();
    const absl::Time deadline = absl::Now() + absl::Seconds(30);
    while (finished < static_cast<int>(calls.size()) && next(deadline)) {
    }
    cq.Shutdown();
    void* got;
    bool ok;
    while (cq.Next(&got, &ok)) {
    }
  });
  v1::SampleRequest request;
  request.set_batch_size(10);
  for (int k = 0; k < kStreams; ++k) {
    calls.push_back(std::make_unique<Call>());
    Call& c = *calls.back();
    // A bound on every stream, past the limiter's 30 s: one wrongly admitted still ends.
    c.context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(60)));
    c.reader = client_->stub().PrepareAsyncSample(&c.context, request, &cq);
    c.reader->StartCall(tag(k, false));
    c.reader->Finish(&c.status, tag(k, true));
  }
  // The refused end at once; the admitted wait in the limiter. Bounded well below its 30 s.
  const absl::Time deadline = absl::Now() + absl::Seconds(20);
  while (finished < kStreams - kLimit && next(deadline)) {
  }
  int refused = 0;
  for (const auto& c : calls) {
    if (c->finished && c->status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
        c->status.error_message().find("limits.max_streams_per_method") != std::string::npos) {
      ++refused;
    }
  }
  EXPECT_EQ(refused, kStreams - kLimit);
  for (int i = 0; i < 3000 && server_->service().open_sample_streams() < kLimit; ++i) {
    absl::SleepFor(absl::Milliseconds(10));
  }
  ASSERT_EQ(server_->service().open_sample_streams(), kLimit);
  EXPECT_TRUE(client_->Info().ok());  // Unary calls are still served.
  std::move(drain).Invoke();  // Their handlers notice the cancel and end.
  EXPECT_EQ(finished, kStreams);
  int cancelled = 0;
  for (const auto& c : calls) cancelled += c->status.error_code() == grpc::StatusCode::CANCELLED;
  EXPECT_EQ(cancelled, kLimit);
  for (int i = 0; i < 3000 && server_->service().open_sample_streams() > 0; ++i) {
    absl::SleepFor(absl::Milliseconds(10));
  }
  ASSERT_EQ(server_->service().open_sample_streams(), 0);
  ASSERT_EQ(Insert(Chunk(0, 100)).status().code(), 0);
  EXPECT_TRUE(SampleOnce(10).ok());  // Room again once they are gone.
}

TEST_F(LimitsTest, TheInFlightByteBudgetIsServerWide) {
  // One stream of 100-row batches reserves two slots: 2 x 100 x 512 = 102,400 bytes.
  Start({"limits.max_inflight_bytes=150000"});
  grpc::ClientContext first;
  v1::SampleRequest request;
  request.set_batch_size(100);
  auto held = client_->stub().Sample(&first, request);  // Waits in the limiter (empty table).
  for (int i = 0; i < 3000 && server_->service().open_sample_streams() < 1; ++i) {
    absl::SleepFor(absl::Milliseconds(10));
  }
  const grpc::Status s = SampleOnce(100);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(s.error_message(), HasSubstr("limits.max_inflight_bytes"));
  first.TryCancel();
  (void)held->Finish();
}

TEST_F(LimitsTest, ValuesOutOfBoundsAndFlagsOtherThanZeroOrOneAreRefused) {
  Start({"limits.max_abs_value=1000"});
  auto set = [](v1::InsertRequest* r, v1::Tensor* t, int index, float v) {
    std::memcpy(t->mutable_data()->data() + index * 4, &v, 4);
    (void)r;
  };
  v1::InsertRequest big = Chunk(0);
  set(&big, big.mutable_chunk()->mutable_columns()->mutable_agents(2)->mutable_obs(), 7, 1001.f);
  const v1::InsertAck a = Insert(big);
  EXPECT_EQ(a.status().code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(a.status().message(), HasSubstr("agent2.obs[0]: 1001 is outside"));
  EXPECT_THAT(a.status().message(), HasSubstr("limits.max_abs_value"));
  v1::InsertRequest half = Chunk(0);
  set(&half, half.mutable_chunk()->mutable_columns()->mutable_done(), 4, 0.5f);
  const v1::InsertAck b = Insert(half);
  EXPECT_EQ(b.status().code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(b.status().message(), HasSubstr("done[4]: 0.5 is not 0 or 1"));
  v1::InsertRequest limit = Chunk(0);
  set(&limit, limit.mutable_chunk()->mutable_columns()->mutable_time_limit(), 9, 2.f);
  EXPECT_THAT(Insert(limit).status().message(), HasSubstr("time_limit[9]: 2 is not 0 or 1"));
  EXPECT_EQ(server_->table().size(), 0);
  EXPECT_EQ(Insert(Chunk(0)).status().code(), 0);  // In bounds: stored.
}

// A CONTINUOUS table holds actions inside their Box(0, 1): 1.5 (within max_abs_value) is
// refused naming the column and row; a chunk of the DISCRETE schema is refused naming the
// agent's action_space; nothing is stored.
TEST_F(LimitsTest, ContinuousActionsOutsideTheirBoxAreRefused) {
  Start({"env.action_space=CONTINUOUS"});
  schema_ = SchemaFor("simple_spread");
  v1::InsertRequest discrete = Chunk(0);
  const v1::InsertAck d = Insert(discrete);
  EXPECT_EQ(d.status().code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(d.status().message(), HasSubstr("agents[0].action_space: expected CONTINUOUS"));
  for (v1::AgentSchema& a : *schema_.mutable_agents()) a.set_action_space(v1::CONTINUOUS);
  // MakeChunk writes row r as the value r: row 1 is 1.0 (inside), row 2 is 2.0.
  const v1::InsertAck bad = Insert(Chunk(0, 3));
  EXPECT_EQ(bad.status().code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(bad.status().message(),
              HasSubstr("agent0.action[2]: 2 is outside the CONTINUOUS action box [0, 1]"));
  EXPECT_EQ(server_->table().size(), 0);
  EXPECT_EQ(Insert(Chunk(0, 2)).status().code(), 0);  // Rows 0 and 1: in the box.
  EXPECT_EQ(server_->table().size(), 2);
}

TEST_F(LimitsTest, AcceptGapJumpsAreBoundedSoASequenceCannotBeHijacked) {
  Start();
  ASSERT_EQ(Insert(Chunk(0)).status().code(), 0);
  v1::InsertRequest hijack = Chunk(std::numeric_limits<uint64_t>::max());
  hijack.set_accept_gap(true);
  const v1::InsertAck a = Insert(hijack);
  EXPECT_EQ(a.status().code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(a.status().message(), HasSubstr("limits.max_sequence_gap"));
  // The actor's next chunk is stored, not taken for a duplicate.
  const v1::InsertAck next = Insert(Chunk(1));
  EXPECT_EQ(next.status().code(), 0);
  EXPECT_FALSE(next.duplicate());
  EXPECT_EQ(server_->table().size(), 20);
  // A gap within the limit is still accepted when asked for.
  v1::InsertRequest lost = Chunk(500);
  lost.set_accept_gap(true);
  EXPECT_EQ(Insert(lost).status().code(), 0);
}

TEST_F(LimitsTest, AnInsertStreamThatGoesQuietIsEnded) {
  Start({"limits.stream_idle_timeout_s=1"});
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  auto stream = client_->stub().Insert(&context);
  ASSERT_TRUE(stream->Write(Chunk(0)));
  v1::InsertAck ack;
  ASSERT_TRUE(stream->Read(&ack));
  EXPECT_EQ(ack.status().code(), 0);
  // Then nothing: the server ends the stream after about a second (bounded wait here).
  const bool more = stream->Read(&ack);
  EXPECT_FALSE(more);
  (void)stream->Finish();
  EXPECT_EQ(server_->service().idle_streams_cancelled(), 1u);
}

TEST_F(LimitsTest, ACheckpointStormCostsOneWrite) {
  absl::Notification writing, release;
  std::atomic<bool> first{true};
  Start({}, [&] {
    if (first.exchange(false)) {
      writing.Notify();
      release.WaitForNotification();
    }
  });
  ASSERT_EQ(Insert(Chunk(0, 1000)).status().code(), 0);
  std::vector<std::thread> calls;
  std::atomic<int> ok{0};
  calls.emplace_back([&] { ok += server_->Checkpoint().ok(); });
  writing.WaitForNotification();  // The first is mid-write.
  for (int i = 0; i < 7; ++i) calls.emplace_back([&] { ok += client_->Checkpoint().ok(); });
  for (int i = 0; i < 3000 && server_->checkpoint_counts().joiners < 7; ++i) {
    absl::SleepFor(absl::Milliseconds(10));
  }
  EXPECT_EQ(server_->checkpoint_counts().joiners, 7);
  release.Notify();
  for (auto& t : calls) t.join();
  EXPECT_EQ(ok.load(), 8);
  EXPECT_EQ(server_->checkpoint_counts().written, 1u);
}

TEST(ReplayRestoreTest, ACheckpointPathThatCannotBeStatedIsAnErrorNotAnEmptyStart) {
  const std::string dir = ::testing::TempDir() + "rmarl_limits_eloop";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::create_symlink(dir + "/replay.ckpt", dir + "/replay.ckpt");  // ELOOP.
  ReplayServerOptions options;
  options.config = *ParseExperimentConfig(
      "", {"replay.capacity=100000", "replay.checkpoint_interval_s=0"});
  options.listen = "127.0.0.1:0";
  options.checkpoint_dir = dir;
  absl::StatusOr<std::unique_ptr<ReplayServer>> s = ReplayServer::Start(options);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(s.status().message(), HasSubstr("cannot stat"));
}

}  // namespace
}  // namespace rmarl::replay
