// MADDPG against a hand computation in plain double arithmetic on a tiny case (2 agents,
// batch 4, fixed weights, fixed Gumbel noise), plus the building blocks and checkpoints.
#include "learner/multi_agent_ddpg.h"

#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <utility>
#include <vector>

#include "models/gumbel.h"
#include "models/networks.h"
#include "models/weights.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "rmarl/v1/config.pb.h"
#include "tests/learner/hand_nets.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::learner {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

TEST(MaddpgTest, LossesMatchAHandComputationOnATinyCase) {
  auto algo = *MultiAgentDdpg::Create(TinyOptions());
  for (int i = 0; i < 2; ++i) {
    FillWeights(algo->actor(i), 0.1 + i);
    FillWeights(algo->critic(i), 1.3 + i);
    FillWeights(algo->target_actor(i), 2.9 + i);
    FillWeights(algo->target_critic(i), 4.1 + i);
  }
  const Batch b = TinyBatch();
  const Net actor0(algo->actor(0)), critic0(algo->critic(0)), critic1(algo->critic(1));
  const Net t_actor0_before(algo->target_actor(0)), t_actor1(algo->target_actor(1));
  const Net t_critic0(algo->target_critic(0)), t_critic1(algo->target_critic(1));
  const std::vector<double> t_actor0_params =
      ToDoubles(torch::cat({algo->target_actor(0)->parameters()[0].view({-1})}));

  const UpdateStats stats = algo->Update({b});

  // Agent 0's critic: y = r + gamma (1 - d) Q'(x', softmax(mu'_0(o'_0)), softmax(mu'_1(o'_1))).
  const auto d = ToDoubles(b.done);
  auto critic_loss = [&](int i, const Net& critic, const Net& ta0, const Net& ta1, const Net& tc) {
    const auto r = ToDoubles(b.agents[i].reward);
    double loss = 0;
    for (int64_t s = 0; s < kB; ++s) {
      const auto no0 = Row(b.agents[0].next_obs, s), no1 = Row(b.agents[1].next_obs, s);
      const double tq = tc(Concat({no0, no1, Softmax(ta0(no0)), Softmax(ta1(no1))}))[0];
      const double y = r[s] + 0.95 * (1 - d[s]) * tq;
      const double q = critic(Concat({Row(b.agents[0].obs, s), Row(b.agents[1].obs, s),
                                      Row(b.agents[0].action, s), Row(b.agents[1].action, s)}))[0];
      loss += (q - y) * (q - y) / kB;
    }
    return loss;
  };
  EXPECT_NEAR(stats.critic_loss[0], critic_loss(0, critic0, t_actor0_before, t_actor1, t_critic0),
              1e-5);
  // Agent 1 already sees agent 0's soft-updated target actor.
  const Net t_actor0_after(algo->target_actor(0));
  EXPECT_NEAR(stats.critic_loss[1], critic_loss(1, critic1, t_actor0_after, t_actor1, t_critic1),
              1e-5);
  EXPECT_GT(std::abs(critic_loss(1, critic1, t_actor0_before, t_actor1, t_critic1) -
                     critic_loss(1, critic1, t_actor0_after, t_actor1, t_critic1)),
            1e-9);

  // Agent 0's actor: -mean Q_0(x, softmax(mu_0(o_0)), a_1) + 1e-3 mean(z^2), with the critic
  // as updated a moment before.
  const Net critic0_after(algo->critic(0));
  double actor_loss = 0, reg = 0;
  for (int64_t s = 0; s < kB; ++s) {
    const auto o0 = Row(b.agents[0].obs, s);
    const auto z = actor0(o0);
    for (double v : z) reg += v * v / (kB * kAct);
    actor_loss -= critic0_after(Concat(
                      {o0, Row(b.agents[1].obs, s), Softmax(z), Row(b.agents[1].action, s)}))[0] /
                  kB;
  }
  EXPECT_NEAR(stats.actor_loss[0], actor_loss + 1e-3 * reg, 1e-5);

  // Polyak: target <- 0.99 target + 0.01 online (after the online step).
  const auto online = ToDoubles(algo->actor(0)->parameters()[0].view({-1}));
  const auto target = ToDoubles(algo->target_actor(0)->parameters()[0].view({-1}));
  for (size_t k = 0; k < target.size(); ++k) {
    EXPECT_NEAR(target[k], 0.99 * t_actor0_params[k] + 0.01 * online[k], 1e-6) << k;
  }
  EXPECT_EQ(algo->updates(), 1);
}

