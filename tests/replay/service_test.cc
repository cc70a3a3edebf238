// The replay service over loopback gRPC, in process.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>
#include <thread>

#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "replay/client.h"
#include "replay/server.h"
#include "tests/replay/test_util.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/temp_dir.h"

namespace rmarl::replay {
namespace {

using ::testing::HasSubstr;
using namespace ::rmarl::replay::testing;

v1::ExperimentConfig SmallConfig(int64_t capacity = 10'000) {
  return *ParseExperimentConfig(
      "", {"replay.capacity=" + std::to_string(capacity), "replay.max_chunk_transitions=1000",
           "replay.rate_limiter.samples_per_insert=1", "replay.rate_limiter.min_size_to_sample=10",
           "replay.rate_limiter.error_buffer=1e9", "replay.rate_limiter.timeout_ms=5000",
           "replay.checkpoint_interval_s=0", "actors.chunk_transitions=100",
           "algorithm.batch_size=10", "algorithm.learning_starts=10"});
}

class ReplayServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = rmarl::testing::FreshTestDir("rmarl_service_");
    ReplayServerOptions options;
    options.config = Config();
    options.listen = "127.0.0.1:0";
    options.checkpoint_dir = dir_;
    server_ = *ReplayServer::Start(options);
    client_ = std::make_unique<ReplayClient>("127.0.0.1:" + std::to_string(server_->port()));
    schema_ = SchemaFor("simple_spread");
  }

  virtual v1::ExperimentConfig Config() { return SmallConfig(); }

  // Sends requests on one Insert stream and returns the acks.
  std::vector<v1::InsertAck> InsertAll(const std::vector<v1::InsertRequest>& requests) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
    auto stream = client_->stub().Insert(&context);
    std::vector<v1::InsertAck> acks;
    for (const v1::InsertRequest& r : requests) {
      EXPECT_TRUE(stream->Write(r));
      v1::InsertAck ack;
      EXPECT_TRUE(stream->Read(&ack));
      acks.push_back(ack);
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
    return acks;
  }

  v1::InsertRequest Request(uint64_t actor, uint64_t seq, int64_t rows, float value0) {
    v1::InsertRequest r;
    *r.mutable_chunk() = MakeChunk(schema_, actor, seq, rows, value0);
    return r;
  }

  v1::ReplayInfo Info() { return *client_->Info(); }

  std::string dir_;
  std::unique_ptr<ReplayServer> server_;
  std::unique_ptr<ReplayClient> client_;
  v1::Schema schema_;
};

TEST_F(ReplayServiceTest, AcksAfterStoringAndSamplesColumnarBatches) {
  const auto acks = InsertAll({Request(1, 0, 50, 0), Request(1, 1, 50, 50)});
  for (const auto& ack : acks) EXPECT_EQ(ack.status().code(), 0) << ack.status().message();
  EXPECT_EQ(acks[1].next_expected_sequence(), 2u);
  EXPECT_EQ(Info().size(), 100);

  grpc::ClientContext context;
  v1::SampleRequest request;
  request.set_batch_size(32);
  request.set_num_batches(3);
  auto reader = client_->stub().Sample(&context, request);
  v1::SampleBatch batch;
  int batches = 0;
  while (reader->Read(&batch)) {
    ++batches;
    absl::StatusOr<ColumnsView> view = ViewColumns(schema_, batch.columns(), 32);
    ASSERT_TRUE(view.ok()) << view.status();
    EXPECT_EQ(view->rows, 32);
    EXPECT_EQ(batch.table_size(), 100);
    float v;
    std::memcpy(&v, view->columns[5], 4);  // agent1.obs of row 0: one of the stored rows.
    EXPECT_TRUE(v >= 0 && v < 100 && v == std::floor(v));
  }
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(batches, 3);
  EXPECT_EQ(Info().total_sampled(), 96u);
}

TEST_F(ReplayServiceTest, DuplicateChunksAreAckedAgainAndDropped) {
  const auto acks = InsertAll({Request(4, 0, 10, 0), Request(4, 0, 10, 0), Request(4, 1, 10, 0)});
  EXPECT_FALSE(acks[0].duplicate());
  EXPECT_TRUE(acks[1].duplicate());
  EXPECT_EQ(acks[1].status().code(), 0);
  EXPECT_FALSE(acks[2].duplicate());
  EXPECT_EQ(Info().size(), 20);
  EXPECT_EQ(Info().duplicate_chunks(), 1u);
}

