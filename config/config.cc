#include "config/config.h"

#include <cmath>
#include <set>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "base/logging.h"
#include "base/status_macros.h"
#include "base/text_proto.h"
#include "envs/scenario.h"
#include "google/protobuf/text_format.h"

namespace rmarl {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::TextFormat;

absl::Status MergeText(const std::string& text, const std::string& source, Message* out) {
  absl::Status status = MergeTextProto(text, source, out);
  if (status.ok()) return status;
  return absl::InvalidArgumentError(absl::StrCat("config: ", status.message()));
}

template <typename T>
absl::Status Require(bool ok, const char* field, T value, const char* requirement) {
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": must be ", requirement, ", got ", value));
}

bool Finite(double v) { return std::isfinite(v); }

// An external game's shape (env.external): names, widths and action spaces.
absl::Status ValidateExternal(const v1::EnvConfig& env) {
  if (env.scenario().empty()) {
    return absl::InvalidArgumentError(
        "env.scenario: an external game (env.external) needs a name");
  }
  if (envs::CreateScenario(env.scenario()).ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "env.scenario: '", env.scenario(),
        "' is a built-in game; an external game (env.external) needs a name of its own"));
  }
  if (env.external().agents_size() > envs::kMaxAgents) {
    return absl::InvalidArgumentError(absl::StrCat("env.external.agents: ",
                                                   env.external().agents_size(),
                                                   " agents, at most ", envs::kMaxAgents));
  }
  std::set<std::string> names;
  for (int i = 0; i < env.external().agents_size(); ++i) {
    const v1::ExternalAgentConfig& a = env.external().agents(i);
    const std::string at = absl::StrCat("env.external.agents[", i, "]");
    if (a.name().empty() || !names.insert(a.name()).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          at, ".name: '", a.name(), "' (each agent needs a name of its own)"));
    }
    RMARL_RETURN_IF_ERROR(Require(a.obs_dim() >= 1 && a.obs_dim() <= 1'000'000,
                                  (at + ".obs_dim").c_str(), a.obs_dim(), "in [1, 1000000]"));
    RMARL_RETURN_IF_ERROR(Require(a.action_dim() >= 1 && a.action_dim() <= 100'000,
                                  (at + ".action_dim").c_str(), a.action_dim(), "in [1, 100000]"));
    RMARL_RETURN_IF_ERROR(Require(v1::ActionSpace_IsValid(a.action_space()),
                                  (at + ".action_space").c_str(), static_cast<int>(a.action_space()),
                                  "DISCRETE or CONTINUOUS"));
  }
  if (env.reward_uncertainty().placement() == v1::BEFORE_SHARED_SUM) {
    return absl::InvalidArgumentError(
        "env.reward_uncertainty.placement: BEFORE_SHARED_SUM needs each agent's individual "
        "reward, which an external game does not give; use AFTER_SHARED_SUM");
  }
  if (env.action_space() != v1::DISCRETE) {
    return absl::InvalidArgumentError(
        "env.action_space: an external game states each agent's action space "
        "(env.external.agents[i].action_space); leave env.action_space unset");
  }
  return absl::OkStatus();
}

absl::Status ValidateEnv(const v1::EnvConfig& env) {
  if (env.external().agents_size() > 0) {
    RMARL_RETURN_IF_ERROR(ValidateExternal(env));
  } else if (absl::StatusOr<std::unique_ptr<envs::Scenario>> s =
                 envs::CreateScenario(env.scenario());
             !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("env.", s.status().message()));
  }
  RMARL_RETURN_IF_ERROR(
      Require(env.episode_limit() >= 1, "env.episode_limit", env.episode_limit(), ">= 1"));
  RMARL_RETURN_IF_ERROR(Require(v1::ActionSpace_IsValid(env.action_space()), "env.action_space",
                                static_cast<int>(env.action_space()), "DISCRETE or CONTINUOUS"));
  const double lambda = env.reward_uncertainty().lambda();
  const double kappa = env.reward_uncertainty().kappa();
  RMARL_RETURN_IF_ERROR(Require(Finite(lambda) && lambda >= 0, "env.reward_uncertainty.lambda",
                                lambda, "finite and >= 0"));
  RMARL_RETURN_IF_ERROR(Require(kappa > 0, "env.reward_uncertainty.kappa", kappa, "> 0"));
  const v1::NoisePlacement placement = env.reward_uncertainty().placement();
  RMARL_RETURN_IF_ERROR(Require(v1::NoisePlacement_IsValid(placement),
                                "env.reward_uncertainty.placement", static_cast<int>(placement),
                                "AFTER_SHARED_SUM or BEFORE_SHARED_SUM"));
  if (placement == v1::BEFORE_SHARED_SUM && !GameInfoFor(env)->shared_reward) {
    return absl::InvalidArgumentError(absl::StrCat(
        "env.reward_uncertainty.placement: BEFORE_SHARED_SUM needs a shared-reward scenario; ",
        env.scenario(), " gives each agent its own reward"));
  }
  return absl::OkStatus();
}