// The critic and actor steps run without autograd (models/dense.h); their gradients must be
// those LibTorch's autograd takes of the same losses through its own Linear layers.
TEST(MaddpgTest, BothStepsTakeTheGradientsOfLibTorchAutograd) {
  for (bool softmax : {false, true}) {  // Gumbel-softmax actions, and deterministic softmax.
    SCOPED_TRACE(softmax ? "softmax actions" : "Gumbel-softmax actions");
    DdpgOptions o;
    o.train_with_softmax_actions = softmax;
    o.obs_dims = {3, 4};
    o.hidden = 8;
    o.grad_clip_norm = 1e9;  // No clipping: flat_grad() keeps the raw gradients.
    o.noise = [](at::IntArrayRef shape) {
      int64_t n = 1;
      for (int64_t d : shape) n *= d;
      return torch::linspace(0.02, 0.97, n).view(shape);
    };
    auto algo = *MultiAgentDdpg::Create(o);
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(12);
    Batch b = RandomBatch(gen, o.obs_dims, 16);
    b.done = (torch::rand({16}, gen) < 0.3).to(torch::kFloat32);
    const int64_t joint = 3 + 4 + 2 * 5;
    auto copy = [&](models::Mlp& from) {
      models::Mlp to(models::MlpOptions(from->options()));
      models::CopyParameters(*from, *to);
      return to;
    };
    models::Mlp critic = copy(algo->critic(0)), actor = copy(algo->actor(0));
    models::Mlp target_critic = copy(algo->target_critic(0));
    models::Mlp target_actors[2] = {copy(algo->target_actor(0)), copy(algo->target_actor(1))};

    const UpdateStats stats = algo->Update({b});

    const torch::Tensor u = o.noise({16, 5});
    auto act = [&](const torch::Tensor& z) {
      return softmax ? torch::softmax(z, -1) : models::ReferenceGumbelSoftmax(z, u);
    };
    torch::Tensor y;
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor next = torch::cat(
          {b.agents[0].next_obs, b.agents[1].next_obs,
           act(target_actors[0]->ReferenceForward(b.agents[0].next_obs)),
           act(target_actors[1]->ReferenceForward(b.agents[1].next_obs))},
          1);
      ASSERT_EQ(next.size(1), joint);
      y = b.agents[0].reward +
          0.95 * (1 - b.done) * target_critic->ReferenceForward(next).squeeze(-1);
    }
    critic->ZeroGrad();
    const torch::Tensor q = critic->ReferenceForward(torch::cat(
        {b.agents[0].obs, b.agents[1].obs, b.agents[0].action, b.agents[1].action}, 1));
    const torch::Tensor critic_loss = (q.squeeze(-1) - y).pow(2).mean();
    critic_loss.backward();
    EXPECT_NEAR(stats.critic_loss[0], critic_loss.item<double>(), 1e-4);
    EXPECT_TRUE(torch::allclose(algo->critic(0)->flat_grad(), critic->flat_grad(), 1e-4, 1e-6));

    // The actor's loss runs through the critic as its step left it.
    models::Mlp stepped = copy(algo->critic(0));
    actor->ZeroGrad();
    const torch::Tensor logits = actor->ReferenceForward(b.agents[0].obs);
    const torch::Tensor policy = act(logits);
    const torch::Tensor actor_loss =
        -stepped->ReferenceForward(
             torch::cat({b.agents[0].obs, b.agents[1].obs, policy, b.agents[1].action}, 1))
             .mean() +
        1e-3 * logits.pow(2).mean();
    actor_loss.backward();
    EXPECT_NEAR(stats.actor_loss[0], actor_loss.item<double>(), 1e-4);
    EXPECT_TRUE(torch::allclose(algo->actor(0)->flat_grad(), actor->flat_grad(), 1e-4, 1e-6));
    EXPECT_GT(actor->flat_grad().abs().sum().item<float>(), 0.0f);
  }
}

// A hook on the reference's joint action of agent i's losses (critic target, actor loss):
// given the Q network the loss runs through, the observations and the actions, the actions
// the loss sees. Identity for MADDPG.
using ReferencePerturbation = std::function<std::vector<torch::Tensor>(
    int i, models::Mlp& q, const std::vector<torch::Tensor>& obs,
    std::vector<torch::Tensor> actions)>;

std::vector<torch::Tensor> NoPerturbation(int, models::Mlp&, const std::vector<torch::Tensor>&,
                                          std::vector<torch::Tensor> actions) {
  return actions;
}