TEST_F(ReplayServiceTest, BadChunksGetAClearStatusAndTheStreamAndDataSurvive) {
  ASSERT_EQ(InsertAll({Request(1, 0, 20, 0)})[0].status().code(), 0);
  std::vector<v1::InsertRequest> bad;
  std::vector<std::string> expected;
  // Wrong agent count.
  bad.push_back(Request(1, 1, 5, 0));
  bad.back().mutable_chunk()->mutable_schema()->mutable_agents()->RemoveLast();
  expected.push_back("chunk.schema.agents: expected 3 agents, got 2");
  // Wrong observation dims.
  bad.push_back(Request(1, 1, 5, 0));
  bad.back().mutable_chunk()->mutable_schema()->mutable_agents(1)->set_obs_dim(17);
  expected.push_back("chunk.schema.agents[1]: expected obs_dim 18");
  // Schema right, but a column shaped wrong.
  bad.push_back(Request(1, 1, 5, 0));
  bad.back().mutable_chunk()->mutable_columns()->mutable_agents(2)->mutable_next_obs()->set_shape(
      1, 17);
  expected.push_back("chunk.columns.agents[2].next_obs: shape [5, 17]");
  // Empty chunk.
  bad.push_back(Request(1, 1, 5, 0));
  bad.back().mutable_chunk()->clear_columns();
  expected.push_back("columns.agents: expected 3 agents, got 0");
  bad.push_back(Request(1, 1, 5, 0));
  for (auto* t : {bad.back().mutable_chunk()->mutable_columns()->mutable_done()})
    t->set_shape(0, 0);
  expected.push_back("chunk.columns.done: 0 transitions");
  // Oversized chunk (max_chunk_transitions = 1000).
  bad.push_back(Request(1, 1, 1001, 0));
  expected.push_back("a chunk holds 1 to 1000");
  // NaN and inf values.
  bad.push_back(Request(1, 1, 5, 0));
  {
    std::string* data = bad.back()
                            .mutable_chunk()
                            ->mutable_columns()
                            ->mutable_agents(0)
                            ->mutable_reward()
                            ->mutable_data();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(data->data() + 3 * 4, &nan, 4);
  }
  expected.push_back("chunk.columns.agents[0].reward: value nan at row 3");
  bad.push_back(Request(1, 1, 5, 0));
  {
    std::string* data = bad.back()
                            .mutable_chunk()
                            ->mutable_columns()
                            ->mutable_agents(1)
                            ->mutable_action()
                            ->mutable_data();
    const float inf = std::numeric_limits<float>::infinity();
    std::memcpy(data->data() + (2 * 5 + 4) * 4, &inf, 4);
  }
  expected.push_back("chunk.columns.agents[1].action: value inf at row 2 index 4");
  // A sequence gap.
  bad.push_back(Request(1, 5, 5, 0));
  expected.push_back("sequence: gap for actor 1 incarnation 1: expected 1, got 5");
  // After all that, a good chunk on the same stream is stored.
  bad.push_back(Request(1, 1, 5, 100));
  expected.push_back("");

  const auto acks = InsertAll(bad);
  ASSERT_EQ(acks.size(), expected.size());
  for (size_t i = 0; i + 1 < acks.size(); ++i) {
    EXPECT_NE(acks[i].status().code(), 0) << i;
    EXPECT_THAT(acks[i].status().message(), HasSubstr(expected[i])) << i;
  }
  EXPECT_EQ(acks[8].status().code(), static_cast<int>(absl::StatusCode::kOutOfRange));
  EXPECT_EQ(acks[8].next_expected_sequence(), 1u);
  EXPECT_EQ(acks.back().status().code(), 0) << acks.back().status().message();
  const v1::ReplayInfo info = Info();
  EXPECT_EQ(info.size(), 25);  // The 20 stored before, plus the good one: nothing lost.
  EXPECT_EQ(info.rejected_chunks(), 9u);
}

