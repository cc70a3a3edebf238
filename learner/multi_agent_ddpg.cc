#include "learner/multi_agent_ddpg.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/autograd.h>
#include <torch/serialize.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/mutex.h"
#include "base/file_util.h"
#include "config/config.h"
#include "envs/scenario.h"

namespace rmarl::learner {
namespace {

// Network construction draws from LibTorch's global generator; seeding it and building must
// not interleave with another thread doing the same.
absl::Mutex init_mu(absl::kConstInit);

torch::Tensor Cat(const std::vector<torch::Tensor>& parts) { return torch::cat(parts, /*dim=*/1); }

// concat(o_1..o_N, a_1..a_N): the input of the critics and of the natures.
torch::Tensor Joint(const std::vector<torch::Tensor>& obs,
                    const std::vector<torch::Tensor>& actions) {
  std::vector<torch::Tensor> parts = obs;
  parts.insert(parts.end(), actions.begin(), actions.end());
  return Cat(parts);
}

// The same at a batch's own observations and replay actions.
torch::Tensor Joint(const Batch& b) {
  std::vector<torch::Tensor> obs, actions;
  for (const AgentBatch& a : b.agents) {
    obs.push_back(a.obs);
    actions.push_back(a.action);
  }
  return Joint(obs, actions);
}

// Turns off weight gradients of a network while another's loss back-propagates through it.
class FrozenWeights {
 public:
  explicit FrozenWeights(torch::nn::Module& net) : params_(net.parameters()) {
    for (auto& p : params_) p.requires_grad_(false);
  }
  ~FrozenWeights() {
    for (auto& p : params_) p.requires_grad_(true);
  }