// One sequential round of two agents (obs 3 and 4, actions 8 and 5 wide) against autograd of
// its losses through LibTorch's own layers: agent 0's critic step, and both actor steps (each
// through the critic as its own step left it). `act(i, z)` is agent i's action of its logits
// z as the reference computes it; `after_update` runs right after the round; `perturb` moves
// the joint actions of the critic target (through agent 0's target critic) and of each actor
// loss (through the agent's stepped critic). With a perturbation, the actor gradients are also
// checked to differ from those of the unperturbed loss, so the check above them can tell.
void ExpectARoundOfAutogradsGradients(
    const DdpgOptions& o, const Batch& b,
    const std::function<torch::Tensor(int, const torch::Tensor&)>& act,
    const std::function<void()>& after_update,
    const ReferencePerturbation& perturb = NoPerturbation, bool perturbed = false) {
  auto algo = *MultiAgentDdpg::Create(o);
  auto copy = [&](models::Mlp& from) {
    models::Mlp to(models::MlpOptions(from->options()));
    models::CopyParameters(*from, *to);
    return to;
  };
  std::vector<models::Mlp> critic, actor, target_critic, target_actor;
  for (int i = 0; i < 2; ++i) {
    critic.push_back(copy(algo->critic(i)));
    actor.push_back(copy(algo->actor(i)));
    target_critic.push_back(copy(algo->target_critic(i)));
    target_actor.push_back(copy(algo->target_actor(i)));
  }
  // Sequential rounds: agent 1's target sees agent 0's soft-updated targets, so only agent 0's
  // critic target is recomputed from the copies.
  const UpdateStats stats = algo->Update({b});
  after_update();
  const std::vector<torch::Tensor> obs = {b.agents[0].obs, b.agents[1].obs};
  const std::vector<torch::Tensor> next_obs = {b.agents[0].next_obs, b.agents[1].next_obs};
  std::vector<torch::Tensor> next_actions;
  {
    torch::NoGradGuard no_grad;
    for (int j = 0; j < 2; ++j) {
      next_actions.push_back(act(j, target_actor[j]->ReferenceForward(next_obs[j])));
    }
  }
  next_actions = perturb(0, target_critic[0], next_obs, std::move(next_actions));
  torch::Tensor y;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor next = torch::cat(
        {next_obs[0], next_obs[1], next_actions[0].detach(), next_actions[1].detach()}, 1);
    y = b.agents[0].reward + 0.95 * target_critic[0]->ReferenceForward(next).squeeze(-1);
  }
  critic[0]->ZeroGrad();
  const torch::Tensor q = critic[0]->ReferenceForward(torch::cat(
      {b.agents[0].obs, b.agents[1].obs, b.agents[0].action, b.agents[1].action}, 1));
  const torch::Tensor critic_loss = (q.squeeze(-1) - y).pow(2).mean();
  critic_loss.backward();
  EXPECT_NEAR(stats.critic_loss[0], critic_loss.item<double>(), 1e-4);
  EXPECT_TRUE(torch::allclose(algo->critic(0)->flat_grad(), critic[0]->flat_grad(), 1e-4, 1e-6));
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE(i);
    models::Mlp stepped = copy(algo->critic(i));
    // The actor's gradient of its loss with the others' actions as `moved` makes them.
    auto actor_step = [&](const ReferencePerturbation& moved, double* loss) {
      actor[i]->ZeroGrad();
      const torch::Tensor logits = actor[i]->ReferenceForward(b.agents[i].obs);
      std::vector<torch::Tensor> actions = {b.agents[0].action, b.agents[1].action};
      actions[i] = act(i, logits);
      actions = moved(i, stepped, obs, std::move(actions));
      const torch::Tensor joint = torch::cat({obs[0], obs[1], actions[0], actions[1]}, 1);
      const torch::Tensor actor_loss =
          -stepped->ReferenceForward(joint).mean() + 1e-3 * logits.pow(2).mean();
      actor_loss.backward();
      *loss = actor_loss.item<double>();
      return actor[i]->flat_grad().clone();
    };
    double actor_loss = 0;
    const torch::Tensor grad = actor_step(perturb, &actor_loss);
    EXPECT_NEAR(stats.actor_loss[i], actor_loss, 1e-4);
    EXPECT_TRUE(torch::allclose(algo->actor(i)->flat_grad(), grad, 1e-4, 1e-6));
    EXPECT_GT(grad.abs().sum().item<float>(), 0.0f);
    if (perturbed) {
      double plain_loss = 0;
      const torch::Tensor plain = actor_step(NoPerturbation, &plain_loss);
      EXPECT_FALSE(torch::allclose(algo->actor(i)->flat_grad(), plain, 1e-4, 1e-6))
          << "the perturbation does not change agent " << i << "'s actor gradient";
      EXPECT_GT(std::abs(stats.actor_loss[i] - plain_loss), 1e-4);
    }
  }
}

models::NoiseSource Linspace(int* calls = nullptr) {
  return [calls](at::IntArrayRef shape) {
    if (calls != nullptr) ++*calls;
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return torch::linspace(0.03, 0.96, n).view(shape);
  };
}

// Agents of different widths, one with an action of two parts (movement 5 + communication 3,
// each its own Gumbel-softmax): both steps of every agent against autograd of their losses,
// the critic seeing the concatenation of all actions.
TEST(MaddpgTest, ActionsWithPartsAndUnequalWidthsTakeTheGradientsOfAutograd) {
  DdpgOptions o;
  o.obs_dims = {3, 4};
  o.action_parts = {{5, 3}, {5}};
  o.hidden = 8;
  o.grad_clip_norm = 1e9;
  o.noise = Linspace();
  {
    auto algo = *MultiAgentDdpg::Create(o);
    EXPECT_EQ(algo->actor(0)->options().out, 8);
    EXPECT_EQ(algo->critic(0)->options().in, 3 + 4 + 8 + 5);
  }
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(21);
  const Batch b = RandomBatch(gen, o.obs_dims, 16, {8, 5});
  auto act = [&](int i, const torch::Tensor& z) {
    const models::ActionParts parts = i == 0 ? models::ActionParts{5, 3} : models::ActionParts{5};
    const torch::Tensor u = o.noise(z.sizes());
    std::vector<torch::Tensor> out;
    int64_t at = 0;
    for (int64_t p : parts) {
      out.push_back(models::ReferenceGumbelSoftmax(z.narrow(1, at, p), u.narrow(1, at, p)));
      at += p;
    }
    const torch::Tensor a = torch::cat(out, 1);
    if (i == 0) {  // The policy's parts each lie on their simplex.
      EXPECT_TRUE(torch::allclose(a.narrow(1, 0, 5).sum(1), torch::ones({16}), 1e-5, 1e-6));
      EXPECT_TRUE(torch::allclose(a.narrow(1, 5, 3).sum(1), torch::ones({16}), 1e-5, 1e-6));
    }
    return a;
  };
  ExpectARoundOfAutogradsGradients(o, b, act, [] {});
}

