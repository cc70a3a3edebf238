// The distributed learner in process against an in-process replay server: the divergence
// guard, the health signal (issue 13) and the losses in the status and metrics.csv.
#include "learner/learner_server.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "absl/strings/str_split.h"

#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "learner/multi_agent_ddpg.h"
#include "replay/server.h"
#include "rmarl/v1/learner.grpc.pb.h"
#include "rpc/channel.h"
#include "tests/replay/test_util.h"
#include "tests/testing/temp_dir.h"

namespace rmarl::learner {
namespace {

using ::testing::HasSubstr;

class LearnerServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = rmarl::testing::FreshTestDir("rmarl_learner_server_");
    config_ = *ParseExperimentConfig(
        "", {"env.scenario=simple_push", "algorithm.batch_size=8", "algorithm.learning_starts=8",
             "algorithm.agents=MADDPG", "algorithm.adversaries=MADDPG",
             "replay.capacity=1000", "replay.max_chunk_transitions=64",
             "replay.rate_limiter.samples_per_insert=1000",
             "replay.rate_limiter.min_size_to_sample=16", "replay.rate_limiter.error_buffer=1e9",
             "replay.checkpoint_interval_s=0", "actors.chunk_transitions=64",
             "learner.publish_every_updates=1", "learner.checkpoint_every_updates=1",
             "learner.max_env_steps=1000000", "limits.max_bad_updates=3",
             "limits.stall_timeout_s=1"});
    replay::ReplayServerOptions r;
    r.config = config_;
    r.listen = "127.0.0.1:0";
    r.checkpoint_dir = dir_ + "/replay";
    replay_ = *replay::ReplayServer::Start(r);
  }

  std::unique_ptr<LearnerServer> StartLearner(bool hosted = false,
                                              const std::atomic<bool>* stop = nullptr) {
    LearnerServerOptions o;
    if (hosted) o.local_replay = &replay_->table();
    o.stop = stop;
    o.config = config_;
    o.listen = "127.0.0.1:0";
    o.replay_address = "127.0.0.1:" + std::to_string(replay_->port());
    o.run_dir = dir_ + "/learner";
    absl::StatusOr<std::unique_ptr<LearnerServer>> l = LearnerServer::Start(o);
    EXPECT_TRUE(l.ok()) << l.status();
    return l.ok() ? *std::move(l) : nullptr;
  }

  // `rows` transitions straight into the table (no service checks): every value `value`.
  void Fill(int64_t rows, float value) {
    const v1::Schema schema = replay_->table().options().schema;
    v1::TransitionChunk chunk = replay::testing::MakeChunk(schema, 1, seq_, rows, 0.f);
    ColumnsView view;
    view.rows = rows;
    std::vector<ColumnSpec> specs = ColumnsOf(schema);
    std::vector<const v1::Tensor*> tensors = TensorsOf(chunk.columns());
    for (size_t c = 0; c < tensors.size(); ++c) {
      char* data = const_cast<char*>(tensors[c]->data().data());
      if (c + 2 < tensors.size()) {  // Not done / time_limit.
        for (int64_t k = 0; k < rows * specs[c].width; ++k) {
          std::memcpy(data + k * sizeof(float), &value, sizeof(float));
        }
      }
      view.columns.push_back(data);
    }
    ASSERT_TRUE(replay_->table().Insert({1, 1, seq_++}, false, view, replay::testing::Soon()).ok());
  }

  v1::TrainingStatus Status(const LearnerServer& learner) {
    auto stub =
        v1::LearnerService::NewStub(MakeChannel("127.0.0.1:" + std::to_string(learner.port())));
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
    v1::TrainingStatus s;
    EXPECT_TRUE(stub->GetStatus(&context, v1::StatusRequest(), &s).ok());
    return s;
  }

  std::string dir_;
  v1::ExperimentConfig config_;
  std::unique_ptr<replay::ReplayServer> replay_;
  uint64_t seq_ = 0;
};