 private:
  std::vector<torch::Tensor> params_;
};

}  // namespace

DdpgOptions DdpgOptions::FromConfig(const v1::ExperimentConfig& config,
                                    std::vector<int64_t> obs_dims, std::vector<bool> adversary) {
  const v1::AlgorithmConfig& c = config.algorithm();
  DdpgOptions o;
  o.obs_dims = std::move(obs_dims);
  auto rule = [](v1::Algorithm a) {
    return a == v1::M3DDPG ? Rule::kM3ddpg : a == v1::RMADDPG ? Rule::kRmaddpg : Rule::kMaddpg;
  };
  for (bool adv : adversary) o.rules.push_back(rule(adv ? c.adversaries() : c.agents()));
  o.adversary = std::move(adversary);
  o.m3ddpg_adv_eps = c.m3ddpg_adv_eps();
  o.m3ddpg_adv_eps_s = c.m3ddpg_adv_eps_s();
  o.m3ddpg_reference_quirks = c.m3ddpg_reference_quirks();
  o.nature_form = c.nature_form() == v1::SAMPLE_BOX   ? NatureForm::kSampleBox
                  : c.nature_form() == v1::PENALIZED  ? NatureForm::kPenalized
                  : c.nature_form() == v1::MODEL_BALL ? NatureForm::kModelBall
                                                      : NatureForm::kModelBox;
  o.nature_rho = NatureRho(config);
  o.lr_nature = c.lr_nature();
  o.lr_reward_model = c.lr_reward_model();
  o.nature_target_init_copy = c.nature_target_init_copy();
  o.reward_model_per_team = c.reward_model_scope() == v1::PER_TEAM;
  o.reward_model_next_state = c.reward_model_input() == v1::NEXT_STATE;
  if (auto scenario = envs::CreateScenario(config.env().scenario()); scenario.ok()) {
    o.shared_reward = (*scenario)->info().shared_reward;
  }
  o.lr_actor = c.lr_actor();
  o.lr_critic = c.lr_critic();
  o.gamma = c.gamma();
  o.tau = c.tau();
  o.hidden = c.hidden_units();
  o.grad_clip_norm = c.grad_clip_norm();
  o.per_tensor_clip = c.grad_clip() != v1::GLOBAL_NORM;
  o.actor_reg = c.actor_reg();
  o.target_init_copy = c.target_init_copy();
  o.train_with_softmax_actions = c.train_with_softmax_actions();
  o.init = c.preset() == "robust-marl-pytorch" ? models::Init::kTorchDefault
                                               : models::Init::kGlorotUniform;
  o.seed = config.seed();
  return o;
}

absl::Status DdpgOptions::Validate() const {
  if (obs_dims.empty()) return absl::InvalidArgumentError("agents: at least one agent is needed");
  for (size_t i = 0; i < obs_dims.size(); ++i) {
    if (obs_dims[i] < 1) {
      return absl::InvalidArgumentError(absl::StrCat("agents[", i, "].obs_dim: must be >= 1"));
    }
  }
  if (!rules.empty() && rules.size() != obs_dims.size()) {
    return absl::InvalidArgumentError("algorithm: one rule per agent is needed");
  }
  if (!adversary.empty() && adversary.size() != obs_dims.size()) {
    return absl::InvalidArgumentError("agents: one adversary flag per agent is needed");
  }
  for (const auto& [name, lr] :
       {std::pair{"algorithm.lr_actor", lr_actor}, std::pair{"algorithm.lr_critic", lr_critic},
        std::pair{"algorithm.lr_nature", lr_nature},
        std::pair{"algorithm.lr_reward_model", lr_reward_model == 0 ? lr_nature : lr_reward_model}}) {
    if (!(lr > 0) || !std::isfinite(lr)) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": must be finite and > 0, got ", lr));
    }
  }
  if (!(gamma >= 0 && gamma <= 1))
    return absl::InvalidArgumentError("algorithm.gamma: must be in [0, 1]");
  if (!(tau > 0 && tau <= 1)) return absl::InvalidArgumentError("algorithm.tau: must be in (0, 1]");
  if (hidden < 1) return absl::InvalidArgumentError("algorithm.hidden_units: must be >= 1");
  if (!(grad_clip_norm > 0))
    return absl::InvalidArgumentError("algorithm.grad_clip_norm: must be > 0");
  if (!(m3ddpg_adv_eps >= 0) || !(m3ddpg_adv_eps_s >= 0)) {
    return absl::InvalidArgumentError("algorithm.m3ddpg_adv_eps: rates must be >= 0");
  }
  if (!(nature_rho >= 0) || !std::isfinite(nature_rho)) {
    return absl::InvalidArgumentError(
        "algorithm.nature_rho (or env.reward_uncertainty kappa * lambda): must be finite and "
        ">= 0");
  }
  const bool any_nature = std::find(rules.begin(), rules.end(), Rule::kRmaddpg) != rules.end();
  if (any_nature && nature_form == NatureForm::kPenalized && !(nature_rho > 0)) {
    return absl::InvalidArgumentError(
        "algorithm.nature_form: PENALIZED needs a set of half-width > 0 (its fidelity term "
        "divides by it): env.reward_uncertainty.lambda > 0 or algorithm.nature_rho > 0");
  }
  return absl::OkStatus();
}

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
}

torch::Tensor MultiAgentDdpg::Act(models::Mlp& net, const torch::Tensor& obs,
                                  torch::Tensor* logits) {
  torch::Tensor z = net->forward(obs);
  if (logits != nullptr) *logits = z;
  return options_.train_with_softmax_actions ? torch::softmax(z, -1)
                                             : models::GumbelSoftmax(z, noise_);
}

void MultiAgentDdpg::Clip(models::MlpImpl& net) const {
  if (options_.per_tensor_clip) {
    models::ClipGradPerTensor(net, options_.grad_clip_norm);
  } else {
    models::ClipGradGlobalNorm(net, options_.grad_clip_norm);
  }
}

double MultiAgentDdpg::Rate(int i, int j, bool critic_target) const {
  if (i == j) return 0.0;
  if (options_.m3ddpg_reference_quirks && critic_target) return options_.m3ddpg_adv_eps;
  const bool opponent =
      !options_.adversary.empty() && options_.adversary[i] != options_.adversary[j];
  return opponent ? options_.m3ddpg_adv_eps : options_.m3ddpg_adv_eps_s;
}