// A continuous agent (a box of 5 + 3 values, the squash sigmoid(z), no noise) beside a
// categorical one: both steps of every agent against autograd of their losses, the actor's
// gradient going through the squash.
TEST(MaddpgTest, ContinuousActionsTakeTheGradientsOfAutogradThroughTheSquash) {
  DdpgOptions o;
  o.obs_dims = {3, 4};
  o.action_parts = {{5, 3}, {5}};
  o.continuous = {true, false};
  o.hidden = 8;
  o.grad_clip_norm = 1e9;
  int calls = 0;
  o.noise = Linspace(&calls);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(22);
  Batch b = RandomBatch(gen, o.obs_dims, 16, {8, 5});
  b.agents[0].action = torch::rand({16, 8}, gen);  // Box actions, as an actor stores them.
  auto act = [&](int i, const torch::Tensor& z) {
    return i == 0 ? torch::sigmoid(z) : models::ReferenceGumbelSoftmax(z, o.noise(z.sizes()));
  };
  // Noise is drawn for the categorical agent's actions only: its target action in both
  // agents' critic targets and its own actor loss.
  ExpectARoundOfAutogradsGradients(o, b, act, [&calls] { EXPECT_EQ(calls, 3); });
}

// M3DDPG's move of the other agents' actions by its definition (learner/multi_agent_ddpg.h,
// Li et al. 2019, one step of the inner minimization): agent j != i moves by rate[i][j] along
// its rows of the gradient of -mean Q at the joint action given, each row scaled to unit L2
// norm, and is held constant (no gradient flows through the move); agent i's action stays.
ReferencePerturbation M3ddpgByDefinition(std::vector<std::vector<double>> rate) {
  return [rate](int i, models::Mlp& q, const std::vector<torch::Tensor>& obs,
                std::vector<torch::Tensor> actions) {
    std::vector<torch::Tensor> leaves;
    for (const torch::Tensor& a : actions) leaves.push_back(a.detach().requires_grad_(true));
    std::vector<torch::Tensor> x = obs;
    x.insert(x.end(), leaves.begin(), leaves.end());
    const torch::Tensor lowered = -q->ReferenceForward(torch::cat(x, 1)).mean();
    const std::vector<torch::Tensor> g = torch::autograd::grad({lowered}, leaves);
    for (size_t j = 0; j < actions.size(); ++j) {
      if (static_cast<int>(j) == i) continue;
      const torch::Tensor norm = g[j].norm(2, {1}, /*keepdim=*/true).clamp_min(1e-6);
      actions[j] = (actions[j] + rate[i][j] * g[j] / norm).detach();
    }
    return actions;
  };
}

// M3DDPG at nonzero rates: agent 0's critic target and both agents' actor losses see the other
// agent's action moved against the Q network they run through (the target critic, the critic
// as its step left it). Both steps' gradients against autograd of those losses, the move
// computed by its definition above; opponents move at adv_eps, teammates at adv_eps_s.
TEST(M3ddpgTest, PerturbedStepsTakeTheGradientsOfAutogradOfTheirLosses) {
  for (bool opponents : {true, false}) {
    SCOPED_TRACE(opponents ? "opponents" : "teammates");
    DdpgOptions o;
    o.obs_dims = {3, 4};
    o.hidden = 8;
    o.grad_clip_norm = 1e9;
    o.noise = Linspace();
    o.rules = {Rule::kM3ddpg, Rule::kM3ddpg};
    o.adversary = {true, !opponents};
    o.m3ddpg_adv_eps = 0.3;
    o.m3ddpg_adv_eps_s = 0.2;
    const double rate = opponents ? 0.3 : 0.2;
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(23);
    const Batch b = RandomBatch(gen, o.obs_dims, 16);
    auto act = [&](int, const torch::Tensor& z) {
      return models::ReferenceGumbelSoftmax(z, o.noise(z.sizes()));
    };
    ExpectARoundOfAutogradsGradients(o, b, act, [] {}, M3ddpgByDefinition({{0, rate}, {rate, 0}}),
                                     /*perturbed=*/true);
  }
}

TEST(MaddpgTest, ContinuousAgentsRefuseTheBallNatureAndFlagsOfAnotherCount) {
  DdpgOptions o;
  o.obs_dims = {3, 4};
  o.continuous = {true};
  EXPECT_THAT(MultiAgentDdpg::Create(o).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("action-space flags")));
  o.continuous = {true, false};
  o.rules = {Rule::kRmaddpg, Rule::kMaddpg};
  o.nature_form = NatureForm::kModelBall;
  EXPECT_THAT(MultiAgentDdpg::Create(o).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("MODEL_BALL")));
  o.nature_form = NatureForm::kModelBox;
  EXPECT_TRUE(MultiAgentDdpg::Create(o).ok());
}

