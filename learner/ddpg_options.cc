// DdpgOptions: from a config, and validated (errors name the config field).
#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "config/config.h"
#include "envs/scenario.h"
#include "learner/multi_agent_ddpg.h"

namespace rmarl::learner {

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
  if (absl::StatusOr<v1::Schema> schema = SchemaFor(config); schema.ok()) {
    const envs::ScenarioInfo info = *GameInfoFor(config.env());
    o.shared_reward = info.shared_reward;
    if (static_cast<size_t>(info.num_agents()) == o.obs_dims.size()) {
      for (const envs::AgentInfo& a : info.agents) o.action_parts.push_back(a.part_dims());
      for (const v1::AgentSchema& a : schema->agents()) {
        o.continuous.push_back(a.action_space() == v1::CONTINUOUS);
      }
    }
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
  o.parallel_agents = config.learner().parallel_agents();
  o.threads = config.learner().threads();
  o.twin_critics = c.twin_critics();
  o.target_smoothing_sigma = c.target_smoothing_sigma();
  o.target_smoothing_clip = TargetSmoothingClip(c);
  o.policy_delay = PolicyDelay(c);
  o.critic_quantiles = c.critic_quantiles();
  o.critic_steps = CriticStepsPerUpdate(c);
  return o;
}

const models::ActionParts& DdpgOptions::PartsOf(size_t agent) const {
  if (action_parts.empty()) {
    thread_local models::ActionParts uniform;
    uniform.assign(1, action_dim);
    return uniform;
  }
  return action_parts[agent];
}

int64_t DdpgOptions::ActionDimOf(size_t agent) const {
  int64_t width = 0;
  for (int64_t p : PartsOf(agent)) width += p;
  return width;
}

absl::Status DdpgOptions::Validate() const {
  if (obs_dims.empty()) return absl::InvalidArgumentError("agents: at least one agent is needed");
  if (action_parts.empty() && action_dim < 1) {
    return absl::InvalidArgumentError("agents: action_dim must be >= 1");
  }
  if (!action_parts.empty() && action_parts.size() != obs_dims.size()) {
    return absl::InvalidArgumentError(absl::StrCat("agents: ", obs_dims.size(), " agents but ",
                                                   action_parts.size(), " action layouts"));
  }
  for (size_t i = 0; i < action_parts.size(); ++i) {
    if (action_parts[i].empty()) {
      return absl::InvalidArgumentError(absl::StrCat("agents[", i, "].action_parts: empty"));
    }
    for (int64_t p : action_parts[i]) {
      if (p < 1) {
        return absl::InvalidArgumentError(
            absl::StrCat("agents[", i, "].action_parts: a part of width ", p, " (must be >= 1)"));
      }
    }
  }
  if (!continuous.empty() && continuous.size() != obs_dims.size()) {
    return absl::InvalidArgumentError(absl::StrCat("agents: ", obs_dims.size(), " agents but ",
                                                   continuous.size(), " action-space flags"));
  }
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
        std::pair{"algorithm.lr_reward_model",
                  lr_reward_model == 0 ? lr_nature : lr_reward_model}}) {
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
  if (!(target_smoothing_sigma >= 0) || !std::isfinite(target_smoothing_sigma)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "algorithm.target_smoothing_sigma: must be finite and >= 0, got ", target_smoothing_sigma));
  }
  if (!(target_smoothing_clip > 0) || !std::isfinite(target_smoothing_clip)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "algorithm.target_smoothing_clip: must be finite and > 0, got ", target_smoothing_clip));
  }
  if (policy_delay < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("algorithm.policy_delay: must be >= 1, got ", policy_delay));
  }
  if (critic_quantiles < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("algorithm.critic_quantiles: must be >= 0, got ", critic_quantiles));
  }
  if (critic_steps < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("algorithm.critic_steps_per_update: must be >= 1, got ", critic_steps));
  }
  if (twin_critics && critic_quantiles > 0) {
    return absl::InvalidArgumentError(
        "algorithm.twin_critics and algorithm.critic_quantiles: a quantile critic has no single "
        "clipped double-Q minimum; set one of them, not both");
  }
  const bool any_box = std::find(continuous.begin(), continuous.end(), true) != continuous.end();
  if (any_nature && nature_form == NatureForm::kModelBall && any_box) {
    return absl::InvalidArgumentError(
        "algorithm.nature_form: MODEL_BALL weighs joint actions by the actors' categorical "
        "policies and needs DISCRETE actions (env.action_space is CONTINUOUS); use MODEL_BOX, "
        "SAMPLE_BOX or PENALIZED");
  }
  return absl::OkStatus();
}

}  // namespace rmarl::learner