TEST_F(ReplayServiceTest, BadSampleRequestsEndWithInvalidArgumentAndTheServerGoesOn) {
  for (int batch_size : {0, -3, 10'001}) {
    grpc::ClientContext context;
    v1::SampleRequest request;
    request.set_batch_size(batch_size);
    auto reader = client_->stub().Sample(&context, request);
    v1::SampleBatch batch;
    EXPECT_FALSE(reader->Read(&batch));
    const grpc::Status s = reader->Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(s.error_message(), HasSubstr("batch_size"));
  }
  EXPECT_TRUE(client_->Info().ok());
}

TEST_F(ReplayServiceTest, SamplesTheLimiterHoldsEndWithDeadlineExceeded) {
  grpc::ClientContext context;
  v1::SampleRequest request;
  request.set_batch_size(5);
  request.set_timeout_ms(30);
  auto reader = client_->stub().Sample(&context, request);
  v1::SampleBatch batch;
  EXPECT_FALSE(reader->Read(&batch));
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_EQ(Info().rate_limiter().sample_timeouts(), 1u);
}

TEST_F(ReplayServiceTest, CancellingABlockedSampleStreamReleasesTheServerAtOnce) {
  grpc::ClientContext context;
  v1::SampleRequest request;
  request.set_batch_size(5);
  request.set_timeout_ms(60'000);  // The limiter would hold it for a minute.
  auto reader = client_->stub().Sample(&context, request);
  bool waiting = false;
  for (int i = 0; i < 2000 && !waiting; ++i) {  // Bounded: up to ~10 s.
    waiting = Info().rate_limiter().samples_waiting() == 1;
    if (!waiting) absl::SleepFor(absl::Milliseconds(5));
  }
  ASSERT_TRUE(waiting);
  context.TryCancel();
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // Released by the cancel, not by the limiter's own minute: the poll gives up at half of it
  // (a generous bound, not a timing), and no sample timed out.
  bool released = false;
  for (const absl::Time end = absl::Now() + absl::Seconds(30); !released && absl::Now() < end;) {
    released = Info().rate_limiter().samples_waiting() == 0;
    if (!released) absl::SleepFor(absl::Milliseconds(5));
  }
  EXPECT_TRUE(released);
  EXPECT_EQ(Info().rate_limiter().sample_timeouts(), 0u);
}

TEST_F(ReplayServiceTest, CheckpointRpcWritesAFileWhileServing) {
  InsertAll({Request(1, 0, 30, 0)});
  absl::StatusOr<v1::CheckpointInfo> info = client_->Checkpoint();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->transitions(), 30);
  EXPECT_TRUE(std::filesystem::exists(info->path()));
  EXPECT_EQ(Info().last_checkpoint().transitions(), 30);
}

TEST_F(ReplayServiceTest, ConcurrentWritersAndSamplersKeepEveryInvariant) {
  constexpr int kWriters = 8, kChunks = 40, kRows = 50;
  std::vector<std::thread> threads;
  std::atomic<int> bad_acks{0}, torn{0}, batches{0};
  for (int w = 0; w < kWriters; ++w) {
    threads.emplace_back([&, w] {
      std::vector<v1::InsertRequest> requests;
      for (int s = 0; s < kChunks; ++s)
        requests.push_back(Request(100 + w, s, kRows, (w * kChunks + s) * kRows));
      for (const auto& ack : InsertAll(requests)) bad_acks += ack.status().code() != 0;
    });
  }
  for (int k = 0; k < 2; ++k) {
    threads.emplace_back([&] {
      grpc::ClientContext context;
      context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(60)));
      v1::SampleRequest request;
      request.set_batch_size(100);
      request.set_num_batches(100);
      request.set_timeout_ms(10'000);
      auto reader = client_->stub().Sample(&context, request);
      v1::SampleBatch batch;
      while (reader->Read(&batch)) {
        ++batches;
        const ColumnsView view = *ViewColumns(schema_, batch.columns(), 100);
        const std::vector<ColumnSpec> specs = ColumnsOf(schema_);
        for (int64_t r = 0; r < view.rows; ++r) {
          float first;
          std::memcpy(&first, view.columns[0] + r * specs[0].width * 4, 4);
          for (size_t c = 0; c + 2 < specs.size(); ++c) {  // done, time_limit are 0.
            float v;
            std::memcpy(&v, view.columns[c] + r * specs[c].width * 4, 4);
            if (v != first || v < 0 || v >= kWriters * kChunks * kRows) ++torn;
          }
        }
      }
      EXPECT_TRUE(reader->Finish().ok());
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(bad_acks, 0);
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(batches, 200);
  const v1::ReplayInfo info = Info();
  EXPECT_EQ(info.total_inserts(), static_cast<uint64_t>(kWriters * kChunks * kRows));
  EXPECT_EQ(info.size(), 10'000);
  ASSERT_EQ(info.actors_size(), kWriters);
  for (const auto& a : info.actors()) {
    EXPECT_EQ(a.last_sequence(), kChunks - 1u);
    EXPECT_EQ(a.chunks(), static_cast<uint64_t>(kChunks));
  }
  EXPECT_EQ(info.total_sampled(), 200u * 100u);
}

// The value of row k of a sampled batch (every value of a test row is the same number).
float RowValueOf(const v1::SampleBatch& batch, int k) {
  const v1::Tensor& reward = batch.columns().agents(0).reward();
  float v;
  std::memcpy(&v, reward.data().data() + static_cast<size_t>(k) * sizeof(float), sizeof(float));
  return v;
}

// A game whose agents differ in width (speaker: obs 3, action 3; listener: obs 11, action
// 5): chunks carry each agent's own widths, and one with an agent's width wrong is refused,
// naming that agent, while what is stored stays.
class MixedWidthServiceTest : public ReplayServiceTest {
 protected:
  void SetUp() override {
    ReplayServiceTest::SetUp();
    schema_ = SchemaFor("simple_speaker_listener");
  }
  v1::ExperimentConfig Config() override {
    v1::ExperimentConfig c = SmallConfig();
    c.mutable_env()->set_scenario("simple_speaker_listener");
    return c;
  }
};

TEST_F(MixedWidthServiceTest, EachAgentsWidthIsCheckedAndNamedAndStoredDataSurvives) {
  ASSERT_EQ(schema_.agents(0).action_dim(), 3);
  ASSERT_EQ(schema_.agents(1).action_dim(), 5);
  ASSERT_EQ(InsertAll({Request(1, 0, 20, 0)})[0].status().code(), 0);
  v1::InsertRequest wrong = Request(1, 1, 5, 0);
  wrong.mutable_chunk()->mutable_schema()->mutable_agents(0)->set_action_dim(5);
  const v1::InsertAck ack = InsertAll({wrong})[0];
  EXPECT_NE(ack.status().code(), 0);
  EXPECT_THAT(ack.status().message(), HasSubstr("chunk.schema.agents[0]: expected obs_dim 3 action_dim 3"));
  EXPECT_EQ(Info().size(), 20);
  // The same chunk with the speaker's width right goes in.
  EXPECT_EQ(InsertAll({Request(1, 1, 5, 0)})[0].status().code(), 0);
  EXPECT_EQ(Info().size(), 25);
}

class PrioritizedServiceTest : public ReplayServiceTest {
 protected:
  v1::ExperimentConfig Config() override {
    v1::ExperimentConfig c = SmallConfig();
    c.mutable_replay()->set_sampler(v1::SAMPLER_PRIORITIZED);
    c.mutable_replay()->set_priority_exponent(1.0);
    return c;
  }
  std::vector<v1::SampleBatch> Draw(int batches, int batch_size) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
    v1::SampleRequest request;
    request.set_batch_size(batch_size);
    request.set_num_batches(batches);
    auto reader = client_->stub().Sample(&context, request);
    std::vector<v1::SampleBatch> out;
    v1::SampleBatch batch;
    while (reader->Read(&batch)) out.push_back(batch);
    EXPECT_TRUE(reader->Finish().ok());
    return out;
  }
};

TEST_F(PrioritizedServiceTest, BatchesCarryKeysAndPrioritiesSteerTheDraws) {
  for (const auto& ack : InsertAll({Request(1, 0, 50, 0)})) ASSERT_EQ(ack.status().code(), 0);
  EXPECT_EQ(Info().sampler(), "prioritized (exponent 1)");
  std::vector<v1::SampleBatch> first = Draw(1, 50);
  ASSERT_EQ(first.size(), 1u);
  ASSERT_EQ(first[0].keys_size(), 50);
  ASSERT_EQ(first[0].probabilities_size(), 50);
  for (int k = 0; k < 50; ++k) {
    // Rows were inserted with value = global index, so the key names the row.
    EXPECT_EQ(static_cast<float>(first[0].keys(k)), RowValueOf(first[0], k));
    EXPECT_DOUBLE_EQ(first[0].probabilities(k), 1.0 / 50);  // All at the initial priority.
  }
  // Every row but 7 to priority 0, row 7 to 3: every draw is row 7, with probability 1.
  std::vector<uint64_t> keys;
  std::vector<double> priorities;
  for (uint64_t key = 0; key < 50; ++key) {
    keys.push_back(key);
    priorities.push_back(key == 7 ? 3.0 : 0.0);
  }
  keys.push_back(999);  // Never written: stale.
  priorities.push_back(1.0);
  absl::StatusOr<v1::UpdatePrioritiesResponse> r = client_->UpdatePriorities(keys, priorities);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->updated(), 50);
  EXPECT_EQ(r->stale(), 1);
  const std::vector<v1::SampleBatch> steered = Draw(3, 20);
  ASSERT_EQ(steered.size(), 3u);
  for (const v1::SampleBatch& b : steered) {
    ASSERT_EQ(b.keys_size(), 20);
    for (int k = 0; k < b.keys_size(); ++k) {
      EXPECT_EQ(b.keys(k), 7u);
      EXPECT_EQ(RowValueOf(b, k), 7.0f);
      EXPECT_DOUBLE_EQ(b.probabilities(k), 1.0);
    }
  }
  // Bad input names the entry and changes nothing.
  absl::StatusOr<v1::UpdatePrioritiesResponse> bad =
      client_->UpdatePriorities({1, 2}, {1.0, std::nan("")});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("priorities[1]: must be in [0, "));
  bad = client_->UpdatePriorities({1, 2}, {1.0, 1e308});  // Would overflow the tree's sum.
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("priorities[1]: must be in [0, "));
  bad = client_->UpdatePriorities({1, 2}, {1.0});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("priorities: 1 values for 2 keys"));
  const std::vector<v1::SampleBatch> after = Draw(1, 20);
  ASSERT_EQ(after.size(), 1u);
  ASSERT_EQ(after[0].keys_size(), 20);
  for (int k = 0; k < after[0].keys_size(); ++k) EXPECT_EQ(after[0].keys(k), 7u);
}

