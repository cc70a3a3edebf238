#include "envs/env.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "absl/strings/str_cat.h"

namespace rmarl::envs {

// Stream ids of the two random streams every Env derives from its seed.
constexpr uint64_t kResetStream = 1;
constexpr uint64_t kNoiseStream = 2;

absl::Status EnvOptions::Validate() const {
  if (episode_limit < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("episode_limit: must be >= 1, got ", episode_limit));
  }
  return reward_uncertainty.Validate();
}

absl::StatusOr<std::unique_ptr<Env>> Env::Create(std::string_view scenario,
                                                 const EnvOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  absl::StatusOr<std::unique_ptr<Scenario>> made = CreateScenario(scenario);
  if (!made.ok()) return made.status();
  auto env = std::unique_ptr<Env>(new Env(*std::move(made), options));
  env->Reset(/*seed=*/0);
  return env;
}

Env::Env(std::unique_ptr<Scenario> scenario, const EnvOptions& options)
    : scenario_(std::move(scenario)),
      options_(options),
      uncertainty_(options.reward_uncertainty),
      world_(scenario_->MakeWorld()) {
  const int n = num_agents();
  if (n < 1 || n > kMaxAgents) std::abort();  // A scenario definition error, not input.
  for (const AgentInfo& a : info().agents) {
    Decode d;
    d.width = a.action_dim;
    for (const ActionPart& p : a.action_parts) {
      if (p.kind == ActionPart::Kind::kMove) {
        d.move = p.offset;
      } else {
        d.comm = p.offset;
        d.comm_dim = p.dim;
      }
    }
    decode_.push_back(d);
  }
  individual_.assign(n, 0.0);
  rewards_.assign(n, 0.0);
  noisy_.assign(n, 0.0);
}

void Env::Reset(uint64_t seed) {
  reset_rng_.Seed(seed, kResetStream);
  noise_rng_.Seed(seed, kNoiseStream);
  Reset();
}

void Env::Reset() {
  scenario_->ResetWorld(reset_rng_, &world_);
  StartEpisode();
}

void Env::StartEpisode() {
  scenario_->Derive(&world_);
  const int n = num_agents();
  episode_.steps = 0;
  episode_.true_return.assign(n, 0.0);
  episode_.noisy_return.assign(n, 0.0);
  episode_.metrics.assign(info().metric_names.size(), 0.0);
  std::fill(individual_.begin(), individual_.end(), 0.0);
  std::fill(rewards_.begin(), rewards_.end(), 0.0);
  std::fill(noisy_.begin(), noisy_.end(), 0.0);
}

absl::Status Env::LoadState(const WorldState& state) {
  if (static_cast<int>(state.agents.size()) != num_agents()) {
    return absl::InvalidArgumentError(absl::StrCat("state.agents: ", info().name, " has ",
                                                   num_agents(), " agents, got ",
                                                   state.agents.size()));
  }
  if (static_cast<int>(state.landmarks.size()) != info().num_landmarks) {
    return absl::InvalidArgumentError(absl::StrCat("state.landmarks: ", info().name, " has ",
                                                   info().num_landmarks, " landmarks, got ",
                                                   state.landmarks.size()));
  }
  const bool goal_ok =
      info().has_goal ? (state.goal >= 0 && state.goal < info().num_landmarks) : state.goal == -1;
  if (!goal_ok) {
    return absl::InvalidArgumentError(
        absl::StrCat("state.goal_landmark: ", info().name,
                     info().has_goal ? " needs a landmark index" : " has no goal (expected none)",
                     ", got ", state.goal));
  }
  const int dim_c = world_.dim_c();
  for (int i = 0; i < num_agents(); ++i) {
    const EntityState& a = state.agents[i];
    if (!a.comm.empty() && static_cast<int>(a.comm.size()) != dim_c) {
      return absl::InvalidArgumentError(absl::StrCat("state.agents[", i, "].c: ", info().name,
                                                     " has dim_c ", dim_c, ", got ",
                                                     a.comm.size(), " values"));
    }
    for (const int* g : {&a.priv.goal_a, &a.priv.goal_b}) {
      if (*g < -1 || *g >= world_.num_entities()) {
        return absl::InvalidArgumentError(
            absl::StrCat("state.agents[", i, "].", g == &a.priv.goal_a ? "goal_a" : "goal_b",
                         ": entity index out of range: ", *g));
      }
    }
  }
  world_.goal = state.goal;
  for (int e = 0; e < world_.num_entities(); ++e) {
    const bool is_agent = e < num_agents();
    const EntityState& s = is_agent ? state.agents[e] : state.landmarks[e - num_agents()];
    world_.pos[e] = s.pos;
    world_.vel[e] = s.vel;
    world_.color[e] = s.color;
    if (!is_agent) continue;
    for (int k = 0; k < dim_c; ++k) world_.comm(e)[k] = s.comm.empty() ? 0.0 : s.comm[k];
    world_.agent_private[e] = s.priv;
  }
  StartEpisode();
  return absl::OkStatus();
}

