#include "learner/trainer.h"

#include <cmath>
#include <filesystem>
#include <tuple>
#include <fstream>
#include <random>

#include "config/config.h"
#include "envs/vector_env.h"
#include "tools/eval.h"
#include "envs/scenario.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "learner/multi_agent_ddpg.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::learner {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

constexpr int64_t kContinuousLearningEpisodes = 8000;

v1::ExperimentConfig Small(const std::string& scenario, const std::string& algorithm) {
  return *ParseExperimentConfig(
      "", {"env.scenario=" + scenario, "algorithm.agents=" + algorithm,
           "algorithm.adversaries=" + algorithm, "algorithm.batch_size=32",
           "algorithm.learning_starts=200", "replay.capacity=5000",
           "replay.max_chunk_transitions=100", "actors.chunk_transitions=64",
           "replay.rate_limiter.min_size_to_sample=200", "replay.rate_limiter.error_buffer=1e9"});
}

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

TEST(TrainerTest, FollowsTheReferenceScheduleAndWritesMetrics) {
  const std::string dir = ::testing::TempDir() + "rmarl_trainer";
  std::filesystem::remove_all(dir);
  TrainerOptions o;
  o.config = Small("simple_spread", "MADDPG");
  o.max_episodes = 40;  // 1000 env steps.
  o.log_every_episodes = 10;
  o.run_dir = dir;
  auto trainer = *Trainer::Create(o);
  absl::StatusOr<TrainerResult> r = trainer->Run();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->env_steps, 1000);
  // An update opportunity every 100 steps; the first at 200 stored transitions: 9 rounds.
  EXPECT_EQ(r->updates, 9);
  const auto csv = Lines(dir + "/metrics.csv");
  ASSERT_EQ(csv.size(), 5u);  // Header + 4 windows of 10 episodes.
  EXPECT_THAT(csv[0], HasSubstr("episodes,env_steps,updates"));
  EXPECT_THAT(csv[0], HasSubstr("occupied_landmarks"));
  EXPECT_EQ(Lines(dir + "/metrics.jsonl").size(), 4u);
  EXPECT_TRUE(std::filesystem::exists(dir + "/algorithm.ckpt"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/config.textproto"));
}

// Two critic steps per update: the trainer draws a batch per agent and critic step, so every
// critic took two Adam steps a round and every actor one (read back from the checkpoint).
TEST(TrainerTest, TwoCriticStepsPerUpdateStepEachCriticTwiceARound) {
  const std::string dir = ::testing::TempDir() + "rmarl_trainer_two_critic_steps";
  std::filesystem::remove_all(dir);
  TrainerOptions o;
  o.config = Small("simple_spread", "MADDPG");
  o.config.mutable_algorithm()->set_critic_steps_per_update(2);
  o.max_episodes = 40;
  o.log_every_episodes = 40;
  o.run_dir = dir;
  absl::StatusOr<TrainerResult> r = (*Trainer::Create(o))->Run();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->updates, 9);
  auto algo = *MultiAgentDdpg::Create(
      DdpgOptions::FromConfig(o.config, {18, 18, 18}, {false, false, false}));
  ASSERT_TRUE(algo->Load(dir + "/algorithm.ckpt").ok());
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(algo->critic_steps(i), 18) << i;
    EXPECT_EQ(algo->actor_steps(i), 9) << i;
  }
}

TEST(TrainerTest, MixedTeamsAndVectorEnvsRun) {
  TrainerOptions o;
  o.config = Small("simple_tag", "RMADDPG");
  o.config.mutable_algorithm()->set_adversaries(v1::M3DDPG);
  o.num_envs = 4;
  o.max_episodes = 40;
  o.log_every_episodes = 20;
  auto trainer = *Trainer::Create(o);
  absl::StatusOr<TrainerResult> r = trainer->Run();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->env_steps, 1000);
  EXPECT_EQ(r->updates, 9);
}

// rmarl-train's engine on every registered game with each algorithm (both teams): the
// reference schedule's rounds run, the game's own metrics head metrics.csv, a checkpoint is
// written. Games with speaking agents train their comm parts as Gumbel-softmax parts.
// Each also with CONTINUOUS actions (every part one box, squashed deterministic actors).
class EveryGameTrainerTest
    : public ::testing::TestWithParam<std::tuple<std::string, std::string, bool>> {};

TEST_P(EveryGameTrainerTest, TrainsAndWritesTheGamesMetrics) {
  const auto& [scenario, algorithm, continuous] = GetParam();
  const std::string dir = ::testing::TempDir() + "rmarl_trainer_" + scenario + "_" + algorithm +
                          (continuous ? "_continuous" : "");
  std::filesystem::remove_all(dir);
  TrainerOptions o;
  o.config = Small(scenario, algorithm);
  if (continuous) o.config.mutable_env()->set_action_space(v1::CONTINUOUS);
  o.config.mutable_env()->mutable_reward_uncertainty()->set_lambda(1.0);
  o.num_envs = 4;
  o.max_episodes = 40;  // 1000 env steps.
  o.log_every_episodes = 20;
  o.run_dir = dir;
  auto trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  absl::StatusOr<TrainerResult> r = (*trainer)->Run();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->env_steps, 1000);
  EXPECT_EQ(r->updates, 9);
  EXPECT_TRUE(std::isfinite(r->last_agents_true_return));
  const auto csv = Lines(dir + "/metrics.csv");
  ASSERT_EQ(csv.size(), 3u);
  const std::vector<std::string> metrics = (*envs::CreateScenario(scenario))->info().metric_names;
  for (const std::string& m : metrics) EXPECT_THAT(csv[0], HasSubstr(m));
  EXPECT_TRUE(std::filesystem::exists(dir + "/algorithm.ckpt"));
}

