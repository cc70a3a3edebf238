#include "codec/policy_export.h"

#include <openssl/evp.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "config/config.h"
#include "config/policy_header.h"
#include "envs/scenario.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace rmarl {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

void AddTensor(v1::PolicyExport* e, const std::string& name, std::vector<int64_t> shape,
               std::mt19937* rng) {
  v1::NamedTensor* t = e->add_tensors();
  t->set_name(name);
  int64_t n = 1;
  for (int64_t d : shape) {
    t->add_shape(d);
    n *= d;
  }
  std::uniform_real_distribution<float> u(-1, 1);
  std::string data(static_cast<size_t>(n) * 4, '\0');
  for (int64_t k = 0; k < n; ++k) {
    const float v = u(*rng);
    std::memcpy(&data[static_cast<size_t>(k) * 4], &v, 4);
  }
  t->set_data(data);
}

// Two agents (obs 4 and 3, actions 5 and 5+2), hidden 6: built by hand, not by the code under
// test, so the shapes below are the format's definition.
v1::PolicyExport Example() {
  std::mt19937 rng(7);
  v1::PolicyExport e;
  e.set_format_version(1);
  e.set_scenario("simple_push");
  e.set_hidden_units(6);
  e.set_updates(42);
  e.set_env_steps(4200);
  e.set_source("test");
  const int obs[2] = {4, 3};
  const std::vector<int> parts[2] = {{5}, {5, 2}};
  for (int i = 0; i < 2; ++i) {
    v1::PolicyAgent* a = e.add_agents();
    a->set_name("agent_" + std::to_string(i));
    a->set_obs_dim(obs[i]);
    int dim = 0;
    for (int p : parts[i]) {
      a->add_action_parts(p);
      dim += p;
    }
    a->set_action_dim(dim);
    const std::string p = "agent" + std::to_string(i) + ".policy.";
    AddTensor(&e, p + "fc1.weight", {6, obs[i]}, &rng);
    AddTensor(&e, p + "fc1.bias", {6}, &rng);
    AddTensor(&e, p + "fc2.weight", {6, 6}, &rng);
    AddTensor(&e, p + "fc2.bias", {6}, &rng);
    AddTensor(&e, p + "out.weight", {dim, 6}, &rng);
    AddTensor(&e, p + "out.bias", {dim}, &rng);
  }
  return e;
}

uint64_t Le(const std::string& b, size_t at, int n) {
  uint64_t v = 0;
  for (int k = 0; k < n; ++k) v |= uint64_t{static_cast<unsigned char>(b[at + k])} << (8 * k);
  return v;
}

TEST(PolicyExportTest, TheFrameIsTheDocumentedLayout) {
  const std::string bytes = *FramePolicyExport(Example());
  ASSERT_GT(bytes.size(), 52u);
  EXPECT_EQ(bytes.substr(0, 8), "RMARLPOL");
  EXPECT_EQ(Le(bytes, 8, 4), 1u);
  EXPECT_EQ(Le(bytes, 12, 8), bytes.size() - 52);
  unsigned char md[32];
  unsigned int len = 0;
  ASSERT_EQ(EVP_Digest(bytes.data() + 52, bytes.size() - 52, md, &len, EVP_sha256(), nullptr), 1);
  EXPECT_EQ(bytes.substr(20, 32), std::string(reinterpret_cast<char*>(md), 32));
  v1::PolicyExport payload;
  ASSERT_TRUE(payload.ParseFromString(bytes.substr(52)));
  EXPECT_EQ(payload.SerializeAsString(), Example().SerializeAsString());
}

TEST(PolicyExportTest, RoundTripsThroughAFile) {
  const std::string path = ::testing::TempDir() + "rmarl_policy_export_test.rmpol";
  ASSERT_TRUE(WritePolicyExport(path, Example()).ok());
  absl::StatusOr<v1::PolicyExport> back = ReadPolicyExport(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->SerializeAsString(), Example().SerializeAsString());
  EXPECT_THAT(ReadPolicyExport(path + ".missing"), StatusIs(absl::StatusCode::kNotFound));
}

