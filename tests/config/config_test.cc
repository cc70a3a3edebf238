#include "config/config.h"

#include <filesystem>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace rmarl {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::AllOf;
using ::testing::HasSubstr;
constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;

TEST(ConfigTest, DefaultsAreValidAndFollowTheReferenceSchedule) {
  const v1::ExperimentConfig c = DefaultExperimentConfig();
  EXPECT_TRUE(ValidateExperimentConfig(c).ok()) << ValidateExperimentConfig(c);
  EXPECT_EQ(c.env().scenario(), "simple_spread");
  EXPECT_EQ(c.algorithm().agents(), v1::RMADDPG);
  EXPECT_EQ(c.env().reward_uncertainty().lambda(), 1.0);
  EXPECT_EQ(c.replay().capacity(), 1'000'000);
  // One update round (a batch of 1024 for each of the 3 agents) per 100 env steps.
  const v1::RateLimiterConfig limiter = EffectiveRateLimiter(c);
  EXPECT_DOUBLE_EQ(limiter.samples_per_insert(), 3 * 10.24);
  EXPECT_DOUBLE_EQ(limiter.error_buffer(), 30.72 * 4096 + 3072);
  EXPECT_EQ(limiter.min_size_to_sample(), 25'600);
  // Another scenario, another agent count; explicit values stay as written.
  v1::ExperimentConfig tag = c;
  tag.mutable_env()->set_scenario("simple_tag");
  EXPECT_DOUBLE_EQ(EffectiveRateLimiter(tag).samples_per_insert(), 4 * 10.24);
  tag.mutable_replay()->mutable_rate_limiter()->set_samples_per_insert(2.5);
  tag.mutable_replay()->mutable_rate_limiter()->set_error_buffer(1e6);
  EXPECT_DOUBLE_EQ(EffectiveRateLimiter(tag).samples_per_insert(), 2.5);
  EXPECT_DOUBLE_EQ(EffectiveRateLimiter(tag).error_buffer(), 1e6);
  EXPECT_EQ(c.addresses().replay(), "127.0.0.1:50051");  // Loopback by default.
}

TEST(ConfigTest, EveryShippedConfigLoadsAndNamesItsScenario) {
  int count = 0;
  for (const auto& e : std::filesystem::directory_iterator(RMARL_SOURCE_DIR "/deploy/configs")) {
    if (e.path().extension() != ".textproto") continue;
    absl::StatusOr<v1::ExperimentConfig> c = LoadExperimentConfig(e.path().string());
    ASSERT_TRUE(c.ok()) << e.path() << ": " << c.status();
    EXPECT_EQ(c->env().scenario(), e.path().stem().string());
    ++count;
  }
  EXPECT_EQ(count, 5);  // The paper's four games and simple_formation.
}

TEST(ConfigTest, PresetFillsHyperparametersAndTheFileWinsOverIt) {
  absl::StatusOr<v1::ExperimentConfig> c =
      ParseExperimentConfig("algorithm { preset: 'robust-marl-pytorch' lr_critic: 0.005 }");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->algorithm().lr_actor(), 1e-4);
  EXPECT_EQ(c->algorithm().lr_critic(), 0.005);
  EXPECT_EQ(c->algorithm().grad_clip(), v1::GLOBAL_NORM);
  EXPECT_TRUE(c->algorithm().target_init_copy());
  EXPECT_EQ(c->algorithm().agents(), v1::RMADDPG);  // Not part of the preset.
  absl::StatusOr<v1::ExperimentConfig> tf = ParseExperimentConfig("");
  EXPECT_EQ(tf->algorithm().lr_actor(), 1e-2);
  EXPECT_EQ(tf->algorithm().grad_clip(), v1::PER_TENSOR);
}