std::vector<torch::Tensor> MultiAgentDdpg::Perturb(int i, models::Mlp& q,
                                                   const std::vector<torch::Tensor>& obs,
                                                   std::vector<torch::Tensor> actions,
                                                   bool critic_target) {
  const int n = num_agents();
  std::vector<torch::Tensor> leaves, wrt;
  for (int j = 0; j < n; ++j) {
    leaves.push_back(actions[j].detach().requires_grad_(j != i));
    if (j != i) wrt.push_back(leaves.back());
  }
  if (wrt.empty()) return actions;
  const torch::Tensor lowered = -q->forward(Joint(obs, leaves)).mean();
  const std::vector<torch::Tensor> grads = torch::autograd::grad({lowered}, wrt);
  for (int j = 0, k = 0; j < n; ++j) {
    if (j == i) continue;
    const torch::Tensor& g = grads[k++];
    const torch::Tensor unit = g / torch::sqrt(torch::clamp_min(g.pow(2).sum(1, true), 1e-12));
    actions[j] = actions[j] + Rate(i, j, critic_target) * unit.detach();
  }
  return actions;
}

torch::Tensor MultiAgentDdpg::RewardModelInput(const Batch& b) const {
  std::vector<torch::Tensor> parts;
  if (options_.reward_model_next_state) {
    for (const AgentBatch& a : b.agents) parts.push_back(a.next_obs);
    return Cat(parts);
  }
  return Joint(b);
}

torch::Tensor MultiAgentDdpg::BallWeight(const Batch& b, bool target) {
  torch::NoGradGuard no_grad;
  torch::Tensor weight;
  for (int j = 0; j < num_agents(); ++j) {
    models::Mlp& actor = target ? agents_[j].target_actor : agents_[j].actor;
    const torch::Tensor p = torch::softmax(actor->forward(b.agents[j].obs), -1);
    const torch::Tensor w = (b.agents[j].action * p).sum(-1) / p.norm(2, -1);
    weight = j == 0 ? w : weight * w;
  }
  return weight;
}

torch::Tensor MultiAgentDdpg::NatureReward(int i, const Batch& b, bool target) {
  torch::NoGradGuard no_grad;
  Agent& me = agents_[i];
  const torch::Tensor x = Joint(b);
  models::Mlp& nature = target ? me.target_nature : me.nature;
  const double rho = options_.nature_rho;
  switch (options_.nature_form) {
    case NatureForm::kModelBox: {
      models::Mlp& model = target ? me.target_reward_model : me.reward_model;
      return model->forward(RewardModelInput(b)).squeeze(-1) +
             rho * torch::tanh(nature->forward(x).squeeze(-1));
    }
    case NatureForm::kModelBall: {
      models::Mlp& model = target ? me.target_reward_model : me.reward_model;
      return model->forward(RewardModelInput(b)).squeeze(-1) - rho * BallWeight(b, target);
    }
    case NatureForm::kSampleBox:
      return b.agents[i].reward + rho * torch::tanh(nature->forward(x).squeeze(-1));
    case NatureForm::kPenalized:
      return nature->forward(x).squeeze(-1);
  }
  return b.agents[i].reward;
}

void MultiAgentDdpg::UpdateNature(int i, const Batch& b, UpdateStats* stats) {
  Agent& me = agents_[i];
  const torch::Tensor x = Joint(b);
  const torch::Tensor& observed = b.agents[i].reward;
  const double rho = options_.nature_rho;
  if (me.reward_opt) {  // The reward model's owner: least squares on the group's mean reward.
    torch::Tensor target = b.agents[me.reward_group[0]].reward;
    for (size_t k = 1; k < me.reward_group.size(); ++k) {
      target = target + b.agents[me.reward_group[k]].reward;
    }
    if (me.reward_group.size() > 1) target = target / static_cast<double>(me.reward_group.size());
    const torch::Tensor loss =
        (me.reward_model->forward(RewardModelInput(b)).squeeze(-1) - target).pow(2).mean();
    me.reward_model->ZeroGrad();
    loss.backward();
    Clip(*me.reward_model);
    me.reward_opt->Step();
  }
  if (!me.nature) {  // kModelBall: the worst case is closed-form; report its mean shift.
    stats->nature_loss[i] = -rho * BallWeight(b, /*target=*/true).mean().item<double>();
    return;
  }
  const torch::Tensor out = me.nature->forward(x).squeeze(-1);
  // Gradient descent on the reward the nature hands the critic (eq. 3.7). PENALIZED's
  // fidelity coefficient 1 / (2 rho) puts its minimiser at r~ - rho, the set's edge.
  const torch::Tensor loss = options_.nature_form == NatureForm::kPenalized
                                 ? out.mean() + (observed - out).pow(2).mean() / (2 * rho)
                                 : (rho * torch::tanh(out)).mean();
  me.nature->ZeroGrad();
  loss.backward();
  Clip(*me.nature);
  me.nature_opt->Step();
  stats->nature_loss[i] = loss.item<double>();
}

