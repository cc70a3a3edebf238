// The policy export end to end: what rmarl-train writes, what evaluation reads, and the
// conversion of a run that has only its algorithm checkpoint.
#include <filesystem>
#include <fstream>

#include "codec/policy_export.h"
#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "learner/trainer.h"
#include "tests/testing/status_matchers.h"
#include "tools/eval.h"
#include "tools/run_actors.h"

namespace rmarl::learner {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

// A short simple_push run (both teams) in a fresh directory.
std::string TrainRun(const std::string& name, TrainerResult* result, int seed = 1) {
  const std::string dir = ::testing::TempDir() + name;
  std::filesystem::remove_all(dir);
  TrainerOptions o;
  o.config = *ParseExperimentConfig(
      "", {"env.scenario=simple_push", "algorithm.batch_size=32", "algorithm.learning_starts=200",
           "replay.capacity=5000", "replay.max_chunk_transitions=100",
           "actors.chunk_transitions=64", "replay.rate_limiter.min_size_to_sample=200",
           "replay.rate_limiter.error_buffer=1e9", "algorithm.hidden_units=16",
           "seed=" + std::to_string(seed)});
  o.max_episodes = 40;
  o.log_every_episodes = 20;
  o.checkpoint_every_episodes = 20;
  o.run_dir = dir;
  absl::StatusOr<TrainerResult> r = (*Trainer::Create(o))->Run();
  EXPECT_TRUE(r.ok()) << r.status();
  if (r.ok()) *result = *r;
  return dir;
}

std::string Weights(const tools::RunActors& run) {
  std::string out;
  for (const models::Mlp& net : run.actors) {
    const torch::Tensor flat = net->flat().contiguous();
    out.append(reinterpret_cast<const char*>(flat.data_ptr<float>()), flat.numel() * 4);
  }
  return out;
}

tools::EvalOptions Eval(const std::string& agents, const std::string& adversaries) {
  tools::EvalOptions e;
  e.agents_run = agents;
  e.adversaries_run = adversaries;
  e.episodes = 50;
  e.seed = 3;
  return e;
}

TEST(PolicyExportRunTest, TheTrainerWritesTheActorsOfItsCheckpoint) {
  TrainerResult r;
  const std::string dir = TrainRun("rmarl_policy_export_run", &r);
  absl::StatusOr<v1::PolicyExport> e = ReadPolicyExport(dir + "/policy.rmpol");
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->scenario(), "simple_push");
  EXPECT_EQ(e->hidden_units(), 16);
  EXPECT_EQ(e->updates(), static_cast<uint64_t>(r.updates));
  EXPECT_EQ(e->env_steps(), static_cast<uint64_t>(r.env_steps));
  EXPECT_EQ(e->source(), "rmarl-train");
  // Only the actors: 6 tensors an agent, nothing of the critics.
  EXPECT_EQ(e->tensors_size(), 12);
  for (const v1::NamedTensor& t : e->tensors()) EXPECT_THAT(t.name(), HasSubstr(".policy."));

  absl::StatusOr<tools::RunActors> from_export = tools::LoadRunActors(dir);
  absl::StatusOr<tools::RunActors> from_ckpt = tools::LoadRunActorsFromCheckpoint(dir);
  ASSERT_TRUE(from_export.ok()) << from_export.status();
  ASSERT_TRUE(from_ckpt.ok()) << from_ckpt.status();
  EXPECT_EQ(from_export->source, dir + "/policy.rmpol");
  EXPECT_EQ(Weights(*from_export), Weights(*from_ckpt));
  EXPECT_EQ(from_ckpt->updates, static_cast<uint64_t>(r.updates));
}

TEST(PolicyExportRunTest, EvaluationOfTheExportAloneIsTheCheckpointsEvaluation) {
  TrainerResult r;
  const std::string a = TrainRun("rmarl_policy_export_a", &r);
  const std::string b = TrainRun("rmarl_policy_export_b", &r, 2);
  // Before: both runs as they were trained; after: b keeps only its record (no checkpoint),
  // a only its checkpoint (no export, the fallback of older run directories).
  absl::StatusOr<tools::EvalResult> before = tools::Evaluate(Eval(a, b));
  ASSERT_TRUE(before.ok()) << before.status();
  std::filesystem::remove(b + "/algorithm.ckpt");
  std::filesystem::remove(a + "/policy.rmpol");
  absl::StatusOr<tools::EvalResult> after = tools::Evaluate(Eval(a, b));
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(tools::EvalToJson(*before, Eval(a, b)), tools::EvalToJson(*after, Eval(a, b)));
  // A run with neither file is named as such.
  std::filesystem::remove(a + "/algorithm.ckpt");
  EXPECT_THAT(tools::Evaluate(Eval(a, b)),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("a run without a policy")));
}

TEST(PolicyExportRunTest, ADamagedOrForeignExportIsRefusedNotReadAround) {
  TrainerResult r;
  const std::string dir = TrainRun("rmarl_policy_export_bad", &r);
  const std::string path = dir + "/policy.rmpol";
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 4;
  { std::ofstream(path, std::ios::binary) << flipped; }
  // The checkpoint is still there: a corrupt export must not silently fall back to it.
  EXPECT_THAT(tools::LoadRunActors(dir),
              StatusIs(absl::StatusCode::kDataLoss, HasSubstr("policy.rmpol")));
  { std::ofstream(path, std::ios::binary) << bytes; }
  ASSERT_TRUE(tools::LoadRunActors(dir).ok());
  // The run's config says another width than the export: refused, naming the field.
  std::string config;
  {
    std::ifstream in(dir + "/config.textproto");
    config.assign(std::istreambuf_iterator<char>(in), {});
  }
  const size_t at = config.find("hidden_units: 16");
  ASSERT_NE(at, std::string::npos);
  config.replace(at, 16, "hidden_units: 32");
  { std::ofstream(dir + "/config.textproto") << config; }
  EXPECT_THAT(tools::LoadRunActors(dir),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("the config's algorithm.hidden_units is 32")));
}

}  // namespace
}  // namespace rmarl::learner