TEST(ConfigTest, UnknownFieldsAndBadSyntaxNameFieldAndLine) {
  EXPECT_THAT(ParseExperimentConfig("env { scenario: 'simple_tag' }\nreplay { capcity: 5 }", {},
                                    "x.textproto"),
              StatusIs(kInvalid, AllOf(HasSubstr("x.textproto:2:"), HasSubstr("capcity"))));
  EXPECT_THAT(ParseExperimentConfig("env { scenario: 'simple_tag' "),
              StatusIs(kInvalid, HasSubstr("config:1:")));
  EXPECT_THAT(ParseExperimentConfig("algorithm { agents: DQN }"),
              StatusIs(kInvalid, HasSubstr("DQN")));
  EXPECT_THAT(LoadExperimentConfig("/nonexistent.textproto"),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("--config")));
}

TEST(ConfigTest, OutOfRangeValuesNameTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"replay { capacity: -5 }", "replay.capacity"},
      {"env { scenario: 'simple_world' }", "env.scenario"},
      {"env { reward_uncertainty { lambda: -1 } }", "env.reward_uncertainty.lambda"},
      {"env { reward_uncertainty { kappa: 0 } }", "env.reward_uncertainty.kappa"},
      {"env { episode_limit: 0 }", "env.episode_limit"},
      {"algorithm { gamma: 1.5 }", "algorithm.gamma"},
      {"algorithm { lr_actor: 0 }", "algorithm.lr_actor"},
      {"algorithm { preset: 'keras' }", "algorithm.preset"},
      {"algorithm { batch_size: 0 }", "algorithm.batch_size"},
      {"replay { rate_limiter { samples_per_insert: -1 } }",
       "replay.rate_limiter.samples_per_insert"},
      {"replay { rate_limiter { min_size_to_sample: 2000000 } }",
       "replay.rate_limiter.min_size_to_sample"},
      {"replay { rate_limiter { error_buffer: 10 } }", "replay.rate_limiter.error_buffer"},
      {"actors { chunk_transitions: 100000 }", "actors.chunk_transitions"},
      {"addresses { replay: 'localhost' }", "addresses.replay"},
      {"checkpoint { dir: '' }", "checkpoint.dir"},
      {"limits { max_sample_rows: 0 }", "limits.max_sample_rows"},
      {"limits { max_streams_per_method: -1 }", "limits.max_streams_per_method"},
      {"limits { max_message_bytes: 4294967296 }", "limits.max_message_bytes"},
      {"limits { max_sample_bytes: 134217728 }", "limits.max_sample_bytes"},
      {"limits { max_abs_value: inf }", "limits.max_abs_value"},
      {"limits { max_sequence_gap: 0 }", "limits.max_sequence_gap"},
      {"replay { rate_limiter { timeout_ms: 120000 } }", "replay.rate_limiter.timeout_ms"},
      {"algorithm { exploration { noise_scale: -0.1 } }", "algorithm.exploration.noise_scale"},
      {"algorithm { exploration { noise_scale: nan } }", "algorithm.exploration.noise_scale"},
      {"algorithm { exploration { final_noise_scale: -1 } }",
       "algorithm.exploration.final_noise_scale"},
      {"algorithm { exploration { decay_env_steps: -5 } }",
       "algorithm.exploration.decay_env_steps"},
      {"env { action_space: CONTINUOUS } algorithm { agents: RMADDPG nature_form: MODEL_BALL }",
       "algorithm.nature_form"},
      {"env { scenario: 'simple_spread' external { agents { name: 'a' obs_dim: 2 action_dim: 2 } } }",
       "env.scenario"},
      {"env { scenario: '' external { agents { name: 'a' obs_dim: 2 action_dim: 2 } } }",
       "env.scenario"},
      {"env { scenario: 'g' external { agents { name: 'a' obs_dim: 2 action_dim: 2 } "
       "agents { name: 'a' obs_dim: 2 action_dim: 2 } } }",
       "env.external.agents[1].name"},
      {"env { scenario: 'g' external { agents { name: 'a' obs_dim: 0 action_dim: 2 } } }",
       "env.external.agents[0].obs_dim"},
      {"env { scenario: 'g' external { agents { name: 'a' obs_dim: 3 action_dim: 0 } } }",
       "env.external.agents[0].action_dim"},
      {"env { scenario: 'g' action_space: CONTINUOUS external { agents { name: 'a' obs_dim: 3 "
       "action_dim: 2 } } }",
       "env.action_space"},
      {"env { scenario: 'g' reward_uncertainty { placement: BEFORE_SHARED_SUM } external { "
       "shared_reward: true agents { name: 'a' obs_dim: 3 action_dim: 2 } } }",
       "env.reward_uncertainty.placement"},
  };
  for (const auto& [text, field] : cases) {
    EXPECT_THAT(ParseExperimentConfig(text), StatusIs(kInvalid, HasSubstr(field + ":"))) << text;
  }
}