// The nature's own fields: enums in range, rates finite, and each option only where the
// nature form has the part it changes.
absl::Status ValidateNature(const v1::AlgorithmConfig& a, double kappa_lambda) {
  RMARL_RETURN_IF_ERROR(Require(a.nature_form() != v1::NATURE_FORM_UNSPECIFIED &&
                                    v1::NatureForm_IsValid(a.nature_form()),
                                "algorithm.nature_form", static_cast<int>(a.nature_form()),
                                "MODEL_BOX, SAMPLE_BOX, PENALIZED or MODEL_BALL"));
  RMARL_RETURN_IF_ERROR(Require(v1::RewardModelScope_IsValid(a.reward_model_scope()),
                                "algorithm.reward_model_scope",
                                static_cast<int>(a.reward_model_scope()), "PER_AGENT or PER_TEAM"));
  RMARL_RETURN_IF_ERROR(Require(v1::RewardModelInput_IsValid(a.reward_model_input()),
                                "algorithm.reward_model_input",
                                static_cast<int>(a.reward_model_input()),
                                "STATE_ACTION or NEXT_STATE"));
  RMARL_RETURN_IF_ERROR(Require(Finite(a.lr_reward_model()) && a.lr_reward_model() >= 0,
                                "algorithm.lr_reward_model", a.lr_reward_model(),
                                "finite and >= 0 (0: algorithm.lr_nature)"));
  if (a.has_nature_rho()) {
    RMARL_RETURN_IF_ERROR(Require(Finite(a.nature_rho()) && a.nature_rho() >= 0,
                                  "algorithm.nature_rho", a.nature_rho(),
                                  "finite and >= 0 (unset: kappa * lambda)"));
  }
  const bool has_model = a.nature_form() == v1::MODEL_BOX || a.nature_form() == v1::MODEL_BALL;
  const bool model_options = a.reward_model_scope() != v1::PER_AGENT ||
                             a.reward_model_input() != v1::STATE_ACTION ||
                             a.lr_reward_model() != 0;
  if (model_options && !has_model) {
    return absl::InvalidArgumentError(absl::StrCat(
        "algorithm.nature_form: ", v1::NatureForm_Name(a.nature_form()),
        " has no reward model, so algorithm.reward_model_scope, reward_model_input and "
        "lr_reward_model do not apply (use MODEL_BOX or MODEL_BALL)"));
  }
  const double rho = a.has_nature_rho() ? a.nature_rho() : kappa_lambda;
  const bool uses_nature = a.agents() == v1::RMADDPG || a.adversaries() == v1::RMADDPG;
  if (uses_nature && a.nature_form() == v1::PENALIZED && !(rho > 0)) {
    return absl::InvalidArgumentError(
        "algorithm.nature_form: PENALIZED needs a set of half-width > 0 (its fidelity term "
        "divides by it): env.reward_uncertainty.lambda > 0 or algorithm.nature_rho > 0");
  }
  return absl::OkStatus();
}

// The reward-noise remedies (twin critics, target smoothing, policy delay, quantile critic,
// critic steps): ranges, and the one combination refused.
absl::Status ValidateRemedies(const v1::AlgorithmConfig& a) {
  RMARL_RETURN_IF_ERROR(
      Require(Finite(a.target_smoothing_sigma()) && a.target_smoothing_sigma() >= 0,
              "algorithm.target_smoothing_sigma", a.target_smoothing_sigma(),
              "finite and >= 0 (0: no smoothing)"));
  RMARL_RETURN_IF_ERROR(Require(Finite(TargetSmoothingClip(a)) && TargetSmoothingClip(a) > 0,
                                "algorithm.target_smoothing_clip", TargetSmoothingClip(a),
                                "finite and > 0 (unset: 0.5)"));
  RMARL_RETURN_IF_ERROR(Require(PolicyDelay(a) >= 1 && PolicyDelay(a) <= 1'000'000,
                                "algorithm.policy_delay", PolicyDelay(a),
                                "in [1, 1000000] (unset: 1, every round)"));
  RMARL_RETURN_IF_ERROR(Require(a.critic_quantiles() >= 0 && a.critic_quantiles() <= 1024,
                                "algorithm.critic_quantiles", a.critic_quantiles(),
                                "in [0, 1024] (0: a scalar critic)"));
  RMARL_RETURN_IF_ERROR(Require(CriticStepsPerUpdate(a) >= 1 && CriticStepsPerUpdate(a) <= 1000,
                                "algorithm.critic_steps_per_update", CriticStepsPerUpdate(a),
                                "in [1, 1000] (unset: 1)"));
  if (a.twin_critics() && a.critic_quantiles() > 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "algorithm.twin_critics and algorithm.critic_quantiles: a quantile critic (",
        a.critic_quantiles(),
        " quantiles) has no single clipped double-Q minimum; set one of them, not both"));
  }
  return absl::OkStatus();
}