void MultiAgentDdpg::UpdateAgent(int i, const Batch& b, UpdateStats* stats) {
  Agent& me = agents_[i];
  const int n = num_agents();
  std::vector<torch::Tensor> obs, actions, next_obs, next_actions;
  for (int j = 0; j < n; ++j) {
    obs.push_back(b.agents[j].obs);
    actions.push_back(b.agents[j].action);
    next_obs.push_back(b.agents[j].next_obs);
  }
  {
    torch::NoGradGuard no_grad;
    for (int j = 0; j < n; ++j) next_actions.push_back(Act(agents_[j].target_actor, next_obs[j]));
  }
  if (me.rule == Rule::kM3ddpg) {
    next_actions = Perturb(i, me.target_critic, next_obs, next_actions, /*critic_target=*/true);
  }
  const torch::Tensor reward =
      me.rule == Rule::kRmaddpg ? NatureReward(i, b, /*target=*/true) : b.agents[i].reward;
  torch::Tensor y;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor target_q =
        me.target_critic->forward(Joint(next_obs, next_actions)).squeeze(-1);
    y = reward + options_.gamma * (1.0 - b.done) * target_q;
  }
  const torch::Tensor q = me.critic->forward(Joint(obs, actions)).squeeze(-1);
  const torch::Tensor critic_loss = (q - y).pow(2).mean();
  me.critic->ZeroGrad();
  critic_loss.backward();
  Clip(*me.critic);
  me.critic_opt->Step();

  torch::Tensor logits;
  std::vector<torch::Tensor> policy_actions = actions;
  policy_actions[i] = Act(me.actor, obs[i], &logits);
  if (me.rule == Rule::kM3ddpg && !options_.m3ddpg_reference_quirks) {
    policy_actions = Perturb(i, me.critic, obs, policy_actions, /*critic_target=*/false);
  }
  torch::Tensor actor_loss;
  {
    // The actor's loss runs through the critic, whose own weight gradients are not needed.
    FrozenWeights frozen(*me.critic);
    actor_loss =
        -me.critic->forward(Joint(obs, policy_actions)).mean() + options_.actor_reg * logits.pow(2).mean();
    me.actor->ZeroGrad();
    actor_loss.backward();
  }
  Clip(*me.actor);
  me.actor_opt->Step();
  if (me.rule == Rule::kRmaddpg) UpdateNature(i, b, stats);

  models::SoftUpdate(*me.actor, *me.target_actor, options_.tau);
  models::SoftUpdate(*me.critic, *me.target_critic, options_.tau);
  if (me.nature) models::SoftUpdate(*me.nature, *me.target_nature, options_.tau);
  if (me.reward_opt) models::SoftUpdate(*me.reward_model, *me.target_reward_model, options_.tau);
  stats->critic_loss[i] = critic_loss.item<double>();
  stats->actor_loss[i] = actor_loss.item<double>();
  stats->q_mean[i] = q.mean().item<double>();
}

UpdateStats MultiAgentDdpg::Update(absl::Span<const Batch> batches) {
  const int n = num_agents();
  UpdateStats stats;
  stats.critic_loss.assign(n, 0.0);
  stats.actor_loss.assign(n, 0.0);
  stats.q_mean.assign(n, 0.0);
  stats.nature_loss.assign(n, 0.0);
  for (int i = 0; i < n; ++i) UpdateAgent(i, batches.size() == 1 ? batches[0] : batches[i], &stats);
  ++updates_;
  return stats;
}

void MultiAgentDdpg::ExportPolicies(models::NamedTensors* out) const {
  for (int i = 0; i < num_agents(); ++i) {
    models::ExportWeights(*agents_[i].actor, absl::StrCat("agent", i, ".policy"), out);
  }
}

