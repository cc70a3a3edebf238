// CONTINUOUS actions (PettingZoo MPE's continuous_actions): the same decoding as the discrete
// path's soft vectors, bit for bit, and every value held to the Box(0, 1).
#include <cmath>
#include <random>
#include <vector>

#include "envs/env.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::envs {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::AllOf;
using ::testing::HasSubstr;

// Every registered game, two envs from one seed, one of each action space, stepped with the
// same float vectors (soft one-hot ones and arbitrary points of the box): the decoded forces
// and messages, and so the whole episode, are the same bit for bit; the force is MPE's
// ((a1 - a2), (a3 - a4)) * accel of the movement part, the difference taken in float.
TEST(ContinuousActionsTest, TheSameVectorGivesTheSameForceAndEpisodeBitForBit) {
  for (const std::string& name : RegisteredScenarios()) {
    SCOPED_TRACE(name);
    EnvOptions discrete_options, continuous_options;
    continuous_options.continuous_actions = true;
    auto discrete = *Env::Create(name, discrete_options);
    auto continuous = *Env::Create(name, continuous_options);
    discrete->Reset(7);
    continuous->Reset(7);
    const ScenarioInfo& info = discrete->info();
    std::mt19937 gen(11);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int step = 0; step < 25; ++step) {
      std::vector<float> joint;
      for (const AgentInfo& a : info.agents) {
        for (int k = 0; k < a.action_dim; ++k) {
          // Even steps: a one-hot vector per agent (a discrete choice); odd: any box point.
          joint.push_back(step % 2 == 0 ? (k == step % a.action_dim ? 1.0f : 0.0f) : unit(gen));
        }
      }
      ASSERT_TRUE(discrete->Step(absl::MakeConstSpan(joint)).ok());
      ASSERT_TRUE(continuous->Step(absl::MakeConstSpan(joint)).ok());
      size_t at = 0;
      for (int i = 0; i < info.num_agents(); ++i) {
        const AgentInfo& a = info.agents[i];
        const Vec2 u = continuous->world().action_u[i];
        EXPECT_EQ(u.x(), discrete->world().action_u[i].x());
        EXPECT_EQ(u.y(), discrete->world().action_u[i].y());
        for (const ActionPart& p : a.action_parts) {
          const float* v = joint.data() + at + p.offset;
          if (p.kind == ActionPart::Kind::kMove) {
            const double accel = continuous->world().spec[i].sensitivity;
            EXPECT_EQ(u.x(), static_cast<double>(v[1] - v[2]) * accel);
            EXPECT_EQ(u.y(), static_cast<double>(v[3] - v[4]) * accel);
          } else {
            for (int c = 0; c < p.dim; ++c) {
              EXPECT_EQ(continuous->world().action_c(i)[c], static_cast<double>(v[c]));
            }
          }
        }
        at += a.action_dim;
      }
      for (int i = 0; i < info.num_agents(); ++i) {
        std::vector<double> od(info.agents[i].obs_dim), oc(info.agents[i].obs_dim);
        discrete->Observe(i, od.data());
        continuous->Observe(i, oc.data());
        EXPECT_EQ(od, oc);
      }
    }
    EXPECT_EQ(discrete->episode().true_return, continuous->episode().true_return);
    EXPECT_EQ(discrete->episode().noisy_return, continuous->episode().noisy_return);
  }
}

TEST(ContinuousActionsTest, ValuesOutsideTheBoxNameAgentAndIndexAndNothingSteps) {
  EnvOptions options;
  options.continuous_actions = true;
  auto env = *Env::Create("simple_speaker_listener", options);  // Widths 3 (speaker) and 5.
  env->Reset(1);
  std::vector<float> joint(env->info().joint_action_dim(), 0.5f);
  for (float bad : {1.5f, -0.25f}) {
    joint[3 + 2] = bad;
    EXPECT_THAT(env->Step(absl::MakeConstSpan(joint)),
                StatusIs(absl::StatusCode::kInvalidArgument,
                         AllOf(HasSubstr("agent 1 index 2"), HasSubstr("outside the action box"))));
    EXPECT_EQ(env->episode().steps, 0);
  }
  joint[3 + 2] = 1.0f;  // The walls are inside.
  joint[0] = 0.0f;
  EXPECT_TRUE(env->Step(absl::MakeConstSpan(joint)).ok());
  EXPECT_EQ(env->episode().steps, 1);
  // The discrete path takes any finite value (soft vectors are not held to the simplex).
  auto discrete = *Env::Create("simple_speaker_listener");
  discrete->Reset(1);
  joint[3 + 2] = 1.5f;
  EXPECT_TRUE(discrete->Step(absl::MakeConstSpan(joint)).ok());
}

}  // namespace
}  // namespace rmarl::envs