absl::Status ValidateAlgorithm(const v1::AlgorithmConfig& a, int64_t capacity) {
  RMARL_RETURN_IF_ERROR(AlgorithmPreset(a.preset()).status());
  RMARL_RETURN_IF_ERROR(Require(a.agents() != v1::ALGORITHM_UNSPECIFIED, "algorithm.agents",
                                v1::Algorithm_Name(a.agents()), "MADDPG, M3DDPG or RMADDPG"));
  RMARL_RETURN_IF_ERROR(Require(a.adversaries() != v1::ALGORITHM_UNSPECIFIED,
                                "algorithm.adversaries", v1::Algorithm_Name(a.adversaries()),
                                "MADDPG, M3DDPG or RMADDPG"));
  for (const auto& [name, lr] : {std::pair{"algorithm.lr_actor", a.lr_actor()},
                                 std::pair{"algorithm.lr_critic", a.lr_critic()},
                                 std::pair{"algorithm.lr_nature", a.lr_nature()}}) {
    RMARL_RETURN_IF_ERROR(Require(Finite(lr) && lr > 0, name, lr, "finite and > 0"));
  }
  RMARL_RETURN_IF_ERROR(
      Require(a.gamma() >= 0 && a.gamma() <= 1, "algorithm.gamma", a.gamma(), "in [0, 1]"));
  RMARL_RETURN_IF_ERROR(
      Require(a.tau() > 0 && a.tau() <= 1, "algorithm.tau", a.tau(), "in (0, 1]"));
  RMARL_RETURN_IF_ERROR(Require(a.batch_size() >= 1 && a.batch_size() <= capacity,
                                "algorithm.batch_size", a.batch_size(), "in [1, replay.capacity]"));
  RMARL_RETURN_IF_ERROR(Require(a.hidden_units() >= 1 && a.hidden_units() <= 65536,
                                "algorithm.hidden_units", a.hidden_units(), "in [1, 65536]"));
  RMARL_RETURN_IF_ERROR(Require(Finite(a.grad_clip_norm()) && a.grad_clip_norm() > 0,
                                "algorithm.grad_clip_norm", a.grad_clip_norm(), "> 0"));
  RMARL_RETURN_IF_ERROR(Require(a.grad_clip() != v1::GRAD_CLIP_UNSPECIFIED, "algorithm.grad_clip",
                                v1::GradClip_Name(a.grad_clip()), "PER_TENSOR or GLOBAL_NORM"));
  RMARL_RETURN_IF_ERROR(Require(Finite(a.actor_reg()) && a.actor_reg() >= 0, "algorithm.actor_reg",
                                a.actor_reg(), ">= 0"));
  RMARL_RETURN_IF_ERROR(Require(a.update_every_env_steps() >= 1, "algorithm.update_every_env_steps",
                                a.update_every_env_steps(), ">= 1"));
  RMARL_RETURN_IF_ERROR(Require(a.learning_starts() >= a.batch_size(), "algorithm.learning_starts",
                                a.learning_starts(), ">= algorithm.batch_size"));
  RMARL_RETURN_IF_ERROR(
      Require(a.m3ddpg_adv_eps() >= 0, "algorithm.m3ddpg_adv_eps", a.m3ddpg_adv_eps(), ">= 0"));
  RMARL_RETURN_IF_ERROR(Require(a.m3ddpg_adv_eps_s() >= 0, "algorithm.m3ddpg_adv_eps_s",
                                a.m3ddpg_adv_eps_s(), ">= 0"));
  const v1::ExplorationConfig& x = a.exploration();
  RMARL_RETURN_IF_ERROR(Require(Finite(x.noise_scale()) && x.noise_scale() >= 0,
                                "algorithm.exploration.noise_scale", x.noise_scale(),
                                "finite and >= 0"));
  RMARL_RETURN_IF_ERROR(Require(Finite(x.final_noise_scale()) && x.final_noise_scale() >= 0,
                                "algorithm.exploration.final_noise_scale", x.final_noise_scale(),
                                "finite and >= 0"));
  RMARL_RETURN_IF_ERROR(Require(x.decay_env_steps() >= 0, "algorithm.exploration.decay_env_steps",
                                x.decay_env_steps(), ">= 0"));
  RMARL_RETURN_IF_ERROR(Require(v1::OracleTeam_IsValid(a.oracle_team()), "algorithm.oracle_team",
                                static_cast<int>(a.oracle_team()),
                                "ORACLE_BOTH, ORACLE_AGENTS or ORACLE_ADVERSARIES"));
  if (a.oracle_team() != v1::ORACLE_BOTH && !a.oracle_true_reward()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "algorithm.oracle_team: ", v1::OracleTeam_Name(a.oracle_team()),
        " needs algorithm.oracle_true_reward: true (without it every reward stays noisy)"));
  }
  return ValidateRemedies(a);
}