TEST(PolicyExportTest, DamagedFilesAreRefusedByName) {
  const std::string good = *FramePolicyExport(Example());
  struct Case {
    std::string what, bytes, message;
  };
  std::string flipped = good;
  flipped[good.size() - 3] ^= 0x10;
  std::string magic = good;
  magic[0] = 'X';
  std::string version = good;
  version[8] = 2;
  std::string digest = good;
  digest[25] ^= 1;
  const std::vector<Case> cases = {
      {"a payload byte flipped", flipped, "the file is corrupt"},
      {"truncated", good.substr(0, good.size() - 1), "truncated or appended"},
      {"appended to", good + "x", "truncated or appended"},
      {"shorter than the header", good.substr(0, 30), "shorter than a policy export"},
      {"another magic", magic, "not a policy export"},
      {"another version", version, "format version 2"},
      {"the digest changed", digest, "the file is corrupt"},
      {"empty", "", "0 bytes"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<v1::PolicyExport> e = ParsePolicyExport(c.bytes, "run/policy.rmpol");
    EXPECT_THAT(e, StatusIs(absl::StatusCode::kDataLoss, HasSubstr(c.message))) << c.what;
    EXPECT_THAT(e.status().message(), HasSubstr("run/policy.rmpol")) << c.what;
  }
}

TEST(PolicyExportTest, AMalformedMessageIsRefusedNamingTheField) {
  struct Case {
    std::string what;
    std::function<void(v1::PolicyExport*)> edit;
    std::string message;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Case> cases = {
      {"no scenario", [](v1::PolicyExport* e) { e->clear_scenario(); }, "scenario is empty"},
      {"hidden 0", [](v1::PolicyExport* e) { e->set_hidden_units(0); }, "hidden_units is 0"},
      {"no agents", [](v1::PolicyExport* e) { e->clear_agents(); }, "agents: 0"},
      {"obs 0", [](v1::PolicyExport* e) { e->mutable_agents(1)->set_obs_dim(0); },
       "agents[1].obs_dim is 0"},
      {"parts", [](v1::PolicyExport* e) { e->mutable_agents(1)->set_action_parts(1, 3); },
       "agents[1].action_parts add up to 8, action_dim is 7"},
      {"a missing tensor", [](v1::PolicyExport* e) { e->mutable_tensors()->RemoveLast(); },
       "agent1.policy.out.bias is missing"},
      {"a tensor twice",
       [](v1::PolicyExport* e) { *e->add_tensors() = e->tensors(0); },
       "agent0.policy.fc1.weight appears twice"},
      {"an extra tensor",
       [](v1::PolicyExport* e) {
         v1::NamedTensor* t = e->add_tensors();
         *t = e->tensors(1);
         t->set_name("agent0.critic.fc1.bias");
       },
       "13 tensors, the 2 agents' actors have 12"},
      {"a reshaped tensor",
       [](v1::PolicyExport* e) { e->mutable_tensors(0)->set_shape(1, 5); },
       "agent0.policy.fc1.weight has shape [6, 5], expected [6, 4]"},
      {"a NaN",
       [nan](v1::PolicyExport* e) {
         std::memcpy(&(*e->mutable_tensors(3)->mutable_data())[4], &nan, 4);
       },
       "agent0.policy.fc2.bias value 1 is nan"},
  };
  for (const Case& c : cases) {
    v1::PolicyExport e = Example();
    c.edit(&e);
    EXPECT_THAT(FramePolicyExport(e),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.what;
    // The same message framed by hand (a writer that skipped validation) is refused on read.
    std::string payload = e.SerializeAsString();
    std::string bytes = *FramePolicyExport(Example());
    unsigned char md[32];
    unsigned int len = 0;
    ASSERT_EQ(EVP_Digest(payload.data(), payload.size(), md, &len, EVP_sha256(), nullptr), 1);
    bytes = bytes.substr(0, 12);
    for (int k = 0; k < 8; ++k) bytes.push_back(static_cast<char>((payload.size() >> (8 * k)) & 0xff));
    bytes += std::string(reinterpret_cast<char*>(md), 32) + payload;
    EXPECT_THAT(ParsePolicyExport(bytes, "p.rmpol"),
                StatusIs(absl::StatusCode::kDataLoss, HasSubstr(c.message)))
        << c.what;
  }
}

TEST(PolicyHeaderTest, FollowsTheGameAndRefusesAnotherRunsExport) {
  absl::StatusOr<v1::ExperimentConfig> config =
      ParseExperimentConfig("", {"env.scenario=simple_push", "algorithm.hidden_units=32"});
  ASSERT_TRUE(config.ok()) << config.status();
  absl::StatusOr<envs::ScenarioInfo> info = GameInfoFor(config->env());
  ASSERT_TRUE(info.ok());
  const v1::PolicyExport h = PolicyHeaderFor(*config, *info);
  EXPECT_EQ(h.scenario(), "simple_push");
  EXPECT_EQ(h.hidden_units(), 32);
  ASSERT_EQ(h.agents_size(), 2);
  // simple_push: adversary_0 first (8 observations), then agent_0 (19), 5 movement actions.
  EXPECT_TRUE(h.agents(0).adversary());
  EXPECT_EQ(h.agents(0).obs_dim(), 8);
  EXPECT_FALSE(h.agents(1).adversary());
  EXPECT_EQ(h.agents(1).obs_dim(), 19);
  EXPECT_EQ(h.agents(1).action_dim(), 5);
  EXPECT_TRUE(CheckPolicyHeader(h, *config, *info, "p").ok());

  v1::ExperimentConfig wider = *config;
  wider.mutable_algorithm()->set_hidden_units(64);
  EXPECT_THAT(CheckPolicyHeader(h, wider, *info, "p"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("hidden_units is 32, the config's algorithm.hidden_units is 64")));
  absl::StatusOr<v1::ExperimentConfig> spread =
      ParseExperimentConfig("", {"env.scenario=simple_spread", "algorithm.hidden_units=32"});
  absl::StatusOr<envs::ScenarioInfo> spread_info = GameInfoFor(spread->env());
  EXPECT_THAT(CheckPolicyHeader(h, *spread, *spread_info, "p"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("scenario is simple_push, the config's game is simple_spread")));
  v1::PolicyExport swapped = h;
  swapped.mutable_agents(1)->set_obs_dim(18);
  EXPECT_THAT(CheckPolicyHeader(swapped, *config, *info, "p"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("agent 1 (agent 1) has obs_dim 18")));
}

}  // namespace
}  // namespace rmarl