TEST_F(ReplayServiceTest, UniformTablesRefusePrioritiesAndSendNoKeys) {
  for (const auto& ack : InsertAll({Request(1, 0, 20, 0)})) ASSERT_EQ(ack.status().code(), 0);
  EXPECT_EQ(Info().sampler(), "uniform");
  absl::StatusOr<v1::UpdatePrioritiesResponse> r = client_->UpdatePriorities({0}, {1.0});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  // Checked before the values: a bad priority on a uniform table is still the wrong table.
  EXPECT_EQ(client_->UpdatePriorities({0}, {-1.0}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("replay.sampler=SAMPLER_PRIORITIZED"));
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  v1::SampleRequest request;
  request.set_batch_size(10);
  request.set_num_batches(1);
  auto reader = client_->stub().Sample(&context, request);
  v1::SampleBatch batch;
  ASSERT_TRUE(reader->Read(&batch));
  EXPECT_EQ(batch.keys_size(), 0);
  EXPECT_EQ(batch.probabilities_size(), 0);
  while (reader->Read(&batch)) {
  }
  EXPECT_TRUE(reader->Finish().ok());
}

class PeriodicCheckpointTest : public ReplayServiceTest {
 protected:
  v1::ExperimentConfig Config() override {
    v1::ExperimentConfig c = SmallConfig();
    c.mutable_replay()->set_checkpoint_interval_s(1);
    return c;
  }
};

TEST_F(PeriodicCheckpointTest, WritesCheckpointsOnTheIntervalWithoutBeingAsked) {
  for (const auto& ack : InsertAll({Request(1, 0, 30, 0)})) ASSERT_EQ(ack.status().code(), 0);
  // No Checkpoint RPC: within a few intervals the server has written one holding the rows.
  bool written = false;
  for (int poll = 0; poll < 100 && !written; ++poll) {  // At most 10 s.
    const v1::ReplayInfo info = Info();
    written = !info.last_checkpoint().path().empty() && info.last_checkpoint().transitions() == 30;
    if (!written) absl::SleepFor(absl::Milliseconds(100));
  }
  ASSERT_TRUE(written) << Info().DebugString();
  EXPECT_TRUE(std::filesystem::exists(Info().last_checkpoint().path()));
}

}  // namespace
}  // namespace rmarl::replay