absl::Status ValidateReplay(const v1::ReplayConfig& r, const v1::RateLimiterConfig& l,
                            int64_t round_samples) {
  RMARL_RETURN_IF_ERROR(Require(r.capacity() >= 1 && r.capacity() <= (int64_t{1} << 32),
                                "replay.capacity", r.capacity(), "in [1, 2^32]"));
  RMARL_RETURN_IF_ERROR(Require(Finite(l.samples_per_insert()) && l.samples_per_insert() > 0,
                                "replay.rate_limiter.samples_per_insert", l.samples_per_insert(),
                                "finite and > 0 (or 0 in the file: the reference schedule)"));
  RMARL_RETURN_IF_ERROR(Require(
      l.min_size_to_sample() >= 1 && l.min_size_to_sample() <= r.capacity(),
      "replay.rate_limiter.min_size_to_sample", l.min_size_to_sample(), "in [1, replay.capacity]"));
  RMARL_RETURN_IF_ERROR(
      Require(l.timeout_ms() >= 1, "replay.rate_limiter.timeout_ms", l.timeout_ms(), ">= 1"));
  RMARL_RETURN_IF_ERROR(Require(
      r.max_chunk_transitions() >= 1 && r.max_chunk_transitions() <= r.capacity(),
      "replay.max_chunk_transitions", r.max_chunk_transitions(), "in [1, replay.capacity]"));
  // Both an insert of the largest chunk and a sample of one batch must stay possible, or the
  // limiter could block both sides forever.
  const double needed =
      (l.samples_per_insert() * r.max_chunk_transitions() + static_cast<double>(round_samples)) / 2;
  RMARL_RETURN_IF_ERROR(Require(Finite(l.error_buffer()) && l.error_buffer() >= needed,
                                "replay.rate_limiter.error_buffer", l.error_buffer(),
                                absl::StrCat(">= (samples_per_insert * max_chunk_transitions + "
                                             "agents * batch_size) / 2 = ",
                                             needed)
                                    .c_str()));
  RMARL_RETURN_IF_ERROR(Require(v1::ReplaySampler_IsValid(r.sampler()), "replay.sampler",
                                static_cast<int>(r.sampler()),
                                "SAMPLER_UNIFORM or SAMPLER_PRIORITIZED"));
  if (r.sampler() == v1::SAMPLER_PRIORITIZED) {
    RMARL_RETURN_IF_ERROR(Require(r.priority_exponent() > 0 && r.priority_exponent() <= 1,
                                  "replay.priority_exponent", r.priority_exponent(),
                                  "in (0, 1] with replay.sampler = SAMPLER_PRIORITIZED"));
  }
  return Require(r.checkpoint_interval_s() >= 0, "replay.checkpoint_interval_s",
                 r.checkpoint_interval_s(), ">= 0");
}

absl::Status ValidateProcesses(const v1::ExperimentConfig& c) {
  const v1::ActorsConfig& a = c.actors();
  RMARL_RETURN_IF_ERROR(Require(a.num_actors() >= 1, "actors.num_actors", a.num_actors(), ">= 1"));
  RMARL_RETURN_IF_ERROR(Require(a.envs_per_actor() >= 1 && a.envs_per_actor() <= 65536,
                                "actors.envs_per_actor", a.envs_per_actor(), "in [1, 65536]"));
  RMARL_RETURN_IF_ERROR(Require(
      a.chunk_transitions() >= 1 && a.chunk_transitions() <= c.replay().max_chunk_transitions(),
      "actors.chunk_transitions", a.chunk_transitions(), "in [1, replay.max_chunk_transitions]"));
  RMARL_RETURN_IF_ERROR(Require(a.max_unacked_chunks() >= 1, "actors.max_unacked_chunks",
                                a.max_unacked_chunks(), ">= 1"));
  const v1::LearnerConfig& l = c.learner();
  RMARL_RETURN_IF_ERROR(Require(l.publish_every_updates() >= 1, "learner.publish_every_updates",
                                l.publish_every_updates(), ">= 1"));
  RMARL_RETURN_IF_ERROR(Require(l.checkpoint_every_updates() >= 1,
                                "learner.checkpoint_every_updates", l.checkpoint_every_updates(),
                                ">= 1"));
  RMARL_RETURN_IF_ERROR(
      Require(l.max_env_steps() >= 1, "learner.max_env_steps", l.max_env_steps(), ">= 1"));
  RMARL_RETURN_IF_ERROR(
      Require(l.actor_timeout_s() >= 1, "learner.actor_timeout_s", l.actor_timeout_s(), ">= 1"));
  RMARL_RETURN_IF_ERROR(
      Require(l.threads() >= 0 && l.threads() <= 1024, "learner.threads", l.threads(),
              "in [0, 1024] (0: the machine's cores)"));
  for (const auto& [name, addr] : {std::pair{"addresses.replay", c.addresses().replay()},
                                   std::pair{"addresses.learner", c.addresses().learner()}}) {
    RMARL_RETURN_IF_ERROR(Require(addr.rfind(':') != std::string::npos && addr.back() != ':', name,
                                  absl::StrCat("'", addr, "'"), "host:port"));
  }
  return Require(!c.checkpoint().dir().empty(), "checkpoint.dir", "''", "a directory");
}

}  // namespace