TEST(MaddpgTest, ActionLayoutsThatDoNotFitAreRefusedNamingTheAgent) {
  DdpgOptions o;
  o.obs_dims = {3, 4};
  o.action_parts = {{5, 3}};
  EXPECT_THAT(MultiAgentDdpg::Create(o).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("2 agents but 1 action layouts")));
  o.action_parts = {{5, 0}, {5}};
  EXPECT_THAT(MultiAgentDdpg::Create(o).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("agents[0].action_parts")));
}

TEST(MaddpgTest, NoiseOfTheWrongShapeIsAnErrorNotAnOutOfBoundsRead) {
  DdpgOptions o = TinyOptions();
  o.noise = [](at::IntArrayRef) { return torch::full({2, 5}, 0.5f); };
  auto algo = *MultiAgentDdpg::Create(o);
  try {
    algo->Update({TinyBatch()});
    ADD_FAILURE() << "no error";
  } catch (const c10::Error& e) {
    EXPECT_THAT(e.what_without_backtrace(), HasSubstr("Gumbel noise of shape [2, 5]"));
  }
}

TEST(M3ddpgTest, CriticLossMatchesAHandComputationWithPerturbedTargetActions) {
  auto algo = *MultiAgentDdpg::Create(TinyRuleOptions(Rule::kM3ddpg));
  FillAll(*algo);
  const Batch b = TinyBatch();
  const Net critic0(algo->critic(0)), t_actor0(algo->target_actor(0)),
      t_actor1(algo->target_actor(1));
  const Net t_critic0(algo->target_critic(0));
  const UpdateStats stats = algo->Update({b});
  const auto r = ToDoubles(b.agents[0].reward), d = ToDoubles(b.done);
  // y = r + gamma (1 - d) Q'(x', a'_0, a'_1 + 0.05 * unit(-grad_{a'_1} mean Q')): agent 1 is an
  // opponent of agent 0. The batch-mean gradient of one row is that row's gradient / B.
  double loss = 0;
  for (int64_t s = 0; s < kB; ++s) {
    const auto no0 = Row(b.agents[0].next_obs, s), no1 = Row(b.agents[1].next_obs, s);
    const auto a0 = Softmax(t_actor0(no0));
    auto a1 = Softmax(t_actor1(no1));
    const auto g = t_critic0.Gradient(Concat({no0, no1, a0, a1}));
    double norm2 = 0;
    for (int k = 0; k < kAct; ++k)
      norm2 += (g[2 * kObs + kAct + k] / kB) * (g[2 * kObs + kAct + k] / kB);
    const double norm = std::sqrt(std::max(norm2, 1e-12));
    for (int k = 0; k < kAct; ++k) a1[k] += 0.05 * (-(g[2 * kObs + kAct + k] / kB)) / norm;
    const double y = r[s] + 0.95 * (1 - d[s]) * t_critic0(Concat({no0, no1, a0, a1}))[0];
    const double q = critic0(Concat({Row(b.agents[0].obs, s), Row(b.agents[1].obs, s),
                                     Row(b.agents[0].action, s), Row(b.agents[1].action, s)}))[0];
    loss += (q - y) * (q - y) / kB;
  }
  EXPECT_NEAR(stats.critic_loss[0], loss, 1e-5);
}

TEST(RmaddpgTest, CriticLossMatchesAHandComputationWithTheTargetNaturesReward) {
  auto algo = *MultiAgentDdpg::Create(TinyRuleOptions(Rule::kRmaddpg));
  FillAll(*algo);
  FillWeights(algo->reward_model(0), 6.1);
  FillWeights(algo->nature(0), 7.3);
  // The critic target reads the target pair, which a fresh run initializes independently of
  // the online one: fill it with weights of its own, so that reading the online pair instead
  // would change the loss.
  FillWeights(algo->target_reward_model(0), 8.2);
  FillWeights(algo->target_nature(0), 9.4);
  const Batch b = TinyBatch();
  // model_box (NatureForm): r_nat = Rhat'(x, a) + rho * tanh(M'(x, a)), rho = 1.5, by hand.
  const Net t_model(algo->target_reward_model(0)), t_nature(algo->target_nature(0));
  const Net model(algo->reward_model(0)), nature(algo->nature(0));
  std::vector<double> r_nat, r_online;
  for (int64_t s = 0; s < kB; ++s) {
    const auto x = JointInput(b, s);
    r_nat.push_back(t_model(x)[0] + 1.5 * std::tanh(t_nature(x)[0]));
    r_online.push_back(model(x)[0] + 1.5 * std::tanh(nature(x)[0]));
  }
  const double loss = HandCriticLoss(*algo, b, r_nat);
  ASSERT_GT(std::abs(HandCriticLoss(*algo, b, r_online) - loss), 1e-3);
  EXPECT_NEAR(algo->Update({b}).critic_loss[0], loss, 1e-5);
}