INSTANTIATE_TEST_SUITE_P(
    AllGames, EveryGameTrainerTest,
    ::testing::Combine(::testing::ValuesIn(envs::RegisteredScenarios()),
                       ::testing::Values("MADDPG", "M3DDPG", "RMADDPG"), ::testing::Bool()),
    [](const ::testing::TestParamInfo<EveryGameTrainerTest::ParamType>& p) {
      return std::get<0>(p.param) + "_" + std::get<1>(p.param) +
             (std::get<2>(p.param) ? "_continuous" : "");
    });

// A short MADDPG run with CONTINUOUS actions on simple_spread, then its deterministic team
// against a team that plays uniform points of the box, on the same evaluation seeds. The
// reward is minus the summed distance of each landmark to its nearest agent (minus
// collisions); a random team jitters around its spawn points, so its distance is what the
// spawn gives. The margin is fixed from that design before any run: a team that learned to
// head for the landmarks removes at least a fifth of that distance (return >= 0.8 x the
// random team's, both negative), and the two means are apart by more than their 95%
// intervals.
TEST(TrainerTest, ContinuousMaddpgLearnsSimpleSpreadClearlyAboveARandomTeam) {
  const std::string dir = ::testing::TempDir() + "rmarl_trainer_continuous_learns";
  std::filesystem::remove_all(dir);
  TrainerOptions o;
  o.config = *ParseExperimentConfig(
      "", {"env.scenario=simple_spread", "env.action_space=CONTINUOUS",
           "env.reward_uncertainty.lambda=0", "algorithm.agents=MADDPG",
           "algorithm.adversaries=MADDPG", "replay.capacity=1000000"});
  o.num_envs = 8;
  o.max_episodes = kContinuousLearningEpisodes;
  o.log_every_episodes = 500;
  o.run_dir = dir;
  auto trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  ASSERT_TRUE((*trainer)->Run().ok());
  tools::EvalOptions e;
  e.agents_run = dir;
  e.episodes = 400;
  e.seed = 9;
  absl::StatusOr<tools::EvalResult> trained = tools::Evaluate(e);
  ASSERT_TRUE(trained.ok()) << trained.status();
  double trained_mean = 0, trained_ci = 0;
  for (const tools::MetricStat& m : trained->metrics) {
    if (m.name == "agents_true_return") std::tie(trained_mean, trained_ci) = std::pair(m.mean, m.ci95);
  }
  // The random team, on the evaluation's seeds and env count.
  envs::EnvOptions env_options;
  env_options.continuous_actions = true;
  auto vec = *envs::VectorEnv::Create("simple_spread", 100, e.seed, env_options);
  std::mt19937 gen(5);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<double> returns;
  while (returns.size() < 400) {
    std::vector<std::vector<float>> actions(vec->num_agents());
    std::vector<absl::Span<const float>> spans;
    for (int i = 0; i < vec->num_agents(); ++i) {
      for (int k = 0; k < 100 * vec->info().agents[i].action_dim; ++k) actions[i].push_back(unit(gen));
      spans.emplace_back(actions[i]);
    }
    ASSERT_TRUE(vec->Step(spans).ok());
    for (const envs::EpisodeSummary& ep : vec->TakeFinishedEpisodes()) {
      double team = 0;
      for (double r : ep.true_return) team += r;
      returns.push_back(team);
    }
  }
  double random_mean = 0, sq = 0;
  for (double r : returns) random_mean += r / returns.size();
  for (double r : returns) sq += (r - random_mean) * (r - random_mean);
  const double random_ci = 1.96 * std::sqrt(sq / (returns.size() - 1) / returns.size());
  EXPECT_LT(random_mean, 0);
  EXPECT_GE(trained_mean, 0.8 * random_mean)
      << "trained " << trained_mean << " +- " << trained_ci << ", random " << random_mean
      << " +- " << random_ci;
  EXPECT_GT(trained_mean - trained_ci, random_mean + random_ci);
}

TEST(TrainerTest, SameSeedSameReturns) {
  auto run = [](uint64_t seed) {
    TrainerOptions o;
    o.config = Small("simple_push", "MADDPG");
    o.config.set_seed(seed);
    o.max_episodes = 20;
    o.log_every_episodes = 20;
    return (*(*Trainer::Create(o))->Run()).last_agents_true_return;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

// The oracle stores the true reward: the learner never sees the noise, so a lambda 2 oracle
// run trains exactly as a lambda 0 run (the noise has its own random stream).
TEST(TrainerTest, OracleTrainsOnTheTrueReward) {
  auto run = [](double lambda, bool oracle) {
    TrainerOptions o;
    o.config = Small("simple_spread", "MADDPG");
    o.config.mutable_env()->mutable_reward_uncertainty()->set_lambda(lambda);
    o.config.mutable_algorithm()->set_oracle_true_reward(oracle);
    o.max_episodes = 40;
    o.log_every_episodes = 40;
    return (*(*Trainer::Create(o))->Run()).last_agents_true_return;
  };
  const double clean = run(0.0, false);
  EXPECT_EQ(run(2.0, true), clean);
  EXPECT_NE(run(2.0, false), clean) << "noisy rewards change the updates";
}

TEST(TrainerTest, BadOptionsAreRejected) {
  TrainerOptions o;
  o.config = Small("simple_spread", "MADDPG");
  o.num_envs = 0;
  EXPECT_THAT(Trainer::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("--envs")));
  o.num_envs = 1;
  o.config.mutable_algorithm()->set_batch_size(6000);  // Larger than the replay.
  EXPECT_THAT(Trainer::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.batch_size")));
}

}  // namespace
}  // namespace rmarl::learner
