// The distributed service as real processes on loopback: rmarl-replay, rmarl-learner and two
// rmarl-actor, with a small fast config. Normal operation (flow, the samples-per-insert
// schedule, weight versions, status), faults (kill -9 an actor, SIGTERM the replay server,
// kill -9 the learner) and bad input. Every wait is bounded.
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "grpcpp/client_context.h"
#include "gtest/gtest.h"
#include "replay/client.h"
#include "rmarl/v1/learner.grpc.pb.h"
#include "tests/replay/test_util.h"
#include "tests/testing/process.h"

namespace rmarl {
namespace {

using ::rmarl::testing::Process;
using ::testing::HasSubstr;

constexpr int kBatch = 64;
constexpr int kAgents = 3;        // simple_spread.
constexpr int kMinSize = 1000;    // replay.rate_limiter.min_size_to_sample.
constexpr int kPublishEvery = 5;  // learner.publish_every_updates.

class Cluster {
 public:
  explicit Cluster(const std::string& name) : dir_(::testing::TempDir() + "rmarl_cluster_" + name) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }

  std::string Set(const std::string& extra = "") const {
    return absl::StrCat(
        "--set=replay.capacity=20000,replay.max_chunk_transitions=256,"
        "replay.rate_limiter.min_size_to_sample=",
        kMinSize,
        ",replay.rate_limiter.timeout_ms=2000,replay.checkpoint_interval_s=0,"
        "algorithm.batch_size=",
        kBatch,
        ",algorithm.learning_starts=1000,algorithm.hidden_units=32,"
        "actors.chunk_transitions=64,actors.envs_per_actor=8,actors.max_unacked_chunks=8,"
        "learner.publish_every_updates=",
        kPublishEvery,
        ",learner.checkpoint_every_updates=20,learner.max_env_steps=1000000000,"
        "learner.actor_timeout_s=2,checkpoint.dir=",
        dir_, "/ckpt", extra);
  }

  bool StartReplay(int port = 0) {
    std::filesystem::remove(dir_ + "/replay.port");
    replay.Start({RMARL_REPLAY_BINARY, Set(), absl::StrCat("--listen=127.0.0.1:", port),
                  "--port_file=" + dir_ + "/replay.port"},
                 dir_ + "/replay.log");
    replay_port = replay.WaitForPort(dir_ + "/replay.port");
    if (replay_port == 0) return false;
    replay_client = std::make_unique<replay::ReplayClient>(absl::StrCat("127.0.0.1:", replay_port));
    return replay_client->WaitReady(absl::Seconds(10)).ok();
  }

  bool StartLearner(int port = 0) {
    std::filesystem::remove(dir_ + "/learner.port");
    learner.Start(
        {RMARL_LEARNER_BINARY, Set(), absl::StrCat("--listen=127.0.0.1:", port),
         absl::StrCat("--replay=127.0.0.1:", replay_port), "--port_file=" + dir_ + "/learner.port",
         "--run_dir=" + dir_ + "/learner", "--log_every_s=1"},
        dir_ + "/learner.log");
    learner_port = learner.WaitForPort(dir_ + "/learner.port");
    if (learner_port == 0) return false;
    stub_ =
        v1::LearnerService::NewStub(MakeChannel(absl::StrCat("127.0.0.1:", learner_port)));
    return true;
  }

  bool StartActor(int id, const std::string& extra_set = "") {
    return actors[id].Start(
        {RMARL_ACTOR_BINARY, Set(extra_set), absl::StrCat("--replay=127.0.0.1:", replay_port),
         absl::StrCat("--learner=127.0.0.1:", learner_port), absl::StrCat("--actor_id=", id)},
        ActorLog(id));
  }
  std::string ActorLog(int id) const { return absl::StrCat(dir_, "/actor", id, ".log"); }