TEST_F(LearnerServerTest, NonFiniteUpdatesAreNeverPublishedOrCheckpointedAndStopTheLearner) {
  Fill(64, std::numeric_limits<float>::quiet_NaN());
  std::unique_ptr<LearnerServer> learner = StartLearner();
  ASSERT_NE(learner, nullptr);
  absl::StatusOr<LearnerRunResult> r = learner->Run();
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(r.status().message(), HasSubstr("training diverged: 3 updates in a row"));
  EXPECT_THAT(r.status().message(), HasSubstr("limits.max_bad_updates"));
  // No checkpoint was written (the first three updates were all bad) ...
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/learner/learner_state.pb"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/learner/algorithm.ckpt"));
  // ... nothing past the start-up version was published, and the status says why.
  const v1::TrainingStatus s = Status(*learner);
  EXPECT_EQ(s.weights_version(), 1u);
  EXPECT_EQ(s.bad_updates(), 3u);
  EXPECT_FALSE(s.healthy());
  EXPECT_THAT(s.health_reason(), HasSubstr("diverged"));
  EXPECT_EQ(s.losses_size(), 0);  // No good update: no losses to show.
}

TEST_F(LearnerServerTest, HealthFailsWhenUpdatesStallWhileDataIsReady) {
  std::unique_ptr<LearnerServer> learner = StartLearner();  // Started, never Run: no updates.
  ASSERT_NE(learner, nullptr);
  absl::SleepFor(absl::Milliseconds(1200));  // Past limits.stall_timeout_s.
  // Not enough data to sample yet (min_size_to_sample 16): waiting is not a stall.
  EXPECT_TRUE(Status(*learner).healthy()) << Status(*learner).health_reason();
  Fill(64, 0.5f);
  const v1::TrainingStatus s = Status(*learner);
  EXPECT_FALSE(s.healthy());
  EXPECT_THAT(s.health_reason(), HasSubstr("no update for"));
  EXPECT_THAT(s.health_reason(), HasSubstr("limits.stall_timeout_s"));
}

TEST_F(LearnerServerTest, FiniteTrainingPublishesAndCheckpoints) {
  Fill(64, 0.5f);
  config_.mutable_learner()->set_max_env_steps(64);  // Done as soon as it sees the 64 rows.
  std::unique_ptr<LearnerServer> learner = StartLearner();
  ASSERT_NE(learner, nullptr);
  absl::StatusOr<LearnerRunResult> r = learner->Run();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->finished);
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/learner/learner_state.pb"));
  EXPECT_EQ(Status(*learner).bad_updates(), 0u);
}

// Two critic steps per update: each round is one Sample call of agents x 2 x batch_size rows,
// split into a batch per agent and critic step (read back from the learner's checkpoint).
TEST_F(LearnerServerTest, TwoCriticStepsPerUpdateSampleTwoBatchesPerAgent) {
  Fill(64, 0.5f);
  config_.mutable_learner()->set_max_env_steps(64);
  config_.mutable_algorithm()->set_critic_steps_per_update(2);
  std::unique_ptr<LearnerServer> learner = StartLearner();
  ASSERT_NE(learner, nullptr);
  absl::StatusOr<LearnerRunResult> r = learner->Run();
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_GE(r->updates, 1u);
  v1::ReplayInfo info;
  replay_->table().FillInfo(&info);
  EXPECT_GE(info.total_sampled(), r->updates * 2 * 2 * 8);  // simple_push: 2 agents, batch 8.
  const envs::ScenarioInfo game = *GameInfoFor(config_.env());
  std::vector<int64_t> dims;
  std::vector<bool> adversary;
  for (const envs::AgentInfo& a : game.agents) {
    dims.push_back(a.obs_dim);
    adversary.push_back(a.adversary);
  }
  auto algo = *MultiAgentDdpg::Create(DdpgOptions::FromConfig(config_, dims, adversary));
  ASSERT_TRUE(algo->Load(dir_ + "/learner/algorithm.ckpt").ok());
  EXPECT_EQ(static_cast<uint64_t>(algo->updates()), r->updates);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(algo->critic_steps(i), 2 * algo->updates()) << i;
    EXPECT_EQ(algo->actor_steps(i), algo->updates()) << i;
  }
}