std::vector<std::pair<std::string, models::FlatAdam*>> MultiAgentDdpg::Optimizers(const Agent& a) {
  std::vector<std::pair<std::string, models::FlatAdam*>> out = {{"actor_opt", a.actor_opt.get()},
                                                                {"critic_opt", a.critic_opt.get()}};
  if (a.nature_opt) out.emplace_back("nature_opt", a.nature_opt.get());
  if (a.reward_opt) out.emplace_back("reward_opt", a.reward_opt.get());
  return out;
}

absl::Status MultiAgentDdpg::Save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  try {
    torch::serialize::OutputArchive archive;
    for (int i = 0; i < num_agents(); ++i) {
      const Agent& a = agents_[i];
      const std::string p = absl::StrCat("agent", i, ".");
      for (const auto& [name, net] : a.Networks()) {
        torch::serialize::OutputArchive sub;
        net->save(sub);
        archive.write(p + name, sub);
      }
      for (const auto& [name, opt] : Optimizers(a)) {
        for (const auto& [key, tensor] : opt->State()) archive.write(p + name + "." + key, tensor);
      }
    }
    archive.write("generator", generator_.get_state());
    archive.write("updates", torch::tensor({updates_}, torch::kInt64));
    archive.write("num_agents", torch::tensor({static_cast<int64_t>(num_agents())}, torch::kInt64));
    archive.save_to(tmp);
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat("checkpoint ", tmp, ": ", e.what_without_backtrace()));
  }
  return CommitFileAtomically(tmp, path);
}

absl::Status MultiAgentDdpg::Load(const std::string& path) {
  // Load into fresh state and swap it in only if everything was there.
  std::vector<Agent> fresh = BuildAgents(options_);
  at::Generator generator = at::make_generator<at::CPUGeneratorImpl>(0);
  int64_t updates = 0;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    torch::Tensor count;
    archive.read("num_agents", count);
    if (count.item<int64_t>() != num_agents()) {
      return absl::InvalidArgumentError(absl::StrCat("checkpoint ", path, ": has ",
                                                     count.item<int64_t>(),
                                                     " agents, this run has ", num_agents()));
    }
    for (int i = 0; i < num_agents(); ++i) {
      Agent& a = fresh[i];
      const std::string p = absl::StrCat("agent", i, ".");
      for (auto [name, net] : a.Networks()) {
        // The archive replaces tensors whatever their shape: load into a scratch network,
        // check every shape, then copy into the flat buffers of ours.
        models::Mlp scratch(net->options());
        torch::serialize::InputArchive sub;
        archive.read(p + name, sub);
        scratch->load(sub);
        const auto loaded = scratch->named_parameters();
        const auto mine = net->named_parameters();
        for (size_t k = 0; k < loaded.size(); ++k) {
          if (!loaded[k].value().sizes().equals(mine[k].value().sizes())) {
            return absl::InvalidArgumentError(absl::StrCat(
                "checkpoint ", path, ": tensor ", p, name, ".", loaded[k].key(), " has shape [",
                absl::StrJoin(loaded[k].value().sizes().vec(), ", "), "], this run needs [",
                absl::StrJoin(mine[k].value().sizes().vec(), ", "), "]"));
          }
        }
        models::CopyParameters(*scratch, *net);
      }
      for (auto [name, opt] : Optimizers(a)) {
        std::vector<std::pair<std::string, torch::Tensor>> state;
        for (const auto& [key, unused] : opt->State()) {
          torch::Tensor t;
          archive.read(p + name + "." + key, t);
          state.emplace_back(key, t);
        }
        if (!opt->SetState(state)) {
          return absl::InvalidArgumentError(absl::StrCat("checkpoint ", path, ": optimizer ", p,
                                                         name, " has state of another size"));
        }
      }
    }
    torch::Tensor state, updates_tensor;
    archive.read("generator", state);
    generator.set_state(state);
    archive.read("updates", updates_tensor);
    updates = updates_tensor.item<int64_t>();
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("checkpoint ", path, ": ", e.what_without_backtrace()));
  }
  agents_ = std::move(fresh);
  generator_.set_state(generator.get_state());
  updates_ = updates;
  return absl::OkStatus();
}

}  // namespace rmarl::learner
