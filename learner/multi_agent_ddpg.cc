#include "learner/multi_agent_ddpg.h"

// The core: the agents' networks, and MADDPG's update with the rules' hooks (CriticTargetActions
// and ActorLossActions in rules/m3ddpg.cc; CriticTargetReward and UpdateNature in
// rules/rmaddpg.cc). Options: ddpg_options.cc; checkpoint: ddpg_checkpoint.cc.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "learner/ddpg_internal.h"
#include "learner/quantile_huber.h"

namespace rmarl::learner {
namespace {

// Network construction draws from LibTorch's global generator; seeding it and building must
// not interleave with another thread doing the same.
absl::Mutex init_mu(absl::kConstInit);

}  // namespace


std::vector<std::pair<std::string, models::Mlp>> MultiAgentDdpg::Agent::Networks() const {
  std::vector<std::pair<std::string, models::Mlp>> out = {{"actor", actor},
                                                          {"critic", critic},
                                                          {"target_actor", target_actor},
                                                          {"target_critic", target_critic}};
  if (critic2) {
    out.emplace_back("critic2", critic2);
    out.emplace_back("target_critic2", target_critic2);
  }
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
  for (size_t i = 0; i < o.obs_dims.size(); ++i) joint += o.obs_dims[i] + o.ActionDimOf(i);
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
    pair(o.obs_dims[i], o.ActionDimOf(i), &a.actor, &a.target_actor, o.target_init_copy);
    pair(joint, o.CriticOutputs(), &a.critic, &a.target_critic, o.target_init_copy);
    a.actor_opt = adam(a.actor, o.lr_actor);
    a.critic_opt = adam(a.critic, o.lr_critic);
    a.work = std::make_shared<ddpg_internal::AgentWork>();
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
  // Last, so that every other network draws what it draws without twin critics.
  for (Agent& a : agents) {
    if (!o.twin_critics) break;
    pair(joint, o.CriticOutputs(), &a.critic2, &a.target_critic2, o.target_init_copy);
    a.critic2_opt = adam(a.critic2, o.lr_critic);
  }
  return agents;
}

absl::StatusOr<std::unique_ptr<MultiAgentDdpg>> MultiAgentDdpg::Create(DdpgOptions options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  // Resolved once: every agent's parts stated, so that PartsOf is a plain lookup.
  if (options.action_parts.empty()) {
    options.action_parts.assign(options.obs_dims.size(), models::ActionParts{options.action_dim});
  }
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

torch::Tensor MultiAgentDdpg::Act(int agent, models::Mlp& net, const torch::Tensor& obs,
                                  const models::NoiseSource& noise, models::MlpTape* tape,
                                  torch::Tensor* logits) {
  const torch::Tensor x = obs.contiguous();
  TORCH_CHECK(x.dim() == 2 && x.size(1) == net->options().in, "Act: observations of shape ",
              x.sizes(), " for a policy of input size ", net->options().in);
  const int64_t rows = x.size(0), width = net->options().out;
  torch::Tensor z = torch::empty({rows, width}, torch::kFloat32);
  models::MlpForward(*net, x.data_ptr<float>(), x.size(1), rows, z.data_ptr<float>(), tape);
  const models::ActionSpec spec = options_.SpecOf(agent);
  torch::Tensor u;
  if (!options_.train_with_softmax_actions && !spec.box()) {
    u = noise(z.sizes()).contiguous();
    TORCH_CHECK(u.sizes() == z.sizes() && u.scalar_type() == torch::kFloat32,
                "Act: Gumbel noise of shape ", u.sizes(), " for logits of shape ", z.sizes());
  }
  torch::Tensor actions = torch::empty_like(z);
  models::ActionRows(spec, z.data_ptr<float>(), u.defined() ? u.data_ptr<float>() : nullptr,
                     rows, actions.data_ptr<float>());
  if (logits != nullptr) *logits = z;
  return actions;
}

void MultiAgentDdpg::Clip(models::MlpImpl& net) const {
  if (options_.per_tensor_clip) {
    models::ClipGradPerTensor(net, options_.grad_clip_norm);
  } else {
    models::ClipGradGlobalNorm(net, options_.grad_clip_norm);
  }
}

const Batch& MultiAgentDdpg::RoundBatch(absl::Span<const Batch> batches, int i, int k) const {
  const size_t n = agents_.size();
  if (batches.size() == 1) return batches[0];
  if (batches.size() == n) return batches[i];
  return batches[static_cast<size_t>(k) * n + i];
}

std::vector<torch::Tensor> MultiAgentDdpg::CriticTargets(int i, absl::Span<const Batch> batches) {
  std::vector<torch::Tensor> y;
  for (int k = 0; k < options_.critic_steps; ++k) {
    y.push_back(CriticTarget(i, RoundBatch(batches, i, k)));
  }
  return y;
}

torch::Tensor MultiAgentDdpg::CriticTarget(int i, const Batch& b) {
  Agent& me = agents_[i];
  ddpg_internal::AgentWork& w = *me.work;
  const int n = num_agents();
  const int64_t rows = b.size();
  const models::NoiseSource& noise = pool_ ? me.noise : noise_;
  std::vector<torch::Tensor> next_obs, next_actions;
  for (int j = 0; j < n; ++j) next_obs.push_back(b.agents[j].next_obs.contiguous());
  for (int j = 0; j < n; ++j) {
    next_actions.push_back(Act(j, agents_[j].target_actor, next_obs[j], noise, &w.target));
  }
  SmoothTargetActions(i, &next_actions);
  next_actions = CriticTargetActions(i, next_obs, std::move(next_actions));
  const torch::Tensor reward = CriticTargetReward(i, b).contiguous();
  next_obs.insert(next_obs.end(), next_actions.begin(), next_actions.end());
  for (torch::Tensor& t : next_obs) t = t.contiguous();
  const int64_t width = ddpg_internal::JointInto(next_obs, rows, &w.next_joint);
  TORCH_CHECK(width == me.target_critic->options().in, "CriticTarget: a joint input of width ",
              width, " for a critic of input size ", me.target_critic->options().in);
  const int64_t outs = options_.CriticOutputs();
  w.q.resize(rows * outs);
  models::MlpForward(*me.target_critic, w.next_joint.data(), width, rows, w.q.data(), &w.target);
  if (me.target_critic2) {  // Clipped double Q: the smaller target value at the same (x', a').
    w.q2.resize(rows * outs);
    models::MlpForward(*me.target_critic2, w.next_joint.data(), width, rows, w.q2.data(),
                       &w.target);
    for (int64_t k = 0; k < rows * outs; ++k) w.q[k] = std::min(w.q[k], w.q2[k]);
  }
  const torch::Tensor done = b.done.contiguous();
  // [rows], or [rows, quantiles]: y_j = r + gamma (1 - d) theta'_j.
  torch::Tensor y = options_.critic_quantiles > 0 ? torch::empty({rows, outs}, torch::kFloat32)
                                                  : torch::empty({rows}, torch::kFloat32);
  const float* r = reward.data_ptr<float>();
  const float* d = done.data_ptr<float>();
  float* out = y.data_ptr<float>();
  const float gamma = static_cast<float>(options_.gamma);
  for (int64_t k = 0; k < rows; ++k) {
    for (int64_t j = 0; j < outs; ++j) {
      out[k * outs + j] = r[k] + gamma * (1.0f - d[k]) * w.q[k * outs + j];
    }
  }
  return y;
}

// Without autograd: forward passes on the agent's tapes and hand-written backward passes
// (models/dense.h), the gradients written straight into the networks' flat buffers.
void MultiAgentDdpg::StepCriticsAndActor(int i, absl::Span<const Batch> batches,
                                         const std::vector<torch::Tensor>& y, bool actor_round,
                                         UpdateStats* stats) {
  const int steps = options_.critic_steps;
  double loss = 0, q_mean = 0;
  for (int k = 0; k < steps; ++k) {
    double step_loss = 0, step_q = 0;
    StepCritics(i, RoundBatch(batches, i, k), y[k], &step_loss, &step_q);
    loss = k == 0 ? step_loss : loss + step_loss;
    q_mean = k == 0 ? step_q : q_mean + step_q;
  }
  stats->critic_loss[i] = steps == 1 ? loss : loss / steps;
  stats->q_mean[i] = steps == 1 ? q_mean : q_mean / steps;
  Agent& me = agents_[i];
  if (actor_round) {
    StepActor(i, RoundBatch(batches, i, steps - 1), stats);
    me.last_actor_loss = stats->actor_loss[i];
  } else {
    stats->actor_loss[i] = me.last_actor_loss;
  }
}

void MultiAgentDdpg::StepCritics(int i, const Batch& b, const torch::Tensor& y, double* loss,
                                 double* q_mean) {
  Agent& me = agents_[i];
  ddpg_internal::AgentWork& w = *me.work;
  const int n = num_agents();
  const int64_t rows = b.size();
  std::vector<torch::Tensor> parts;
  for (int j = 0; j < n; ++j) parts.push_back(b.agents[j].obs.contiguous());
  for (int j = 0; j < n; ++j) parts.push_back(b.agents[j].action.contiguous());
  const int64_t width = ddpg_internal::JointInto(parts, rows, &w.joint);
  TORCH_CHECK(width == me.critic->options().in, "StepCriticsAndActor: a joint input of width ",
              width, " for a critic of input size ", me.critic->options().in);
  double q_sum = 0;
  *loss = StepCritic(me.critic, *me.critic_opt, w, width, rows, y, &q_sum);
  *q_mean = q_sum / static_cast<double>(rows);
  if (me.critic2) {
    double unused = 0;
    StepCritic(me.critic2, *me.critic2_opt, w, width, rows, y, &unused);
  }
}

double MultiAgentDdpg::StepCritic(models::Mlp& net, models::FlatAdam& opt,
                                  ddpg_internal::AgentWork& w, int64_t width, int64_t rows,
                                  const torch::Tensor& y, double* q_sum) {
  const int64_t outs = options_.CriticOutputs();
  const torch::Tensor target = y.contiguous();
  TORCH_CHECK(target.numel() == rows * outs, "StepCritic: ", target.numel(), " critic targets for ",
              rows, " rows of ", outs, " outputs");
  const float* yp = target.data_ptr<float>();
  w.q.resize(rows * outs);
  w.grad_q.resize(rows * outs);
  models::MlpForward(*net, w.joint.data(), width, rows, w.q.data(), &w.critic);
  double loss = 0, sum = 0;
  if (options_.critic_quantiles > 0) {
    loss = QuantileHuberLoss(w.q.data(), yp, rows, outs, w.grad_q.data());
    for (int64_t k = 0; k < rows * outs; ++k) sum += w.q[k];
    sum /= static_cast<double>(outs);
  } else {  // Mean squared TD error against y.
    double sq = 0;
    const float scale = 2.0f / static_cast<float>(rows);
    for (int64_t k = 0; k < rows; ++k) {
      const float e = w.q[k] - yp[k];
      sq += static_cast<double>(e) * e;
      sum += w.q[k];
      w.grad_q[k] = scale * e;
    }
    loss = sq / static_cast<double>(rows);
  }
  models::MlpBackward(*net, w.critic, w.grad_q.data(), /*weights=*/true, 0, 0, nullptr);
  Clip(*net);
  opt.Step();
  *q_sum = sum;
  return loss;
}

void MultiAgentDdpg::StepActor(int i, const Batch& b, UpdateStats* stats) {
  Agent& me = agents_[i];
  ddpg_internal::AgentWork& w = *me.work;
  const int n = num_agents();
  const int64_t rows = b.size();
  const int64_t width = me.critic->options().in, outs = options_.CriticOutputs();
  const models::NoiseSource& noise = pool_ ? me.noise : noise_;
  std::vector<torch::Tensor> obs, actions;
  for (int j = 0; j < n; ++j) {
    obs.push_back(b.agents[j].obs.contiguous());
    actions.push_back(b.agents[j].action.contiguous());
  }
  // Actor: -mean Q(x with a_i = its policy's action) + actor_reg * mean(logits^2), back through
  // the critic's input columns of a_i only (the critic's weights stay as they are), then
  // through the action head (softmax or squash) to the logits. A quantile critic's Q is the
  // mean of its quantiles.
  torch::Tensor logits;
  std::vector<torch::Tensor> policy_actions = actions;
  policy_actions[i] = Act(i, me.actor, obs[i], noise, &w.actor, &logits);
  policy_actions = ActorLossActions(i, obs, std::move(policy_actions));
  // The joint input with the actions that differ from the replay's written over theirs
  // (a_i; with M3DDPG the perturbed others too); the observations' columns stay.
  // Where agent j's action columns start: after every observation, then a_0 .. a_{j-1}.
  std::vector<int64_t> action_at(n + 1, 0);
  action_at[n] = width;
  for (int j = n - 1; j >= 0; --j) action_at[j] = action_at[j + 1] - options_.ActionDimOf(j);
  for (int j = 0; j < n; ++j) {
    if (policy_actions[j].is_same(actions[j])) continue;
    const torch::Tensor a = policy_actions[j].contiguous();
    TORCH_CHECK(a.sizes() == actions[j].sizes(), "StepCriticsAndActor: agent ", j,
                "'s actor-loss action of shape ", a.sizes(), " for ", actions[j].sizes());
    const int64_t jdim = action_at[j + 1] - action_at[j];
    const float* src = a.data_ptr<float>();
    float* dst = w.joint.data() + action_at[j];
    for (int64_t r = 0; r < rows; ++r) {
      std::memcpy(dst + r * width, src + r * jdim, jdim * sizeof(float));
    }
  }
  const int64_t adim = action_at[i + 1] - action_at[i];
  w.q.resize(rows * outs);
  w.grad_q.resize(rows * outs);
  models::MlpForward(*me.critic, w.joint.data(), width, rows, w.q.data(), &w.critic);
  double policy_q = 0;
  for (int64_t k = 0; k < rows * outs; ++k) policy_q += w.q[k];
  std::fill(w.grad_q.begin(), w.grad_q.end(), -1.0f / static_cast<float>(rows * outs));
  const int64_t column = action_at[i];
  w.grad_action.resize(rows * adim);
  w.grad_logits.resize(rows * adim);
  models::MlpBackward(*me.critic, w.critic, w.grad_q.data(), /*weights=*/false, column, adim,
                      w.grad_action.data());
  const torch::Tensor& action = policy_actions[i];
  models::ActionBackwardRows(options_.SpecOf(i), action.data_ptr<float>(), w.grad_action.data(),
                             rows, w.grad_logits.data());
  const float* z = logits.data_ptr<float>();
  const float reg = static_cast<float>(2.0 * options_.actor_reg / static_cast<double>(rows * adim));
  double logit_sq = 0;
  for (int64_t k = 0; k < rows * adim; ++k) {
    logit_sq += static_cast<double>(z[k]) * z[k];
    w.grad_logits[k] += reg * z[k];
  }
  models::MlpBackward(*me.actor, w.actor, w.grad_logits.data(), /*weights=*/true, 0, 0, nullptr);
  Clip(*me.actor);
  me.actor_opt->Step();
  stats->actor_loss[i] = -policy_q / static_cast<double>(rows * outs) +
                         options_.actor_reg * logit_sq / static_cast<double>(rows * adim);
}

void MultiAgentDdpg::SoftUpdateTargets(int i) {
  Agent& me = agents_[i];
  models::SoftUpdate(*me.actor, *me.target_actor, options_.tau);
  models::SoftUpdate(*me.critic, *me.target_critic, options_.tau);
  if (me.critic2) models::SoftUpdate(*me.critic2, *me.target_critic2, options_.tau);
  if (me.nature) models::SoftUpdate(*me.nature, *me.target_nature, options_.tau);
  if (me.reward_opt) models::SoftUpdate(*me.reward_model, *me.target_reward_model, options_.tau);
}

UpdateStats MultiAgentDdpg::Update(absl::Span<const Batch> batches) {
  const int n = num_agents();
  const int steps = options_.critic_steps;
  TORCH_CHECK(batches.size() == 1 || batches.size() == static_cast<size_t>(n) ||
                  batches.size() == static_cast<size_t>(steps) * n,
              "Update: ", batches.size(), " batches for ", n, " agents and ", steps,
              " critic steps (1, agents, or agents x critic steps)");
  UpdateStats stats;
  stats.critic_loss.assign(n, 0.0);
  stats.actor_loss.assign(n, 0.0);
  stats.q_mean.assign(n, 0.0);
  stats.nature_loss.assign(n, 0.0);
  // policy_delay: the actors and every target move on this round or on none.
  const bool actor_round = ActorRound();
  // Agent i's nature steps on its last critic batch, with its actor.
  auto last = [&](int i) -> const Batch& { return RoundBatch(batches, i, steps - 1); };
  if (!pool_) {
    // openai/maddpg's order: agent i's targets move before agent i + 1 computes its own.
    for (int i = 0; i < n; ++i) {
      const std::vector<torch::Tensor> y = CriticTargets(i, batches);
      StepCriticsAndActor(i, batches, y, actor_round, &stats);
      UpdateNature(i, last(i), &stats);
      if (actor_round) SoftUpdateTargets(i);
    }
  } else {
    // Jacobi order, as a graph of 3n tasks: agent i's critic targets (task i), then its critic
    // and actor steps (n + i, after task i), and its nature's step (2n + i), which reads
    // neither. Each task touches only its agent's own networks, optimizers, noise and stats
    // entries (its nature's and its critic's and actor's are disjoint) and reads the others'
    // targets, which no task moves; the soft updates follow the whole graph.
    std::vector<std::vector<torch::Tensor>> y(n);
    std::vector<int> after(3 * n, -1);
    for (int i = 0; i < n; ++i) after[n + i] = i;
    std::vector<std::exception_ptr> errors(3 * n);
    pool_->Run(3 * n, [&](int k) {
      const int i = k % n;
      try {
        if (k < n) {
          y[i] = CriticTargets(i, batches);
        } else if (k < 2 * n) {
          StepCriticsAndActor(i, batches, y[i], actor_round, &stats);
        } else {
          UpdateNature(i, last(i), &stats);
        }
      } catch (...) {
        errors[k] = std::current_exception();
      }
    }, after);
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
    for (int i = 0; i < n && actor_round; ++i) SoftUpdateTargets(i);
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