absl::StatusOr<v1::AlgorithmConfig> AlgorithmPreset(const std::string& name) {
  v1::AlgorithmConfig a;
  a.set_gamma(0.95);
  a.set_tau(0.01);
  a.set_batch_size(1024);
  a.set_hidden_units(64);
  a.set_grad_clip_norm(0.5);
  a.set_actor_reg(1e-3);
  a.set_update_every_env_steps(100);
  a.set_m3ddpg_adv_eps(1e-3);
  a.set_m3ddpg_adv_eps_s(1e-5);
  a.set_nature_form(v1::MODEL_BOX);
  a.mutable_exploration()->set_noise_scale(0.1);  // TD3's N(0, 0.1) (Fujimoto et al. 2018).
  if (name == "openai-tf" || name.empty()) {
    a.set_preset("openai-tf");
    a.set_lr_actor(1e-2);
    a.set_lr_critic(1e-2);
    a.set_lr_nature(1e-2);
    a.set_grad_clip(v1::PER_TENSOR);
    a.set_learning_starts(1024 * 25);
    return a;
  }
  if (name == "robust-marl-pytorch") {
    a.set_preset(name);
    a.set_lr_actor(1e-4);
    a.set_lr_critic(1e-3);
    a.set_lr_nature(1e-4);
    a.set_grad_clip(v1::GLOBAL_NORM);
    a.set_learning_starts(1024);  // No warm-up beyond one batch in that code.
    a.set_target_init_copy(true);
    a.set_train_with_softmax_actions(true);
    return a;
  }
  return absl::InvalidArgumentError(absl::StrCat("algorithm.preset: unknown preset '", name,
                                                 "' (openai-tf, robust-marl-pytorch)"));
}