  bool Status(v1::TrainingStatus* status) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(3)));
    return stub_->GetStatus(&context, v1::StatusRequest(), status).ok();
  }

  // Polls the status (every 100 ms, at most `timeout`) until `pred` holds.
  template <typename Pred>
  bool WaitFor(Pred pred, absl::Duration timeout = absl::Seconds(45)) {
    const absl::Time end = absl::Now() + timeout;
    while (absl::Now() < end) {
      v1::TrainingStatus s;
      if (Status(&s) && pred(s)) return true;
      absl::SleepFor(absl::Milliseconds(100));
    }
    return false;
  }

  static const v1::ActorStatus* FindActor(const v1::TrainingStatus& s, uint64_t id) {
    for (const v1::ActorStatus& a : s.actors())
      if (a.actor_id() == id) return &a;
    return nullptr;
  }

  std::string Logs() {
    std::string out = "--- replay\n" + replay.Log() + "--- learner\n" + learner.Log();
    for (auto& [id, p] : actors) absl::StrAppend(&out, "--- actor ", id, "\n", p.Log());
    return out;
  }

  const std::string dir_;
  Process replay, learner;
  std::map<int, Process> actors;
  int replay_port = 0, learner_port = 0;
  std::unique_ptr<replay::ReplayClient> replay_client;

 private:
  std::unique_ptr<v1::LearnerService::Stub> stub_;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool BothActorsAtLeast(const v1::TrainingStatus& s, uint64_t version) {
  const v1::ActorStatus* a = Cluster::FindActor(s, 1);
  const v1::ActorStatus* b = Cluster::FindActor(s, 2);
  return a != nullptr && b != nullptr && a->alive() && b->alive() &&
         a->policy_version() >= version && b->policy_version() >= version;
}

// Starts replay, learner and actors 1 and 2, and waits until updates run.
void StartAll(Cluster& c) {
  ASSERT_TRUE(c.StartReplay()) << c.Logs();
  ASSERT_TRUE(c.StartLearner()) << c.Logs();
  ASSERT_TRUE(c.StartActor(1));
  ASSERT_TRUE(c.StartActor(2));
  ASSERT_TRUE(c.WaitFor([](const v1::TrainingStatus& s) { return s.updates() >= 30; })) << c.Logs();
}

TEST(ClusterTest, TransitionsFlowAtTheScheduleAndWeightsReachBothActors) {
  Cluster c("flow");
  StartAll(c);
  ASSERT_TRUE(c.WaitFor([](const v1::TrainingStatus& s) {
    return s.updates() >= 100 && BothActorsAtLeast(s, 10) && s.teams_size() == 1 &&
           s.teams(0).episodes() > 0;
  })) << c.Logs();
  // rmarlctl shows the same, as a table and as JSON.
  Process ctl;
  const std::string out = c.dir_ + "/ctl.txt";
  ctl.Start({RMARLCTL_BINARY, "status", absl::StrCat("--learner=127.0.0.1:", c.learner_port),
             absl::StrCat("--replay=127.0.0.1:", c.replay_port)},
            c.dir_ + "/ctl.log", out);
  EXPECT_EQ(ctl.Wait(absl::Seconds(20)), 0) << ctl.Log();
  const std::string table = ReadFile(out);
  EXPECT_THAT(table, HasSubstr("simple_spread"));
  EXPECT_THAT(table, HasSubstr("2 live of 2"));
  EXPECT_THAT(table, HasSubstr("weights version"));
  ctl.Start(
      {RMARLCTL_BINARY, "status", "--json", absl::StrCat("--learner=127.0.0.1:", c.learner_port)},
      c.dir_ + "/ctl.log", out);
  EXPECT_EQ(ctl.Wait(absl::Seconds(20)), 0) << ctl.Log();
  EXPECT_THAT(ReadFile(out), HasSubstr("\"live_actors\":2"));
  v1::TrainingStatus s;
  ASSERT_TRUE(c.Status(&s));
  const v1::ReplayInfo& r = s.replay();
  EXPECT_EQ(s.config().env().scenario(), "simple_spread");
  EXPECT_GT(s.uptime_ms(), 0);
  EXPECT_EQ(s.live_actors(), 2);
  EXPECT_GT(s.env_steps(), static_cast<uint64_t>(kMinSize));
  EXPECT_GT(s.updates_per_s(), 0);
  EXPECT_GT(s.env_steps_per_s(), 0);
  EXPECT_LT(s.teams(0).mean_true_return(), 0);  // simple_spread's rewards are negative.
  EXPECT_TRUE(s.teams(0).metrics().contains("occupied_landmarks"));
  // The reference schedule: one round (a batch per agent) per 100 env steps after the
  // minimum size, within the limiter's error buffer (25 rounds here) and the few rounds
  // prefetched but not yet used.
  const double spi = r.rate_limiter().samples_per_insert();
  EXPECT_DOUBLE_EQ(spi, kAgents * kBatch / 100.0);
  const double expected_rounds = (static_cast<double>(r.total_inserts()) - kMinSize) / 100.0;
  EXPECT_NEAR(static_cast<double>(s.updates()), expected_rounds, 25 + 8)
      << "inserts " << r.total_inserts() << " sampled " << r.total_sampled();
  const double sampled_rounds = static_cast<double>(r.total_sampled()) / (kAgents * kBatch);
  EXPECT_GE(sampled_rounds, static_cast<double>(s.updates()));
  EXPECT_LE(sampled_rounds, static_cast<double>(s.updates()) + 8);
  // Weight versions: one per publish_every updates, plus the initial one.
  EXPECT_GE(s.weights_version(), s.updates() / kPublishEvery);
  EXPECT_GT(s.weight_swaps(), 0);
  EXPECT_GT(s.weight_swap_latency_p50_us(), 0) << "swaps happened, so their latency is measured";
}