TEST(RmaddpgTest, TargetNatureRewardIsRewardModelPlusRhoTanh) {
  auto algo = *MultiAgentDdpg::Create(TinyRuleOptions(Rule::kRmaddpg));
  const Batch b = TinyBatch();
  // Online and target pairs: evaluate the online one by hand (the target is built alike).
  const Net model(algo->reward_model(0)), nature(algo->nature(0));
  const auto r_nat = ToDoubles(algo->NatureReward(0, b, /*target=*/false));
  for (int64_t s = 0; s < kB; ++s) {
    const auto x = Concat({Row(b.agents[0].obs, s), Row(b.agents[1].obs, s),
                           Row(b.agents[0].action, s), Row(b.agents[1].action, s)});
    EXPECT_NEAR(r_nat[s], model(x)[0] + 1.5 * std::tanh(nature(x)[0]), 1e-5);
  }
}

std::vector<torch::Tensor> AllParams(MultiAgentDdpg& m) {
  std::vector<torch::Tensor> out;
  for (int i = 0; i < m.num_agents(); ++i) {
    for (models::Mlp* net : {&m.actor(i), &m.critic(i), &m.target_actor(i), &m.target_critic(i)}) {
      for (auto& p : (*net)->parameters()) out.push_back(p.detach().clone());
    }
  }
  return out;
}

DdpgOptions SpreadOptions(uint64_t seed) {
  DdpgOptions o;
  o.obs_dims = {18, 18, 18};
  o.seed = seed;
  return o;
}

TEST(MaddpgTest, SameSeedGivesIdenticalWeightsAfterUpdates) {
  auto a = *MultiAgentDdpg::Create(SpreadOptions(7)), b = *MultiAgentDdpg::Create(SpreadOptions(7));
  auto c = *MultiAgentDdpg::Create(SpreadOptions(8));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  for (int u = 0; u < 3; ++u) {
    const Batch batch = RandomBatch(gen, {18, 18, 18}, 64);
    a->Update({batch});
    b->Update({batch});
    c->Update({batch});
  }
  EXPECT_TRUE(Same(AllParams(*a), AllParams(*b)));
  EXPECT_FALSE(Same(AllParams(*a), AllParams(*c)));
}

TEST(MaddpgTest, ResumingFromACheckpointContinuesBitForBit) {
  const std::string path = ::testing::TempDir() + "rmarl_maddpg.ckpt";
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(2);
  std::vector<Batch> batches;
  for (int u = 0; u < 4; ++u) batches.push_back(RandomBatch(gen, {18, 18, 18}, 32));
  auto straight = *MultiAgentDdpg::Create(SpreadOptions(5));
  for (int u = 0; u < 2; ++u) straight->Update({batches[u]});
  ASSERT_TRUE(straight->Save(path).ok());
  for (int u = 2; u < 4; ++u) straight->Update({batches[u]});

  auto resumed =
      *MultiAgentDdpg::Create(SpreadOptions(99));  // Other seed: everything comes from the file.
  ASSERT_TRUE(resumed->Load(path).ok());
  EXPECT_EQ(resumed->updates(), 2);
  for (int u = 2; u < 4; ++u) resumed->Update({batches[u]});
  EXPECT_TRUE(Same(AllParams(*straight), AllParams(*resumed)));
}

TEST(MaddpgTest, CheckpointOfAnotherShapeIsRejectedAndStateIsKept) {
  const std::string path = ::testing::TempDir() + "rmarl_maddpg_tag.ckpt";
  DdpgOptions tag;
  tag.obs_dims = {16, 16, 16, 14};
  ASSERT_TRUE((*MultiAgentDdpg::Create(tag))->Save(path).ok());
  auto spread = *MultiAgentDdpg::Create(SpreadOptions(1));
  const auto before = AllParams(*spread);
  EXPECT_THAT(spread->Load(path),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("4 agents")));
  DdpgOptions three_tag;
  three_tag.obs_dims = {16, 16, 16};
  const std::string path3 = ::testing::TempDir() + "rmarl_maddpg_tag3.ckpt";
  ASSERT_TRUE((*MultiAgentDdpg::Create(three_tag))->Save(path3).ok());
  EXPECT_THAT(
      spread->Load(path3),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("agent0.actor.fc1.weight has shape [64, 16], this run needs [64, 18]")));
  EXPECT_THAT(spread->Load("/nonexistent/ckpt"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_TRUE(Same(AllParams(*spread), before));
}

TEST(MaddpgTest, OptionsNameTheBadField) {
  DdpgOptions o = SpreadOptions(1);
  o.lr_actor = -1;
  EXPECT_THAT(MultiAgentDdpg::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.lr_actor")));
  o = SpreadOptions(1);
  o.obs_dims.clear();
  EXPECT_THAT(MultiAgentDdpg::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("agents")));
}

}  // namespace
}  // namespace rmarl::learner

