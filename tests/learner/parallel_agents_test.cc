// Agent-parallel rounds (DdpgOptions::parallel_agents): Jacobi order against a hand
// computation, one agent equal to the sequential round bit for bit, no dependence on the
// thread count, and bit-exact resume.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "learner/multi_agent_ddpg.h"
#include "tests/learner/hand_nets.h"

namespace rmarl::learner {
namespace {

// Every parameter of every network of every agent (natures and reward models too), cloned.
std::vector<torch::Tensor> Everything(MultiAgentDdpg& m) {
  std::vector<torch::Tensor> out;
  for (int i = 0; i < m.num_agents(); ++i) {
    for (models::Mlp* net : {&m.actor(i), &m.critic(i), &m.target_actor(i), &m.target_critic(i),
                             &m.reward_model(i), &m.target_reward_model(i), &m.nature(i),
                             &m.target_nature(i)}) {
      if (!*net) continue;
      for (auto& p : (*net)->parameters()) out.push_back(p.detach().clone());
    }
  }
  return out;
}

// Runs `rounds` updates on per-agent random batches (the service's shape: one batch per agent).
std::vector<torch::Tensor> Train(const DdpgOptions& o, int rounds, uint64_t data_seed = 3) {
  auto algo = *MultiAgentDdpg::Create(o);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(data_seed);
  for (int u = 0; u < rounds; ++u) {
    std::vector<Batch> batches;
    for (size_t i = 0; i < o.obs_dims.size(); ++i) batches.push_back(RandomBatch(gen, o.obs_dims, 32));
    algo->Update(batches);
  }
  return Everything(*algo);
}

DdpgOptions Rmaddpg(std::vector<int64_t> dims) {
  DdpgOptions o;
  o.obs_dims = std::move(dims);
  o.rules.assign(o.obs_dims.size(), Rule::kRmaddpg);
  o.adversary.assign(o.obs_dims.size(), false);
  o.nature_rho = 2.0;
  o.seed = 21;
  return o;
}

TEST(ParallelAgentsTest, OneAgentIsTheSequentialRoundBitForBit) {
  for (Rule rule : {Rule::kMaddpg, Rule::kM3ddpg, Rule::kRmaddpg}) {
    DdpgOptions o = Rmaddpg({10});
    o.rules = {rule};
    const std::vector<torch::Tensor> sequential = Train(o, 4);
    o.parallel_agents = true;
    o.threads = 2;  // More threads than agents: the pool gets one.
    EXPECT_TRUE(Same(Train(o, 4), sequential)) << "rule " << static_cast<int>(rule);
  }
}

TEST(ParallelAgentsTest, RoundsDoNotDependOnTheThreadCount) {
  DdpgOptions o = Rmaddpg({12, 10, 14});
  o.parallel_agents = true;
  o.threads = 1;
  const std::vector<torch::Tensor> one = Train(o, 3);
  for (int threads : {2, 3}) {
    o.threads = threads;
    auto algo = *MultiAgentDdpg::Create(o);
    EXPECT_EQ(algo->pool_threads(), threads);
    EXPECT_TRUE(Same(Train(o, 3), one)) << threads << " threads";
  }
  // And Jacobi rounds are not the sequential ones for more than one agent.
  o.parallel_agents = false;
  EXPECT_FALSE(Same(Train(o, 3), one));
}

TEST(ParallelAgentsTest, ResumingContinuesBitForBit) {
  const std::string path = ::testing::TempDir() + "rmarl_parallel.ckpt";
  DdpgOptions o = Rmaddpg({12, 10, 14});
  o.parallel_agents = true;
  o.threads = 2;
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(4);
  std::vector<std::vector<Batch>> rounds(4);
  for (auto& r : rounds) {
    for (int i = 0; i < 3; ++i) r.push_back(RandomBatch(gen, o.obs_dims, 32));
  }
  auto straight = *MultiAgentDdpg::Create(o);
  for (int u = 0; u < 2; ++u) straight->Update(rounds[u]);
  ASSERT_TRUE(straight->Save(path).ok());
  for (int u = 2; u < 4; ++u) straight->Update(rounds[u]);
  DdpgOptions other = o;
  other.seed = 77;  // Every generator comes from the file.
  auto resumed = *MultiAgentDdpg::Create(other);
  ASSERT_TRUE(resumed->Load(path).ok());
  for (int u = 2; u < 4; ++u) resumed->Update(rounds[u]);
  EXPECT_TRUE(Same(Everything(*straight), Everything(*resumed)));
}

// The tiny two-agent case of hand_nets.h, by hand: in a Jacobi round agent 1's critic target
// uses agent 0's target actor as it was before the round, and every target moves once, after.
TEST(ParallelAgentsTest, JacobiRoundMatchesAHandComputation) {
  DdpgOptions o = TinyOptions();  // Fixed noise u = exp(-1): samples are softmax(logits).
  o.parallel_agents = true;
  o.threads = 2;
  auto algo = *MultiAgentDdpg::Create(o);
  FillAll(*algo);
  const Batch b = TinyBatch();
  const Net critic0(algo->critic(0)), critic1(algo->critic(1));
  const Net t_actor0(algo->target_actor(0)), t_actor1(algo->target_actor(1));
  const Net t_critic0(algo->target_critic(0)), t_critic1(algo->target_critic(1));
  std::vector<std::vector<double>> before;
  for (int i = 0; i < 2; ++i) {
    for (models::Mlp* t : {&algo->target_actor(i), &algo->target_critic(i)}) {
      before.push_back(ToDoubles((*t)->parameters()[0].view({-1})));
    }
  }

  const UpdateStats stats = algo->Update({b});

  const auto d = ToDoubles(b.done);
  for (int i = 0; i < 2; ++i) {
    const Net& critic = i == 0 ? critic0 : critic1;
    const Net& t_critic = i == 0 ? t_critic0 : t_critic1;
    const auto r = ToDoubles(b.agents[i].reward);
    double loss = 0;
    for (int64_t s = 0; s < kB; ++s) {
      const auto no0 = Row(b.agents[0].next_obs, s), no1 = Row(b.agents[1].next_obs, s);
      // Both agents: the round's starting target actors.
      const double tq = t_critic(Concat({no0, no1, Softmax(t_actor0(no0)), Softmax(t_actor1(no1))}))[0];
      const double y = r[s] + 0.95 * (1 - d[s]) * tq;
      const double q = critic(JointInput(b, s))[0];
      loss += (q - y) * (q - y) / kB;
    }
    EXPECT_NEAR(stats.critic_loss[i], loss, 1e-5) << "agent " << i;
  }
  // Polyak after the round, once per target, from the starting target and the stepped online.
  int k = 0;
  for (int i = 0; i < 2; ++i) {
    for (auto [online, target] : {std::pair{&algo->actor(i), &algo->target_actor(i)},
                                  std::pair{&algo->critic(i), &algo->target_critic(i)}}) {
      const auto on = ToDoubles((*online)->parameters()[0].view({-1}));
      const auto now = ToDoubles((*target)->parameters()[0].view({-1}));
      ASSERT_EQ(now.size(), before[k].size());
      for (size_t p = 0; p < now.size(); ++p) {
        EXPECT_NEAR(now[p], 0.99 * before[k][p] + 0.01 * on[p], 1e-6) << "agent " << i << " " << p;
      }
      ++k;
    }
  }
}

}  // namespace
}  // namespace rmarl::learner