// A replay server in the learner's process (rmarl-learner --host_replay): the rounds come from
// its table, none through its Sample RPC, and training runs as over the RPC.
TEST_F(LearnerServerTest, TrainsFromTheTableOfAHostedReplayServerWithoutSampleCalls) {
  Fill(64, 0.5f);  // Never finished by env steps: stopped once it has updated a few times.
  std::atomic<bool> stop{false};
  std::unique_ptr<LearnerServer> learner = StartLearner(/*hosted=*/true, &stop);
  ASSERT_NE(learner, nullptr);
  std::thread watcher([&] {
    for (int i = 0; i < 3000 && Status(*learner).updates() < 3; ++i) {
      absl::SleepFor(absl::Milliseconds(10));
    }
    stop = true;
  });
  absl::StatusOr<LearnerRunResult> r = learner->Run();
  watcher.join();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->finished);
  EXPECT_GE(r->updates, 3u);
  v1::ReplayInfo info;
  replay_->table().FillInfo(&info);
  // Every update drew one round of agents x batch_size rows from the table (at most
  // queue_depth + 1 rounds more were drawn ahead).
  const uint64_t rows_per_round = 2 * 8;  // simple_push: 2 agents, batch_size 8.
  EXPECT_GE(info.total_sampled(), r->updates * rows_per_round);
  EXPECT_LE(info.total_sampled(), (r->updates + 3) * rows_per_round);
  EXPECT_EQ(replay_->service().sample_batch_seconds().snapshot().count, 0u);
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/learner/learner_state.pb"));
  EXPECT_EQ(Status(*learner).bad_updates(), 0u);
}

// The status, and the last metrics.csv row, carry each agent's losses over the recent updates.
TEST_F(LearnerServerTest, StatusAndMetricsCarryEachAgentsLosses) {
  Fill(64, 0.5f);
  std::atomic<bool> stop{false};
  LearnerServerOptions o;
  std::unique_ptr<LearnerServer> learner;
  {
    o.config = config_;
    o.listen = "127.0.0.1:0";
    o.replay_address = "127.0.0.1:" + std::to_string(replay_->port());
    o.run_dir = dir_ + "/learner";
    o.stop = &stop;
    absl::StatusOr<std::unique_ptr<LearnerServer>> l = LearnerServer::Start(o);
    ASSERT_TRUE(l.ok()) << l.status();
    learner = *std::move(l);
  }
  absl::StatusOr<LearnerRunResult> r;
  std::thread run([&] { r = learner->Run(); });
  v1::TrainingStatus s;
  for (int i = 0; i < 300 && s.updates() < 5; ++i) {  // At most 30 s.
    absl::SleepFor(absl::Milliseconds(100));
    s = Status(*learner);
  }
  stop = true;
  run.join();
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_GE(s.updates(), 5u);
  ASSERT_EQ(s.losses_size(), 2);  // simple_push: the adversary and the agent.
  for (int i = 0; i < 2; ++i) {
    const v1::AgentLosses& l = s.losses(i);
    EXPECT_EQ(l.agent(), i);
    EXPECT_GE(l.updates(), 1);
    EXPECT_LE(static_cast<uint64_t>(l.updates()), s.updates());
    EXPECT_TRUE(std::isfinite(l.critic_loss()) && l.critic_loss() >= 0) << l.critic_loss();
    EXPECT_TRUE(std::isfinite(l.actor_loss()));
    EXPECT_NE(l.q_mean(), 0.0);  // A trained critic's mean Q over a batch.
    EXPECT_EQ(l.nature_loss(), 0.0);  // MADDPG has no nature.
  }
  std::ifstream csv(dir_ + "/learner/metrics.csv");
  std::string header, line, last;
  ASSERT_TRUE(std::getline(csv, header));
  while (std::getline(csv, line)) last = line;
  const std::vector<std::string> names = absl::StrSplit(header, ',');
  const std::vector<std::string> values = absl::StrSplit(last, ',');
  ASSERT_EQ(names.size(), values.size());
  const auto at = std::find(names.begin(), names.end(), "agent1_critic_loss");
  ASSERT_NE(at, names.end()) << header;
  const double critic = std::stod(values[at - names.begin()]);
  EXPECT_TRUE(std::isfinite(critic) && critic >= 0) << last;
}

}  // namespace
}  // namespace rmarl::learner