namespace rmarl::learner {
namespace {

std::vector<torch::Tensor> ActorsAndCritics(MultiAgentDdpg& m) {
  std::vector<torch::Tensor> out;
  for (int i = 0; i < m.num_agents(); ++i) {
    for (models::Mlp* net : {&m.actor(i), &m.critic(i), &m.target_actor(i), &m.target_critic(i)}) {
      for (auto& p : (*net)->parameters()) out.push_back(p.detach().clone());
    }
  }
  return out;
}

bool Equal(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    if (!torch::equal(a[k], b[k])) return false;
  }
  return true;
}

std::vector<torch::Tensor> RunUpdates(DdpgOptions o, int rounds) {
  auto algo = *MultiAgentDdpg::Create(o);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(4);
  for (int u = 0; u < rounds; ++u) {
    std::vector<Batch> batches;
    for (int i = 0; i < algo->num_agents(); ++i)
      batches.push_back(RandomBatch(gen, o.obs_dims, 64));
    algo->Update(batches);
  }
  return ActorsAndCritics(*algo);
}

TEST(M3ddpgTest, ZeroRatesEqualMaddpgBitForBitInBothModes) {
  const auto maddpg = RunUpdates(TagOptions(Rule::kMaddpg), 3);
  for (bool quirks : {false, true}) {
    DdpgOptions o = TagOptions(Rule::kM3ddpg);
    o.m3ddpg_adv_eps = o.m3ddpg_adv_eps_s = 0.0;
    o.m3ddpg_reference_quirks = quirks;
    EXPECT_TRUE(Equal(RunUpdates(o, 3), maddpg)) << "quirks " << quirks;
  }
  DdpgOptions nonzero = TagOptions(Rule::kM3ddpg);
  nonzero.m3ddpg_adv_eps = 0.1;
  EXPECT_FALSE(Equal(RunUpdates(nonzero, 3), maddpg));
}

TEST(M3ddpgTest, PerturbationRowsHaveNormAlphaAndLowerQ) {
  for (bool quirks : {false, true}) {
    DdpgOptions o = TagOptions(Rule::kM3ddpg);
    o.m3ddpg_adv_eps = 1e-2;
    o.m3ddpg_adv_eps_s = 1e-3;
    o.m3ddpg_reference_quirks = quirks;
    auto algo = *MultiAgentDdpg::Create(o);
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(5);
    const Batch b = RandomBatch(gen, o.obs_dims, 32);
    std::vector<torch::Tensor> obs, actions;
    for (const AgentBatch& a : b.agents) {
      obs.push_back(a.obs);
      actions.push_back(a.action);
    }
    const int i = 0;  // A predator: teammates 1, 2 and the prey 3, an opponent.
    const auto moved =
        algo->Perturb(i, algo->target_critic(i), obs, actions, /*critic_target=*/true);
    EXPECT_TRUE(torch::equal(moved[i], actions[i]));
    for (int j = 1; j < 4; ++j) {
      const double expected = quirks || j == 3 ? 1e-2 : 1e-3;
      const torch::Tensor norms = (moved[j] - actions[j]).norm(2, 1);
      EXPECT_LT((norms - expected).abs().max().item<double>(), 1e-6) << "agent " << j;
    }
    auto q = [&](const std::vector<torch::Tensor>& a) {
      std::vector<torch::Tensor> x = obs;
      x.insert(x.end(), a.begin(), a.end());
      return algo->target_critic(i)->forward(torch::cat(x, 1)).mean().item<double>();
    };
    EXPECT_LT(q(moved), q(actions));
  }
}

TEST(RmaddpgTest, ZeroLambdaSampleBoxEqualsMaddpgBitForBit) {
  const auto maddpg = RunUpdates(TagOptions(Rule::kMaddpg), 3);
  DdpgOptions o = TagOptions(Rule::kRmaddpg);
  o.nature_form = NatureForm::kSampleBox;
  o.nature_rho = 0.0;
  EXPECT_TRUE(Equal(RunUpdates(o, 3), maddpg));
  o.nature_rho = 2.0;
  EXPECT_FALSE(Equal(RunUpdates(o, 3), maddpg));
}

TEST(RmaddpgTest, NatureRewardsStayInTheirUncertaintySets) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(6);
  for (NatureForm form : {NatureForm::kModelBox, NatureForm::kSampleBox}) {
    DdpgOptions o = TagOptions(Rule::kRmaddpg);
    o.nature_form = form;
    o.nature_rho = 4.0;  // kappa 2 x lambda 2.
    auto algo = *MultiAgentDdpg::Create(o);
    for (int u = 0; u < 20; ++u) {
      const Batch b = RandomBatch(gen, o.obs_dims, 128);
      algo->Update({b});
      std::vector<torch::Tensor> x;
      for (const AgentBatch& a : b.agents) x.push_back(a.obs);
      for (const AgentBatch& a : b.agents) x.push_back(a.action);
      for (int i = 0; i < 4; ++i) {
        // model_box: within rho of the reward model; sample_box: within rho of r~.
        torch::NoGradGuard no_grad;
        const torch::Tensor center =
            form == NatureForm::kModelBox
                ? algo->reward_model(i)->forward(torch::cat(x, 1)).squeeze(-1)
                : b.agents[i].reward;
        const torch::Tensor r = algo->NatureReward(i, b, /*target=*/false);
        EXPECT_LE((r - center).abs().max().item<double>(), 4.0 + 1e-6);
        EXPECT_GT((r - center).abs().max().item<double>(), 0.0);
      }
    }
  }
}