TEST(ClusterTest, AKilledActorIsMarkedDeadAndARestartedOneRejoinsWithTheLatestWeights) {
  Cluster c("actor_kill");
  StartAll(c);
  ASSERT_TRUE(c.WaitFor([](const v1::TrainingStatus& s) { return BothActorsAtLeast(s, 2); }))
      << c.Logs();
  EXPECT_EQ(c.actors[2].Stop(SIGKILL), -SIGKILL);
  ASSERT_TRUE(c.WaitFor([](const v1::TrainingStatus& s) {
    const v1::ActorStatus* a = Cluster::FindActor(s, 2);
    return a != nullptr && !a->alive() && s.live_actors() == 1;
  })) << c.Logs();
  v1::TrainingStatus dead;
  ASSERT_TRUE(c.Status(&dead));
  // The learner goes on with actor 1 alone.
  ASSERT_TRUE(c.WaitFor([&](const v1::TrainingStatus& s) {
    return s.updates() >= dead.updates() + 20;
  })) << c.Logs();
  v1::TrainingStatus before;
  ASSERT_TRUE(c.Status(&before));
  ASSERT_TRUE(c.StartActor(2));
  ASSERT_TRUE(c.WaitFor([&](const v1::TrainingStatus& s) {
    const v1::ActorStatus* a = Cluster::FindActor(s, 2);
    return a != nullptr && a->alive() && s.live_actors() == 2 &&
           a->policy_version() >= before.weights_version();
  })) << c.Logs();
}

TEST(ClusterTest, ReplayRestartLosesNoAckedTransitionAndTrainingResumes) {
  Cluster c("replay_restart");
  StartAll(c);
  const int port = c.replay_port;
  absl::StatusOr<v1::ReplayInfo> before = c.replay_client->Info();
  ASSERT_TRUE(before.ok());
  EXPECT_EQ(c.replay.Stop(SIGTERM), 0) << c.replay.Log();
  ASSERT_TRUE(c.StartReplay(port)) << c.Logs();  // Same port: actors and learner reconnect.
  absl::StatusOr<v1::ReplayInfo> restored = c.replay_client->Info();
  ASSERT_TRUE(restored.ok());
  EXPECT_TRUE(restored->restored());
  EXPECT_GE(restored->total_inserts(), before->total_inserts());
  v1::TrainingStatus after_restart;
  ASSERT_TRUE(c.Status(&after_restart));
  ASSERT_TRUE(c.WaitFor([&](const v1::TrainingStatus& s) {
    return s.replay().total_inserts() > restored->total_inserts() + 2000 &&
           s.updates() >= after_restart.updates() + 10;
  })) << c.Logs();
  // Both actors have reconnected and stored new chunks (the inserts above could all be one
  // actor's while the other still waits out its reconnect backoff), so both can flush.
  auto stored = [](const v1::ReplayInfo& info, uint64_t id) -> uint64_t {
    for (const v1::ActorSequence& a : info.actors())
      if (a.actor_id() == id) return a.transitions();
    return 0;
  };
  bool both_inserting = false;
  for (int poll = 0; poll < 450 && !both_inserting; ++poll) {  // At most 45 s.
    absl::StatusOr<v1::ReplayInfo> now = c.replay_client->Info();
    both_inserting = now.ok() && stored(*now, 1) > stored(*restored, 1) &&
                     stored(*now, 2) > stored(*restored, 2);
    if (!both_inserting) absl::SleepFor(absl::Milliseconds(100));
  }
  ASSERT_TRUE(both_inserting) << c.Logs();
  // Every transition an actor saw acked is in the table's count for it: resent chunks were
  // deduplicated, none was lost.
  for (int id : {1, 2}) {
    EXPECT_EQ(c.actors[id].Stop(SIGTERM), 0) << c.actors[id].Log();
    std::smatch m;
    const std::string log = c.actors[id].Log();
    ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(\((\d+) transitions\) acked)"))) << log;
    const uint64_t acked = std::stoull(m[1]);
    absl::StatusOr<v1::ReplayInfo> info = c.replay_client->Info();
    ASSERT_TRUE(info.ok());
    bool found = false;
    for (const v1::ActorSequence& a : info->actors()) {
      if (a.actor_id() != static_cast<uint64_t>(id)) continue;
      found = true;
      EXPECT_EQ(a.transitions(), acked) << "actor " << id;
    }
    EXPECT_TRUE(found) << "actor " << id;
    EXPECT_GT(acked, 0u);
  }
}