template <typename T>
absl::Status Env::ValidateActions(absl::Span<const T> joint) const {
  const size_t expected = static_cast<size_t>(info().joint_action_dim());
  if (joint.size() != expected) {
    std::string layout;
    for (const AgentInfo& a : info().agents) absl::StrAppend(&layout, layout.empty() ? "" : " + ", a.action_dim);
    return absl::InvalidArgumentError(absl::StrCat("actions: expected ", expected, " values (",
                                                   num_agents(), " agents: ", layout,
                                                   "), got ", joint.size()));
  }
  size_t j = 0;
  for (int i = 0; i < num_agents(); ++i) {
    for (int k = 0; k < info().agents[i].action_dim; ++k, ++j) {
      if (!std::isfinite(joint[j])) {
        return absl::InvalidArgumentError(absl::StrCat("actions: agent ", i, " index ", k,
                                                       " is ", static_cast<double>(joint[j])));
      }
      if (options_.continuous_actions && !(joint[j] >= 0 && joint[j] <= 1)) {
        return absl::InvalidArgumentError(
            absl::StrCat("actions: agent ", i, " index ", k, " is ",
                         static_cast<double>(joint[j]), ", outside the action box [0, 1]"));
      }
    }
  }
  return absl::OkStatus();
}
template absl::Status Env::ValidateActions(absl::Span<const double>) const;
template absl::Status Env::ValidateActions(absl::Span<const float>) const;

template <typename T>
absl::Status Env::CheckedStep(absl::Span<const T> joint) {
  if (time_limit_reached()) {
    return absl::FailedPreconditionError(absl::StrCat("step: the episode reached its limit of ",
                                                      options_.episode_limit, " steps; Reset()"));
  }
  if (absl::Status s = ValidateActions(joint); !s.ok()) return s;
  std::array<const T*, kMaxAgents> agent_actions;
  const T* next = joint.data();
  for (int i = 0; i < num_agents(); ++i) {
    agent_actions[i] = next;
    next += decode_[i].width;
  }
  DoStep(agent_actions.data());
  return absl::OkStatus();
}

absl::Status Env::Step(absl::Span<const double> joint) { return CheckedStep(joint); }
absl::Status Env::Step(absl::Span<const float> joint) { return CheckedStep(joint); }

template <typename T>
void Env::DoStep(const T* const* agent_actions) {
  const int n = num_agents();
  for (int i = 0; i < n; ++i) {
    const Decode& d = decode_[i];
    if (d.move >= 0) {
      const T* a = agent_actions[i] + d.move;
      // The difference is taken in T (float32 for MADDPG's actions), then widened.
      const double dx = static_cast<T>(a[1] - a[2]);
      const double dy = static_cast<T>(a[3] - a[4]);
      const double sensitivity = world_.spec[i].sensitivity;
      world_.action_u[i] = Vec2((0.0 + dx) * sensitivity, (0.0 + dy) * sensitivity);
    } else {
      world_.action_u[i] = Vec2::Zero();
    }
    if (d.comm >= 0) {
      const T* a = agent_actions[i] + d.comm;
      double* c = world_.action_c(i);
      for (int k = 0; k < d.comm_dim; ++k) c[k] = static_cast<double>(a[k]);
    }
  }
  world_.Step();
  scenario_->Derive(&world_);
  scenario_->IndividualRewards(world_, individual_.data());
  if (info().shared_reward) {
    double total = individual_[0];
    for (int i = 1; i < n; ++i) total += individual_[i];
    std::fill(rewards_.begin(), rewards_.end(), total);
  } else {
    std::copy(individual_.begin(), individual_.end(), rewards_.begin());
  }
  if (info().shared_reward && options_.reward_uncertainty.noise_before_shared_sum) {
    uncertainty_.Apply(individual_.data(), noisy_.data(), n, noise_rng_);
    double total = noisy_[0];
    for (int i = 1; i < n; ++i) total += noisy_[i];
    std::fill(noisy_.begin(), noisy_.end(), total);
  } else {
    uncertainty_.Apply(rewards_.data(), noisy_.data(), n, noise_rng_);
  }
  ++episode_.steps;
  for (int i = 0; i < n; ++i) {
    episode_.true_return[i] += rewards_[i];
    episode_.noisy_return[i] += noisy_[i];
  }
  if (options_.track_metrics) {
    scenario_->UpdateMetrics(world_, episode_.steps, episode_.metrics.data());
  }
}
template void Env::DoStep(const double* const*);
template void Env::DoStep(const float* const*);

void Env::Observe(int agent, double* out) const { scenario_->Observe(world_, agent, out); }

void Env::Observe(int agent, float* out) const { scenario_->Observe(world_, agent, out); }

}  // namespace rmarl::envs