v1::LimitsConfig DefaultLimits() {
  v1::LimitsConfig l;
  l.set_max_sample_rows(16'384);
  l.set_max_sample_bytes(int64_t{32} << 20);
  l.set_max_timeout_ms(60'000);
  l.set_max_streams_per_method(64);
  l.set_max_inflight_bytes(int64_t{1} << 30);
  l.set_max_message_bytes(int64_t{64} << 20);
  l.set_max_episodes_per_report(1'000);
  l.set_max_tracked_actors(1'024);
  l.set_max_sequence_gap(1'000'000);
  l.set_stream_idle_timeout_s(300);
  l.set_max_abs_value(1e6);
  l.set_max_bad_updates(10);
  l.set_rpc_deadline_ms(30'000);
  l.set_keepalive_time_ms(10'000);
  l.set_keepalive_timeout_ms(10'000);
  l.set_stall_timeout_s(120);
  l.set_max_replay_actors(100'000);
  l.set_replay_actor_expiry_s(3'600);
  l.set_max_streams_per_caller(4);
  l.set_max_stream_lifetime_s(3'600);
  l.set_max_server_threads(512);
  return l;
}

namespace {
// Sets every zero field of `limits` to its default: proto3's MergeFrom copies only the
// fields that are not zero, so those of `limits` win.
void FillAbsentLimits(v1::LimitsConfig* limits) {
  v1::LimitsConfig merged = DefaultLimits();
  merged.MergeFrom(*limits);
  *limits = std::move(merged);
}
}  // namespace

v1::ExperimentConfig DefaultExperimentConfig() {
  v1::ExperimentConfig c;
  c.set_run_name("default");
  c.set_seed(1);
  c.mutable_env()->set_scenario("simple_spread");
  c.mutable_env()->set_episode_limit(25);
  c.mutable_env()->mutable_reward_uncertainty()->set_lambda(1.0);
  c.mutable_env()->mutable_reward_uncertainty()->set_kappa(2.0);
  *c.mutable_algorithm() = *AlgorithmPreset("openai-tf");
  c.mutable_algorithm()->set_agents(v1::RMADDPG);
  c.mutable_algorithm()->set_adversaries(v1::RMADDPG);
  v1::ReplayConfig* r = c.mutable_replay();
  r->set_capacity(1'000'000);
  r->set_max_chunk_transitions(4096);
  r->set_checkpoint_interval_s(300);
  r->set_sampler(v1::SAMPLER_UNIFORM);
  r->set_priority_exponent(0.6);
  v1::RateLimiterConfig* l = r->mutable_rate_limiter();
  // 0 = the reference schedule: one update round (a batch of 1024 per agent) per 100 env steps,
  // i.e. agents * 10.24 samples per insert, and an error buffer derived from it.
  l->set_samples_per_insert(0);
  l->set_min_size_to_sample(1024 * 25);
  l->set_error_buffer(0);
  l->set_timeout_ms(10'000);
  c.mutable_actors()->set_num_actors(2);
  c.mutable_actors()->set_envs_per_actor(64);
  c.mutable_actors()->set_chunk_transitions(640);
  c.mutable_actors()->set_max_unacked_chunks(16);
  c.mutable_learner()->set_publish_every_updates(10);
  c.mutable_learner()->set_checkpoint_every_updates(1000);
  c.mutable_learner()->set_max_env_steps(60'000 * 25);
  c.mutable_learner()->set_actor_timeout_s(30);
  c.mutable_addresses()->set_replay("127.0.0.1:50051");
  c.mutable_addresses()->set_learner("127.0.0.1:50052");
  c.mutable_checkpoint()->set_dir("runs/default/checkpoints");
  *c.mutable_limits() = DefaultLimits();
  return c;
}

absl::Status ApplyOverride(const std::string& assignment, v1::ExperimentConfig* config) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("override '", assignment, "': expected field.path=value"));
  }
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  Message* msg = config;
  const std::vector<std::string> parts = absl::StrSplit(path, '.');
  for (size_t i = 0; i < parts.size(); ++i) {
    const Descriptor* d = msg->GetDescriptor();
    const FieldDescriptor* f = d->FindFieldByName(parts[i]);
    if (f == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("override ", path, ": ", d->full_name(), " has no field '", parts[i], "'"));
    }
    if (f->is_repeated()) {
      return absl::InvalidArgumentError(
          absl::StrCat("override ", path, ": repeated fields cannot be overridden"));
    }
    const bool last = i + 1 == parts.size();
    if (f->type() == FieldDescriptor::TYPE_MESSAGE) {
      if (last) {
        return absl::InvalidArgumentError(
            absl::StrCat("override ", path, ": is a message; name one of its fields"));
      }
      msg = msg->GetReflection()->MutableMessage(msg, f);
      continue;
    }
    if (!last) {
      return absl::InvalidArgumentError(
          absl::StrCat("override ", path, ": '", parts[i], "' is not a message"));
    }
    const std::string text = f->type() == FieldDescriptor::TYPE_STRING
                                 ? absl::StrCat("\"", absl::CEscape(value), "\"")
                                 : value;
    if (!TextFormat::ParseFieldValueFromString(text, f, msg)) {
      return absl::InvalidArgumentError(
          absl::StrCat("override ", path, ": '", value, "' is not a valid ", f->type_name()));
    }
  }
  return absl::OkStatus();
}

int NumAgents(const v1::ExperimentConfig& c) {
  absl::StatusOr<envs::ScenarioInfo> info = GameInfoFor(c.env());
  return info.ok() ? std::max(1, info->num_agents()) : 1;
}

int CriticStepsPerUpdate(const v1::AlgorithmConfig& a) {
  return a.has_critic_steps_per_update() ? a.critic_steps_per_update() : 1;
}

int PolicyDelay(const v1::AlgorithmConfig& a) {
  return a.has_policy_delay() ? a.policy_delay() : 1;
}

double TargetSmoothingClip(const v1::AlgorithmConfig& a) {
  return a.has_target_smoothing_clip() ? a.target_smoothing_clip() : 0.5;
}

int RoundBatches(const v1::ExperimentConfig& c) {
  return NumAgents(c) * std::max(1, CriticStepsPerUpdate(c.algorithm()));
}

v1::RateLimiterConfig EffectiveRateLimiter(const v1::ExperimentConfig& c) {
  v1::RateLimiterConfig l = c.replay().rate_limiter();
  const double round = static_cast<double>(RoundBatches(c)) * c.algorithm().batch_size();
  if (l.samples_per_insert() == 0 && c.algorithm().update_every_env_steps() > 0) {
    l.set_samples_per_insert(round / c.algorithm().update_every_env_steps());
  }
  if (l.error_buffer() == 0) {
    // Twice the least that keeps both sides unblockable, and at least 25 rounds of drift.
    l.set_error_buffer(
        std::max(l.samples_per_insert() * c.replay().max_chunk_transitions() + round, 25 * round));
  }
  return l;
}

absl::Status ValidateLimits(const v1::LimitsConfig& l, const v1::RateLimiterConfig& limiter) {
  for (const auto& [name, v] : {std::pair{"limits.max_sample_rows", l.max_sample_rows()},
                                std::pair{"limits.max_sample_bytes", l.max_sample_bytes()},
                                std::pair{"limits.max_timeout_ms", l.max_timeout_ms()},
                                std::pair{"limits.max_inflight_bytes", l.max_inflight_bytes()},
                                std::pair{"limits.max_message_bytes", l.max_message_bytes()},
                                std::pair{"limits.stream_idle_timeout_s",
                                          l.stream_idle_timeout_s()},
                                std::pair{"limits.rpc_deadline_ms", l.rpc_deadline_ms()},
                                std::pair{"limits.keepalive_time_ms", l.keepalive_time_ms()},
                                std::pair{"limits.keepalive_timeout_ms", l.keepalive_timeout_ms()},
                                std::pair{"limits.stall_timeout_s", l.stall_timeout_s()},
                                std::pair{"limits.max_replay_actors", l.max_replay_actors()},
                                std::pair{"limits.replay_actor_expiry_s",
                                          l.replay_actor_expiry_s()},
                                std::pair{"limits.max_stream_lifetime_s",
                                          l.max_stream_lifetime_s()}}) {
    RMARL_RETURN_IF_ERROR(Require(v >= 1, name, v, ">= 1"));
  }
  for (const auto& [name, v] :
       {std::pair{"limits.max_streams_per_method", l.max_streams_per_method()},
        std::pair{"limits.max_episodes_per_report", l.max_episodes_per_report()},
        std::pair{"limits.max_tracked_actors", l.max_tracked_actors()},
        std::pair{"limits.max_bad_updates", l.max_bad_updates()},
        std::pair{"limits.max_streams_per_caller", l.max_streams_per_caller()}}) {
    RMARL_RETURN_IF_ERROR(Require(v >= 1, name, v, ">= 1"));
  }
  // Every stream holds a server thread: the quota must leave room for all of them.
  RMARL_RETURN_IF_ERROR(Require(
      l.max_server_threads() >= int64_t{3} * l.max_streams_per_method() + 16,
      "limits.max_server_threads", l.max_server_threads(),
      ">= 3 x limits.max_streams_per_method + 16 (a thread per open stream, and room for calls)"));
  RMARL_RETURN_IF_ERROR(Require(l.max_message_bytes() <= (int64_t{1} << 31) - 1,
                                "limits.max_message_bytes", l.max_message_bytes(),
                                "< 2 GiB (gRPC's int limit)"));
  RMARL_RETURN_IF_ERROR(Require(l.max_sample_bytes() < l.max_message_bytes(),
                                "limits.max_sample_bytes", l.max_sample_bytes(),
                                "below limits.max_message_bytes (a batch is one message)"));
  RMARL_RETURN_IF_ERROR(Require(l.max_sequence_gap() >= 1, "limits.max_sequence_gap",
                                l.max_sequence_gap(), ">= 1"));
  RMARL_RETURN_IF_ERROR(Require(Finite(l.max_abs_value()) && l.max_abs_value() > 0,
                                "limits.max_abs_value", l.max_abs_value(), "finite and > 0"));
  return Require(limiter.timeout_ms() <= l.max_timeout_ms(), "replay.rate_limiter.timeout_ms",
                 limiter.timeout_ms(), "<= limits.max_timeout_ms");
}

absl::Status ValidateExperimentConfig(const v1::ExperimentConfig& c) {
  RMARL_RETURN_IF_ERROR(ValidateEnv(c.env()));
  RMARL_RETURN_IF_ERROR(ValidateLimits(c.limits(), c.replay().rate_limiter()));
  // The replay's derived rate limiter needs a sane batch size and update cadence.
  if (c.algorithm().batch_size() < 1 || c.algorithm().update_every_env_steps() < 1) {
    RMARL_RETURN_IF_ERROR(ValidateAlgorithm(c.algorithm(), c.replay().capacity()));
  }
  const int64_t round_rows = static_cast<int64_t>(RoundBatches(c)) * c.algorithm().batch_size();
  RMARL_RETURN_IF_ERROR(ValidateReplay(c.replay(), EffectiveRateLimiter(c), round_rows));
  RMARL_RETURN_IF_ERROR(ValidateAlgorithm(c.algorithm(), c.replay().capacity()));
  if (CriticStepsPerUpdate(c.algorithm()) > 1) {  // One Sample call draws the whole round.
    RMARL_RETURN_IF_ERROR(Require(round_rows <= c.limits().max_sample_rows(),
                                  "algorithm.critic_steps_per_update",
                                  CriticStepsPerUpdate(c.algorithm()),
                                  "such that critic_steps_per_update x agents x batch_size <= "
                                  "limits.max_sample_rows (one round is one Sample call)"));
  }
  RMARL_RETURN_IF_ERROR(ValidateNature(
      c.algorithm(), c.env().reward_uncertainty().kappa() * c.env().reward_uncertainty().lambda()));
  const bool uses_nature =
      c.algorithm().agents() == v1::RMADDPG || c.algorithm().adversaries() == v1::RMADDPG;
  if (uses_nature && c.algorithm().nature_form() == v1::MODEL_BALL &&
      c.env().action_space() == v1::CONTINUOUS) {
    return absl::InvalidArgumentError(
        "algorithm.nature_form: MODEL_BALL weighs joint actions by the actors' categorical "
        "policies and needs env.action_space DISCRETE; use MODEL_BOX, SAMPLE_BOX or PENALIZED");
  }
  return ValidateProcesses(c);
}

absl::StatusOr<v1::ExperimentConfig> ParseExperimentConfig(
    const std::string& text, const std::vector<std::string>& overrides,
    const std::string& source_name) {
  // First pass: which preset does the file (or an override) ask for?
  v1::ExperimentConfig probe;
  RMARL_RETURN_IF_ERROR(MergeText(text, source_name, &probe));
  for (const std::string& o : overrides) RMARL_RETURN_IF_ERROR(ApplyOverride(o, &probe));
  v1::ExperimentConfig config = DefaultExperimentConfig();
  const v1::Algorithm agents = config.algorithm().agents();
  const v1::Algorithm adversaries = config.algorithm().adversaries();
  RMARL_ASSIGN_OR_RETURN(*config.mutable_algorithm(), AlgorithmPreset(probe.algorithm().preset()));
  config.mutable_algorithm()->set_agents(agents);
  config.mutable_algorithm()->set_adversaries(adversaries);
  // Second pass: the file and the overrides over the defaults and the preset.
  RMARL_RETURN_IF_ERROR(MergeText(text, source_name, &config));
  for (const std::string& o : overrides) RMARL_RETURN_IF_ERROR(ApplyOverride(o, &config));
  RMARL_RETURN_IF_ERROR(ValidateExperimentConfig(config));
  return config;
}

absl::StatusOr<v1::ExperimentConfig> LoadExperimentConfig(
    const std::string& path, const std::vector<std::string>& overrides) {
  absl::StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) return absl::NotFoundError(absl::StrCat("--config: cannot read '", path, "'"));
  return ParseExperimentConfig(*text, overrides, path);
}

absl::StatusOr<v1::ExperimentConfig> LoadExperimentConfigOrDefaults(
    const std::string& path, const std::vector<std::string>& overrides) {
  return path.empty() ? ParseExperimentConfig("", overrides, "defaults")
                      : LoadExperimentConfig(path, overrides);
}

absl::StatusOr<v1::ExperimentConfig> InitLoggingAndLoadConfig(
    const std::string& log_level, const std::string& config_path,
    const std::vector<std::string>& overrides) {
  if (absl::Status s = InitLogging(log_level); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--log_level: ", s.message()));
  }
  return LoadExperimentConfigOrDefaults(config_path, overrides);
}

absl::StatusOr<v1::ExperimentConfig> ParseCompleteExperimentConfig(const std::string& text,
                                                                   const std::string& source) {
  v1::ExperimentConfig config;  // No defaults: the file holds every non-zero value.
  RMARL_RETURN_IF_ERROR(MergeText(text, source, &config));
  // Limits are the service's, not the experiment's: a run directory written before a limit
  // existed gets its default. Zero is no limit's valid value, so an absent field is one.
  FillAbsentLimits(config.mutable_limits());
  RMARL_RETURN_IF_ERROR(ValidateExperimentConfig(config));
  return config;
}

absl::StatusOr<v1::ExperimentConfig> LoadCompleteExperimentConfig(const std::string& path) {
  RMARL_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path));
  return ParseCompleteExperimentConfig(text, path);
}

envs::EnvOptions EnvOptionsFor(const v1::ExperimentConfig& c) {
  envs::EnvOptions o;
  o.episode_limit = c.env().episode_limit();
  o.reward_uncertainty.lambda = c.env().reward_uncertainty().lambda();
  o.reward_uncertainty.kappa = c.env().reward_uncertainty().kappa();
  o.continuous_actions = c.env().action_space() == v1::CONTINUOUS;
  o.reward_uncertainty.noise_before_shared_sum =
      c.env().reward_uncertainty().placement() == v1::BEFORE_SHARED_SUM;
  return o;
}

v1::Schema SchemaOf(const envs::ScenarioInfo& info, v1::ActionSpace action_space) {
  v1::Schema s;
  s.set_scenario(info.name);
  for (const envs::AgentInfo& a : info.agents) {
    v1::AgentSchema* agent = s.add_agents();
    agent->set_obs_dim(a.obs_dim);
    agent->set_action_dim(a.action_dim);
    agent->set_action_space(action_space);
  }
  return s;
}

absl::StatusOr<envs::ScenarioInfo> GameInfoFor(const v1::EnvConfig& env) {
  if (env.external().agents_size() == 0) {
    absl::StatusOr<std::unique_ptr<envs::Scenario>> s = envs::CreateScenario(env.scenario());
    if (!s.ok()) return absl::InvalidArgumentError(absl::StrCat("env.", s.status().message()));
    return (*s)->info();
  }
  envs::ScenarioInfo info;
  info.name = env.scenario();
  info.paper_name = env.scenario();
  info.shared_reward = env.external().shared_reward();
  for (const v1::ExternalAgentConfig& a : env.external().agents()) {
    envs::AgentInfo agent;
    agent.name = a.name();
    agent.adversary = a.adversary();
    agent.obs_dim = a.obs_dim();
    agent.action_dim = a.action_dim();
    agent.action_parts = {{envs::ActionPart::Kind::kMove, a.action_dim(), 0}};
    info.agents.push_back(std::move(agent));
  }
  return info;
}

bool IsExternalGame(const v1::ExperimentConfig& config) {
  return config.env().external().agents_size() > 0;
}

absl::StatusOr<v1::Schema> SchemaFor(const v1::ExperimentConfig& config) {
  RMARL_ASSIGN_OR_RETURN(const envs::ScenarioInfo info, GameInfoFor(config.env()));
  v1::Schema schema = SchemaOf(info, config.env().action_space());
  for (int i = 0; i < config.env().external().agents_size(); ++i) {
    schema.mutable_agents(i)->set_action_space(config.env().external().agents(i).action_space());
  }
  return schema;
}

bool StoresTrueReward(const v1::AlgorithmConfig& a, bool adversary) {
  if (!a.oracle_true_reward()) return false;
  switch (a.oracle_team()) {
    case v1::ORACLE_AGENTS:
      return !adversary;
    case v1::ORACLE_ADVERSARIES:
      return adversary;
    default:
      return true;
  }
}

double NatureRho(const v1::ExperimentConfig& c) {
  return c.algorithm().has_nature_rho()
             ? c.algorithm().nature_rho()
             : c.env().reward_uncertainty().kappa() * c.env().reward_uncertainty().lambda();
}

std::string ApplyMachineDefaults(int cores, v1::ExperimentConfig* config) {
  v1::LearnerConfig* l = config->mutable_learner();
  const bool chosen = !l->has_parallel_agents();
  if (chosen) l->set_parallel_agents(cores >= 2);
  const std::string why =
      chosen ? absl::StrCat(" (unset in the config; the machine has ", cores, " cores)") : "";
  if (!l->parallel_agents()) {
    return absl::StrCat("update rounds: sequential, the reference order", why);
  }
  const int threads = l->threads() > 0 ? l->threads() : cores;
  return absl::StrCat("update rounds: agent-parallel on up to ", threads,
                      " threads, Jacobi order", why,
                      "; learner.parallel_agents=false restores the reference order");
}

std::string ConfigToText(const v1::ExperimentConfig& config) {
  std::string out;
  TextFormat::PrintToString(config, &out);
  return out;
}

}  // namespace rmarl