TEST(ClusterTest, AKilledLearnerResumesFromItsCheckpointAndVersionsKeepIncreasing) {
  Cluster c("learner_kill");
  StartAll(c);
  ASSERT_TRUE(c.WaitFor([](const v1::TrainingStatus& s) {
    return s.updates() >= 45 && !s.last_checkpoint().empty() && BothActorsAtLeast(s, 2);
  })) << c.Logs();
  v1::TrainingStatus before;
  ASSERT_TRUE(c.Status(&before));
  EXPECT_EQ(c.learner.Stop(SIGKILL), -SIGKILL);
  ASSERT_TRUE(c.StartLearner(c.learner_port)) << c.Logs();
  v1::TrainingStatus resumed;
  ASSERT_TRUE(c.Status(&resumed)) << c.Logs();
  EXPECT_THAT(resumed.last_checkpoint(), HasSubstr("resumed"));
  EXPECT_GE(resumed.updates(), 40u);  // Checkpoints every 20 updates.
  EXPECT_LE(resumed.updates(), before.updates() + 20);
  EXPECT_GT(resumed.weights_version(), before.weights_version());
  ASSERT_TRUE(c.WaitFor([&](const v1::TrainingStatus& s) {
    return s.updates() >= resumed.updates() + 10 &&
           BothActorsAtLeast(s, before.weights_version() + 1);
  })) << c.Logs();
}

TEST(ClusterTest, ProcessesOfAnotherScenarioAreRefusedWithAClearError) {
  Cluster c("bad_input");
  // rmarlctl without a learner: a clear message, exit 1.
  Process ctl;
  ctl.Start({RMARLCTL_BINARY, "status", "--learner=127.0.0.1:1", "--timeout_s=2"},
            c.dir_ + "/ctl.log");
  EXPECT_EQ(ctl.Wait(absl::Seconds(20)), 1);
  EXPECT_THAT(ctl.Log(), HasSubstr("the learner at 127.0.0.1:1 did not answer"));

  ASSERT_TRUE(c.StartReplay()) << c.Logs();
  ASSERT_TRUE(c.StartLearner()) << c.Logs();
  ASSERT_TRUE(c.StartActor(7, ",env.scenario=simple_tag"));
  EXPECT_EQ(c.actors[7].Wait(absl::Seconds(30)), 2) << c.actors[7].Log();
  EXPECT_THAT(c.actors[7].Log(), HasSubstr("scenario"));
  EXPECT_THAT(c.actors[7].Log(), HasSubstr("simple_tag"));

  Process learner;
  learner.Start(
      {RMARL_LEARNER_BINARY, c.Set(",env.scenario=simple_tag"), "--listen=127.0.0.1:0",
       absl::StrCat("--replay=127.0.0.1:", c.replay_port), "--run_dir=" + c.dir_ + "/other"},
      c.dir_ + "/other_learner.log");
  EXPECT_EQ(learner.Wait(absl::Seconds(30)), 2) << learner.Log();
  EXPECT_THAT(learner.Log(), HasSubstr("replay.schema.scenario"));

  // A chunk of another schema, written straight to the replay server: refused, naming the
  // field, and the stream goes on.
  grpc::ClientContext context;
  auto stream = c.replay_client->stub().Insert(&context);
  v1::InsertRequest request;
  *request.mutable_chunk() =
      replay::testing::MakeChunk(replay::testing::SchemaFor("simple_tag"), 9, 0, 4, 0.0f);
  ASSERT_TRUE(stream->Write(request));
  v1::InsertAck ack;
  ASSERT_TRUE(stream->Read(&ack));
  EXPECT_EQ(ack.status().code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ack.status().message(), HasSubstr("schema"));
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

}  // namespace
}  // namespace rmarl