TEST(ConfigTest, FlagOverridesApplyAfterTheFileAndCheckTypes) {
  absl::StatusOr<v1::ExperimentConfig> c = ParseExperimentConfig(
      "replay { capacity: 50000 }",
      {"replay.capacity=60000", "env.scenario=simple_tag", "algorithm.adversaries=MADDPG",
       "algorithm.preset=robust-marl-pytorch", "env.reward_uncertainty.lambda=3"});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->replay().capacity(), 60000);
  EXPECT_EQ(c->env().scenario(), "simple_tag");
  EXPECT_EQ(c->algorithm().adversaries(), v1::MADDPG);
  EXPECT_EQ(c->algorithm().lr_actor(), 1e-4);  // The overridden preset applies.
  EXPECT_EQ(c->env().reward_uncertainty().lambda(), 3.0);
  EXPECT_THAT(ParseExperimentConfig("", {"replay.capcity=1"}),
              StatusIs(kInvalid, AllOf(HasSubstr("replay.capcity"), HasSubstr("no field"))));
  EXPECT_THAT(ParseExperimentConfig("", {"replay.capacity=many"}),
              StatusIs(kInvalid, AllOf(HasSubstr("replay.capacity"), HasSubstr("many"))));
  EXPECT_THAT(ParseExperimentConfig("", {"replay=1"}),
              StatusIs(kInvalid, HasSubstr("is a message")));
  EXPECT_THAT(ParseExperimentConfig("", {"replay.capacity"}),
              StatusIs(kInvalid, HasSubstr("field.path=value")));
  EXPECT_THAT(ParseExperimentConfig("", {"replay.capacity=-2"}),
              StatusIs(kInvalid, HasSubstr("replay.capacity:")));
}

TEST(ConfigTest, ARunDirectoryConfigWithoutLimitsGetsTheDefaultLimits) {
  v1::ExperimentConfig c = *ParseExperimentConfig("", {"limits.max_sample_rows=99"});
  EXPECT_EQ(c.limits().max_sample_rows(), 99);
  c.clear_limits();  // As written before the limits existed.
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(ConfigToText(c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->limits().max_sample_rows(), DefaultExperimentConfig().limits().max_sample_rows());
  EXPECT_GT(back->limits().max_message_bytes(), back->limits().max_sample_bytes());
}

TEST(ConfigTest, RunDirectoryConfigsKeepZeroValuesThatDifferFromTheDefaults) {
  // lambda 0 and gamma 0 are valid and differ from the defaults (1, 0.95); proto3 text leaves
  // zeros out, so a run directory's config must be read without defaults.
  absl::StatusOr<v1::ExperimentConfig> c = ParseExperimentConfig(
      "", {"env.reward_uncertainty.lambda=0", "algorithm.gamma=0", "algorithm.actor_reg=0"});
  ASSERT_TRUE(c.ok()) << c.status();
  const std::string text = ConfigToText(*c);
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(text);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->env().reward_uncertainty().lambda(), 0.0);
  EXPECT_EQ(back->algorithm().gamma(), 0.0);
  EXPECT_EQ(ConfigToText(*back), text);
  // Read over the defaults, the same text would mean lambda 1: the trap the function avoids.
  EXPECT_EQ(ParseExperimentConfig(text)->env().reward_uncertainty().lambda(), 1.0);
}