TEST(RmaddpgTest, TheAdversarialHeadLowersItsRewardUnderItsUpdate) {
  DdpgOptions o = TagOptions(Rule::kRmaddpg);
  o.nature_rho = 2.0;
  auto algo = *MultiAgentDdpg::Create(o);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(7);
  const Batch b = RandomBatch(gen, o.obs_dims, 256);
  auto mean_nature = [&](int i) {
    std::vector<torch::Tensor> x;
    for (const AgentBatch& a : b.agents) x.push_back(a.obs);
    for (const AgentBatch& a : b.agents) x.push_back(a.action);
    torch::NoGradGuard no_grad;
    return torch::tanh(algo->nature(i)->forward(torch::cat(x, 1))).mean().item<double>();
  };
  std::vector<double> before;
  for (int i = 0; i < 4; ++i) before.push_back(mean_nature(i));
  for (int u = 0; u < 5; ++u) algo->Update({b});
  for (int i = 0; i < 4; ++i) EXPECT_LT(mean_nature(i), before[i]) << "agent " << i;
}

TEST(RmaddpgTest, ResumeIsBitForBitWithNaturesToo) {
  const std::string path = ::testing::TempDir() + "rmarl_rmaddpg.ckpt";
  DdpgOptions o = TagOptions(Rule::kRmaddpg);
  o.nature_rho = 2.0;
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(8);
  std::vector<Batch> batches;
  for (int u = 0; u < 4; ++u) batches.push_back(RandomBatch(gen, o.obs_dims, 32));
  auto straight = *MultiAgentDdpg::Create(o);
  for (int u = 0; u < 2; ++u) straight->Update({batches[u]});
  ASSERT_TRUE(straight->Save(path).ok());
  for (int u = 2; u < 4; ++u) straight->Update({batches[u]});
  DdpgOptions other = o;
  other.seed = 1234;
  auto resumed = *MultiAgentDdpg::Create(other);
  ASSERT_TRUE(resumed->Load(path).ok());
  for (int u = 2; u < 4; ++u) resumed->Update({batches[u]});
  EXPECT_TRUE(Equal(ActorsAndCritics(*straight), ActorsAndCritics(*resumed)));
  for (int i = 0; i < 4; ++i) {
    for (auto [a, b] : {std::pair{straight->nature(i), resumed->nature(i)},
                        std::pair{straight->reward_model(i), resumed->reward_model(i)}}) {
      for (size_t k = 0; k < a->parameters().size(); ++k) {
        EXPECT_TRUE(torch::equal(a->parameters()[k], b->parameters()[k]));
      }
    }
  }
  // An R-MADDPG run refuses a MADDPG checkpoint: its nature tensors are missing.
  const std::string maddpg_path = ::testing::TempDir() + "rmarl_maddpg_for_rmaddpg.ckpt";
  ASSERT_TRUE((*MultiAgentDdpg::Create(TagOptions(Rule::kMaddpg)))->Save(maddpg_path).ok());
  EXPECT_THAT(resumed->Load(maddpg_path), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(RmaddpgTest, ConfigMapsTeamsToRulesAndValidatesTheNature) {
  v1::ExperimentConfig c;
  c.set_seed(3);
  c.mutable_env()->mutable_reward_uncertainty()->set_lambda(1.5);
  c.mutable_env()->mutable_reward_uncertainty()->set_kappa(2.0);
  c.mutable_algorithm()->set_agents(v1::RMADDPG);
  c.mutable_algorithm()->set_adversaries(v1::M3DDPG);
  c.mutable_algorithm()->set_lr_actor(1e-2);
  c.mutable_algorithm()->set_lr_critic(1e-2);
  c.mutable_algorithm()->set_lr_nature(1e-2);
  c.mutable_algorithm()->set_gamma(0.95);
  c.mutable_algorithm()->set_tau(0.01);
  c.mutable_algorithm()->set_hidden_units(64);
  c.mutable_algorithm()->set_grad_clip_norm(0.5);
  const DdpgOptions o = DdpgOptions::FromConfig(c, {16, 16, 16, 14}, {true, true, true, false});
  EXPECT_EQ(o.rules,
            (std::vector<Rule>{Rule::kM3ddpg, Rule::kM3ddpg, Rule::kM3ddpg, Rule::kRmaddpg}));
  EXPECT_DOUBLE_EQ(o.nature_rho, 3.0);
  EXPECT_TRUE(o.Validate().ok()) << o.Validate();
  DdpgOptions penalized = o;
  penalized.nature_form = NatureForm::kPenalized;
  penalized.nature_rho = 0.0;
  EXPECT_THAT(penalized.Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("nature_form")));
  DdpgOptions bad_lr = o;
  bad_lr.lr_nature = -1;
  EXPECT_THAT(bad_lr.Validate(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.lr_nature")));
}

}  // namespace
}  // namespace rmarl::learner
