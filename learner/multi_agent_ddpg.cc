#include "learner/multi_agent_ddpg.h"

// The core: the agents' networks, and MADDPG's update with the rules' hooks (CriticTargetActions
// and ActorLossActions in rules/m3ddpg.cc; CriticTargetReward and UpdateNature in
// rules/rmaddpg.cc). Options: ddpg_options.cc; checkpoint: ddpg_checkpoint.cc.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <exception>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "learner/ddpg_internal.h"

namespace rmarl::learner {
namespace {

// Network construction draws from LibTorch's global generator; seeding it and building must
// not interleave with another thread doing the same.
absl::Mutex init_mu(absl::kConstInit);

}  // namespace

using ddpg_internal::FrozenWeights;
using ddpg_internal::Joint;

std::vector<std::pair<std::string, models::Mlp>> MultiAgentDdpg::Agent::Networks() const {
  std::vector<std::pair<std::string, models::Mlp>> out = {{"actor", actor},
                                                          {"critic", critic},
                                                          {"target_actor", target_actor},
                                                          {"target_critic", target_critic}};
  if (reward_model) {
    out.emplace_back("reward_model", reward_model);
    out.emplace_back("target_reward_model", target_reward_model);
  }
  if (nature) {
    out.emplace_back("nature", nature);
    out.emplace_back("target_nature", target_nature);
  }
  return out;
}

std::vector<MultiAgentDdpg::Agent> MultiAgentDdpg::BuildAgents(const DdpgOptions& o) {
  int64_t joint = 0;
  for (int64_t d : o.obs_dims) joint += d + o.action_dim;
  absl::MutexLock lock(&init_mu);
  torch::manual_seed(o.seed);
  std::vector<Agent> agents(o.obs_dims.size());
  auto adam = [](models::Mlp& net, double lr) {
    return std::make_unique<models::FlatAdam>(net, lr, 0.9, 0.999, 1e-8);
  };
  auto pair = [&](int64_t in, int64_t out, models::Mlp* online, models::Mlp* target,
                  bool copy) {
    *online = models::Mlp(models::MlpOptions{in, o.hidden, out, o.init});
    *target = models::Mlp(models::MlpOptions{in, o.hidden, out, o.init});
    if (copy) models::CopyParameters(**online, **target);
  };
  // MADDPG's networks for every agent first, natures after: the draws of the shared
  // initialization stream are then the same whatever the rules (the equivalence tests need it).
  for (size_t i = 0; i < agents.size(); ++i) {
    Agent& a = agents[i];
    a.rule = o.rules.empty() ? Rule::kMaddpg : o.rules[i];
    pair(o.obs_dims[i], o.action_dim, &a.actor, &a.target_actor, o.target_init_copy);
    pair(joint, 1, &a.critic, &a.target_critic, o.target_init_copy);
    a.actor_opt = adam(a.actor, o.lr_actor);
    a.critic_opt = adam(a.critic, o.lr_critic);
  }
  int64_t all_obs = 0;
  for (int64_t d : o.obs_dims) all_obs += d;
  const bool copy = o.target_init_copy || o.nature_target_init_copy;
  const bool has_model =
      o.nature_form == NatureForm::kModelBox || o.nature_form == NatureForm::kModelBall;
  for (size_t i = 0; i < agents.size(); ++i) {
    Agent& a = agents[i];
    if (a.rule != Rule::kRmaddpg) continue;
    // Reward group: the R-MADDPG agents of i's team when they share a reward, else i alone.
    const bool team = o.reward_model_per_team && o.shared_reward;
    for (size_t j = 0; j < agents.size(); ++j) {
      const bool same_team = o.adversary.empty() || o.adversary[j] == o.adversary[i];
      if (j == i || (team && same_team && agents[j].rule == Rule::kRmaddpg)) {
        a.reward_group.push_back(static_cast<int>(j));
      }
    }
    if (o.nature_form != NatureForm::kModelBall) {
      pair(joint, 1, &a.nature, &a.target_nature, copy);
      a.nature_opt = adam(a.nature, o.lr_nature);
    }
    if (!has_model) continue;
    if (a.reward_group.front() != static_cast<int>(i)) {  // A teammate's model.
      a.reward_model = agents[a.reward_group.front()].reward_model;
      a.target_reward_model = agents[a.reward_group.front()].target_reward_model;
      continue;
    }
    pair(o.reward_model_next_state ? all_obs : joint, 1, &a.reward_model, &a.target_reward_model,
         copy);
    a.reward_opt = adam(a.reward_model, o.lr_reward_model > 0 ? o.lr_reward_model : o.lr_nature);
  }
  return agents;
}

absl::StatusOr<std::unique_ptr<MultiAgentDdpg>> MultiAgentDdpg::Create(DdpgOptions options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return std::unique_ptr<MultiAgentDdpg>(new MultiAgentDdpg(std::move(options)));
}

MultiAgentDdpg::MultiAgentDdpg(DdpgOptions options)
    : options_(std::move(options)),
      agents_(BuildAgents(options_)),
      generator_(at::make_generator<at::CPUGeneratorImpl>(options_.seed ^ 0x9e3779b97f4a7c15ULL)) {
  noise_ = options_.noise ? options_.noise : models::UniformNoise(generator_);
  SetAgentNoise();
  if (options_.parallel_agents) {
    int threads = options_.threads > 0 ? options_.threads
                                       : static_cast<int>(std::thread::hardware_concurrency());
    threads = std::max(1, std::min(threads, num_agents()));
    // One intra-op thread on each agent thread: the pool's threads are the parallelism.
    pool_ = std::make_unique<AgentPool>(threads, [] { at::set_num_threads(1); });
  }
}

void MultiAgentDdpg::SetAgentNoise() {
  for (int i = 0; i < num_agents(); ++i) {
    Agent& a = agents_[i];
    // Agent 0 shares the sequential generator, so that one agent's parallel round is the
    // sequential round; the others get streams of their own from the seed.
    a.generator = i == 0 ? generator_
                         : at::make_generator<at::CPUGeneratorImpl>(
                               options_.seed ^ (0x9e3779b97f4a7c15ULL * (2 * i + 1)));
    a.noise = options_.noise ? options_.noise : models::UniformNoise(a.generator);
  }
}

torch::Tensor MultiAgentDdpg::Act(models::Mlp& net, const torch::Tensor& obs,
                                  const models::NoiseSource& noise, torch::Tensor* logits) {
  torch::Tensor z = net->forward(obs);
  if (logits != nullptr) *logits = z;
  return options_.train_with_softmax_actions ? torch::softmax(z, -1)
                                             : models::GumbelSoftmax(z, noise);
}

void MultiAgentDdpg::Clip(models::MlpImpl& net) const {
  if (options_.per_tensor_clip) {
    models::ClipGradPerTensor(net, options_.grad_clip_norm);
  } else {
    models::ClipGradGlobalNorm(net, options_.grad_clip_norm);
  }
}

torch::Tensor MultiAgentDdpg::CriticTarget(int i, const Batch& b) {
  Agent& me = agents_[i];
  const int n = num_agents();
  const models::NoiseSource& noise = pool_ ? me.noise : noise_;
  std::vector<torch::Tensor> next_obs, next_actions;
  for (int j = 0; j < n; ++j) next_obs.push_back(b.agents[j].next_obs);
  {
    torch::NoGradGuard no_grad;
    for (int j = 0; j < n; ++j) next_actions.push_back(Act(agents_[j].target_actor, next_obs[j], noise));
  }
  next_actions = CriticTargetActions(i, next_obs, std::move(next_actions));
  const torch::Tensor reward = CriticTargetReward(i, b);
  torch::NoGradGuard no_grad;
  const torch::Tensor target_q =
      me.target_critic->forward(Joint(next_obs, next_actions)).squeeze(-1);
  return reward + options_.gamma * (1.0 - b.done) * target_q;
}

void MultiAgentDdpg::StepCriticAndActor(int i, const Batch& b, const torch::Tensor& y,
                                        UpdateStats* stats) {
  Agent& me = agents_[i];
  const int n = num_agents();
  const models::NoiseSource& noise = pool_ ? me.noise : noise_;
  std::vector<torch::Tensor> obs, actions;
  for (int j = 0; j < n; ++j) {
    obs.push_back(b.agents[j].obs);
    actions.push_back(b.agents[j].action);
  }
  const torch::Tensor q = me.critic->forward(Joint(obs, actions)).squeeze(-1);
  const torch::Tensor critic_loss = (q - y).pow(2).mean();
  me.critic->ZeroGrad();
  critic_loss.backward();
  Clip(*me.critic);
  me.critic_opt->Step();

  torch::Tensor logits;
  std::vector<torch::Tensor> policy_actions = actions;
  policy_actions[i] = Act(me.actor, obs[i], noise, &logits);
  policy_actions = ActorLossActions(i, obs, std::move(policy_actions));
  torch::Tensor actor_loss;
  {
    // The actor's loss runs through the critic, whose own weight gradients are not needed.
    FrozenWeights frozen(*me.critic);
    actor_loss = -me.critic->forward(Joint(obs, policy_actions)).mean() +
                 options_.actor_reg * logits.pow(2).mean();
    me.actor->ZeroGrad();
    actor_loss.backward();
  }
  Clip(*me.actor);
  me.actor_opt->Step();
  stats->critic_loss[i] = critic_loss.item<double>();
  stats->actor_loss[i] = actor_loss.item<double>();
  stats->q_mean[i] = q.mean().item<double>();
}

void MultiAgentDdpg::SoftUpdateTargets(int i) {
  Agent& me = agents_[i];
  models::SoftUpdate(*me.actor, *me.target_actor, options_.tau);
  models::SoftUpdate(*me.critic, *me.target_critic, options_.tau);
  if (me.nature) models::SoftUpdate(*me.nature, *me.target_nature, options_.tau);
  if (me.reward_opt) models::SoftUpdate(*me.reward_model, *me.target_reward_model, options_.tau);
}

UpdateStats MultiAgentDdpg::Update(absl::Span<const Batch> batches) {
  const int n = num_agents();
  UpdateStats stats;
  stats.critic_loss.assign(n, 0.0);
  stats.actor_loss.assign(n, 0.0);
  stats.q_mean.assign(n, 0.0);
  stats.nature_loss.assign(n, 0.0);
  auto batch = [&](int i) -> const Batch& { return batches.size() == 1 ? batches[0] : batches[i]; };
  if (!pool_) {
    // openai/maddpg's order: agent i's targets move before agent i + 1 computes its own.
    for (int i = 0; i < n; ++i) {
      const torch::Tensor y = CriticTarget(i, batch(i));
      StepCriticAndActor(i, batch(i), y, &stats);
      UpdateNature(i, batch(i), &stats);
      SoftUpdateTargets(i);
    }
  } else {
    // Jacobi order, as a graph of 3n tasks: agent i's critic target (task i), then its critic
    // and actor steps (n + i, after task i), and its nature's step (2n + i), which reads
    // neither. Each task touches only its agent's own networks, optimizers, noise and stats
    // entries (its nature's and its critic's and actor's are disjoint) and reads the others'
    // targets, which no task moves; the soft updates follow the whole graph.
    std::vector<torch::Tensor> y(n);
    std::vector<int> after(3 * n, -1);
    for (int i = 0; i < n; ++i) after[n + i] = i;
    std::vector<std::exception_ptr> errors(3 * n);
    pool_->Run(3 * n, [&](int k) {
      const int i = k % n;
      try {
        if (k < n) {
          y[i] = CriticTarget(i, batch(i));
        } else if (k < 2 * n) {
          StepCriticAndActor(i, batch(i), y[i], &stats);
        } else {
          UpdateNature(i, batch(i), &stats);
        }
      } catch (...) {
        errors[k] = std::current_exception();
      }
    }, after);
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
    for (int i = 0; i < n; ++i) SoftUpdateTargets(i);
  }
  ++updates_;
  return stats;
}

void MultiAgentDdpg::ExportPolicies(models::NamedTensors* out) const {
  for (int i = 0; i < num_agents(); ++i) {
    models::ExportWeights(*agents_[i].actor, absl::StrCat("agent", i, ".policy"), out);
  }
}

}  // namespace rmarl::learner