// The action space is the config's and the schema's: DISCRETE by default, CONTINUOUS on
// request, an unknown number refused; exploration's sigma 0 survives the run directory.
TEST(ConfigTest, TheActionSpaceReachesTheSchemaAndTheEnvOptions) {
  const v1::ExperimentConfig d = *ParseExperimentConfig("");
  EXPECT_EQ(d.env().action_space(), v1::DISCRETE);
  EXPECT_EQ(d.algorithm().exploration().noise_scale(), 0.1);
  EXPECT_FALSE(EnvOptionsFor(d).continuous_actions);
  const v1::Schema discrete = *SchemaFor(d);
  ASSERT_EQ(discrete.agents_size(), 3);
  for (const v1::AgentSchema& a : discrete.agents()) EXPECT_EQ(a.action_space(), v1::DISCRETE);
  absl::StatusOr<v1::ExperimentConfig> c = ParseExperimentConfig(
      "env { scenario: 'simple_speaker_listener' action_space: CONTINUOUS }",
      {"algorithm.exploration.noise_scale=0"});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_TRUE(EnvOptionsFor(*c).continuous_actions);
  const v1::Schema schema = *SchemaFor(*c);
  ASSERT_EQ(schema.agents_size(), 2);
  for (const v1::AgentSchema& a : schema.agents()) EXPECT_EQ(a.action_space(), v1::CONTINUOUS);
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(ConfigToText(*c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->env().action_space(), v1::CONTINUOUS);
  EXPECT_EQ(back->algorithm().exploration().noise_scale(), 0.0);
  v1::ExperimentConfig bad = d;
  bad.mutable_env()->set_action_space(static_cast<v1::ActionSpace>(7));
  EXPECT_THAT(ValidateExperimentConfig(bad), StatusIs(kInvalid, HasSubstr("env.action_space")));
}

// An external game's shape is the config's: names, teams, widths and each agent's own
// action space reach the game info and the schema, and survive the run directory.
TEST(ConfigTest, AnExternalGameIsDescribedByItsConfig) {
  absl::StatusOr<v1::ExperimentConfig> c = ParseExperimentConfig(
      "env { scenario: 'two_kinds' external { shared_reward: true "
      "agents { name: 'mover' obs_dim: 3 action_dim: 2 action_space: CONTINUOUS } "
      "agents { name: 'picker' obs_dim: 2 action_dim: 3 adversary: true } } }");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_TRUE(IsExternalGame(*c));
  EXPECT_EQ(NumAgents(*c), 2);
  const envs::ScenarioInfo info = *GameInfoFor(c->env());
  EXPECT_EQ(info.name, "two_kinds");
  EXPECT_TRUE(info.shared_reward);
  ASSERT_EQ(info.num_agents(), 2);
  EXPECT_EQ(info.agents[0].name, "mover");
  EXPECT_FALSE(info.agents[0].adversary);
  EXPECT_TRUE(info.agents[1].adversary);
  EXPECT_EQ(info.agents[1].part_dims(), std::vector<int64_t>{3});
  EXPECT_TRUE(info.metric_names.empty());
  const v1::Schema schema = *SchemaFor(*c);
  EXPECT_EQ(schema.scenario(), "two_kinds");
  ASSERT_EQ(schema.agents_size(), 2);
  EXPECT_EQ(schema.agents(0).obs_dim(), 3);
  EXPECT_EQ(schema.agents(0).action_space(), v1::CONTINUOUS);
  EXPECT_EQ(schema.agents(1).action_dim(), 3);
  EXPECT_EQ(schema.agents(1).action_space(), v1::DISCRETE);
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(ConfigToText(*c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(SchemaFor(*back)->DebugString(), schema.DebugString());
  EXPECT_FALSE(IsExternalGame(*ParseExperimentConfig("")));
}

TEST(ConfigTest, ARunDirectoryConfigWithSomeLimitsGetsTheDefaultsOfTheOthers) {
  // Written by a version that knew fewer limits: those it lacks take their defaults, the
  // ones it has keep their values.
  absl::StatusOr<v1::ExperimentConfig> c =
      ParseExperimentConfig("", {"limits.max_sample_rows=77", "env.reward_uncertainty.lambda=0"});
  ASSERT_TRUE(c.ok()) << c.status();
  c->mutable_limits()->clear_max_replay_actors();
  c->mutable_limits()->clear_stall_timeout_s();
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(ConfigToText(*c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->limits().max_sample_rows(), 77);
  EXPECT_EQ(back->limits().max_replay_actors(), 100'000);
  EXPECT_EQ(back->limits().stall_timeout_s(), 120);
  EXPECT_EQ(back->env().reward_uncertainty().lambda(), 0.0);
}

TEST(ConfigTest, NatureVariantsNameTheBadField) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"algorithm.nature_form=MODEL_CUBE"}, "algorithm.nature_form"},
      {{"algorithm.nature_form=9"}, "algorithm.nature_form"},
      {{"algorithm.reward_model_scope=7"}, "algorithm.reward_model_scope"},
      {{"algorithm.reward_model_input=3"}, "algorithm.reward_model_input"},
      {{"env.reward_uncertainty.placement=4"}, "env.reward_uncertainty.placement"},
      {{"env.scenario=simple_push", "env.reward_uncertainty.placement=BEFORE_SHARED_SUM"},
       "env.reward_uncertainty.placement"},
      {{"algorithm.nature_rho=-1"}, "algorithm.nature_rho"},
      {{"algorithm.nature_rho=nan"}, "algorithm.nature_rho"},
      {{"algorithm.lr_reward_model=-0.1"}, "algorithm.lr_reward_model"},
      // A variant given a lambda it cannot use: PENALIZED divides by the set's half-width.
      {{"env.reward_uncertainty.lambda=0", "algorithm.nature_form=PENALIZED"},
       "algorithm.nature_form"},
      // Reward-model options on a form that has no reward model.
      {{"algorithm.nature_form=SAMPLE_BOX", "algorithm.reward_model_scope=PER_TEAM"},
       "algorithm.nature_form"},
  };
  for (const auto& [overrides, field] : cases) {
    EXPECT_THAT(ParseExperimentConfig("", overrides), StatusIs(kInvalid, HasSubstr(field)))
        << overrides.back();
  }
  // PENALIZED at lambda 0 is fine with an explicit set, and for MADDPG-only runs.
  EXPECT_TRUE(ParseExperimentConfig("", {"env.reward_uncertainty.lambda=0",
                                         "algorithm.nature_form=PENALIZED",
                                         "algorithm.nature_rho=1"})
                  .ok());
  EXPECT_TRUE(ParseExperimentConfig("", {"env.reward_uncertainty.lambda=0",
                                         "algorithm.nature_form=PENALIZED",
                                         "algorithm.agents=MADDPG", "algorithm.adversaries=MADDPG"})
                  .ok());
}

TEST(ConfigTest, AnExplicitZeroRhoSurvivesTheRunDirectory) {
  absl::StatusOr<v1::ExperimentConfig> c =
      ParseExperimentConfig("", {"algorithm.nature_rho=0", "env.reward_uncertainty.lambda=2"});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_DOUBLE_EQ(NatureRho(*c), 0.0);
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(ConfigToText(*c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(back->algorithm().has_nature_rho());
  EXPECT_DOUBLE_EQ(NatureRho(*back), 0.0);
  back->mutable_algorithm()->clear_nature_rho();
  EXPECT_DOUBLE_EQ(NatureRho(*back), 4.0);  // kappa 2 x lambda 2.
}

TEST(ConfigTest, ParallelAgentsDefaultToTheMachineUnlessTheConfigSays) {
  absl::StatusOr<v1::ExperimentConfig> c = ParseExperimentConfig("", {});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_FALSE(c->learner().has_parallel_agents());  // The library's default: sequential.
  v1::ExperimentConfig two = *c, one = *c;
  EXPECT_THAT(ApplyMachineDefaults(2, &two), HasSubstr("agent-parallel on up to 2 threads"));
  EXPECT_TRUE(two.learner().parallel_agents());
  EXPECT_THAT(ApplyMachineDefaults(1, &one), HasSubstr("sequential"));
  EXPECT_TRUE(one.learner().has_parallel_agents());
  EXPECT_FALSE(one.learner().parallel_agents());
  // What the config says wins, and survives a run directory.
  absl::StatusOr<v1::ExperimentConfig> off =
      ParseExperimentConfig("", {"learner.parallel_agents=false"});
  ASSERT_TRUE(off.ok()) << off.status();
  EXPECT_THAT(ApplyMachineDefaults(16, &*off), HasSubstr("sequential"));
  EXPECT_FALSE(off->learner().parallel_agents());
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(ConfigToText(*off));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(back->learner().has_parallel_agents());
  absl::StatusOr<v1::ExperimentConfig> threads =
      ParseExperimentConfig("", {"learner.parallel_agents=true", "learner.threads=3"});
  ASSERT_TRUE(threads.ok()) << threads.status();
  EXPECT_THAT(ApplyMachineDefaults(16, &*threads), HasSubstr("up to 3 threads"));
  EXPECT_THAT(ParseExperimentConfig("", {"learner.threads=-1"}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("learner.threads")));
}

TEST(ConfigTest, EnvOptionsCarryTheNoisePlacement) {
  absl::StatusOr<v1::ExperimentConfig> c = ParseExperimentConfig(
      "", {"env.reward_uncertainty.placement=BEFORE_SHARED_SUM", "env.episode_limit=30",
           "env.reward_uncertainty.lambda=3"});
  ASSERT_TRUE(c.ok()) << c.status();
  const envs::EnvOptions o = EnvOptionsFor(*c);
  EXPECT_TRUE(o.reward_uncertainty.noise_before_shared_sum);
  EXPECT_EQ(o.episode_limit, 30);
  EXPECT_EQ(o.reward_uncertainty.lambda, 3.0);
  EXPECT_FALSE(EnvOptionsFor(DefaultExperimentConfig()).reward_uncertainty.noise_before_shared_sum);
}

TEST(ConfigTest, TextRoundTrips) {
  const v1::ExperimentConfig c = DefaultExperimentConfig();
  absl::StatusOr<v1::ExperimentConfig> again = ParseExperimentConfig(ConfigToText(c));
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->DebugString(), c.DebugString());
}

}  // namespace
}  // namespace rmarl

namespace rmarl {
namespace {

TEST(ConfigOracleTeamTest, NamesWhoseRewardsAreTrue) {
  v1::AlgorithmConfig a;
  EXPECT_FALSE(StoresTrueReward(a, false));
  EXPECT_FALSE(StoresTrueReward(a, true));
  a.set_oracle_true_reward(true);
  EXPECT_TRUE(StoresTrueReward(a, false));
  EXPECT_TRUE(StoresTrueReward(a, true));
  a.set_oracle_team(v1::ORACLE_AGENTS);
  EXPECT_TRUE(StoresTrueReward(a, false));
  EXPECT_FALSE(StoresTrueReward(a, true));
  a.set_oracle_team(v1::ORACLE_ADVERSARIES);
  EXPECT_FALSE(StoresTrueReward(a, false));
  EXPECT_TRUE(StoresTrueReward(a, true));
}

TEST(ConfigOracleTeamTest, ATeamWithoutTheOracleIsRefusedByName) {
  EXPECT_THAT(ParseExperimentConfig("", {"algorithm.oracle_team=ORACLE_AGENTS"}),
              ::rmarl::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                         ::testing::HasSubstr("algorithm.oracle_team: ORACLE_AGENTS "
                                                              "needs algorithm.oracle_true_reward")));
  EXPECT_TRUE(ParseExperimentConfig(
                  "", {"algorithm.oracle_team=ORACLE_AGENTS", "algorithm.oracle_true_reward=true"})
                  .ok());
}

}  // namespace
}  // namespace rmarl
