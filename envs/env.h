// Env: one particle game in play (the mutable "State" of OpenSpiel's Game/State split).
//
// Reset(seed) draws a deterministic episode: the initial state and every reward-noise draw
// depend only on the seed. Step validates the joint action (non-virtual interface: nothing
// is stepped unless every value is valid), decodes each agent's action vector part by part as
// MPE does for real action vectors (the 5-value movement part into a force, the
// communication part into the agent's message), steps the world, computes individual, shared and noisy rewards and updates the
// episode's returns and metrics. Episodes have no terminal states; after `episode_limit`
// steps the episode is over (time limit, not done) and Step fails until the next Reset.
//
// Not thread-safe; an Env is used by one thread at a time. It shares its Scenario (stateless)
// with nothing else.
#ifndef RMARL_ENVS_ENV_H_
#define RMARL_ENVS_ENV_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "envs/reward_uncertainty.h"
#include "base/rng.h"
#include "envs/scenario.h"
#include "envs/world.h"

namespace rmarl::envs {

inline constexpr int kMaxAgents = 16;  // Largest agent count a scenario may define.

struct EnvOptions {
  int episode_limit = 25;  // Steps per episode (MADDPG's max_episode_len), >= 1.
  RewardUncertaintyOptions reward_uncertainty;
  bool track_metrics = true;  // Update the scenario's episode metrics every step.
  // PettingZoo MPE's continuous_actions: every action value must lie in Box(0, 1) (Step
  // refuses others, naming agent and index). The decoding is the same either way: the
  // movement part's force from its 5 values, the communication part read as it is.
  bool continuous_actions = false;

  // InvalidArgument naming the field if any value is out of range.
  absl::Status Validate() const;
};

// Full dynamic state of a world, in entity order; used to replay reference trajectories.
struct EntityState {
  Vec2 pos = Vec2::Zero();
  Vec2 vel = Vec2::Zero();
  std::vector<double> comm;  // Agents only: dim_c values (empty reads as zeros).
  Color color{0.0, 0.0, 0.0, 0.0};
  AgentPrivate priv;  // Agents only: goals (entity indices) and key.
};
struct WorldState {
  int goal = -1;  // Goal landmark for scenarios with a goal, else -1.
  std::vector<EntityState> agents;
  std::vector<EntityState> landmarks;
};

// What an episode produced so far (complete once time_limit_reached()).
struct EpisodeSummary {
  int steps = 0;
  std::vector<double> true_return;   // Per agent, sum of true (shared where shared) rewards.
  std::vector<double> noisy_return;  // Per agent, sum of the rewards with model error.
  std::vector<double> metrics;       // ScenarioInfo::metric_names order.
};

class Env {
 public:
  // Returns InvalidArgument for an unknown scenario (listing the valid names) or bad options.
  static absl::StatusOr<std::unique_ptr<Env>> Create(std::string_view scenario,
                                                     const EnvOptions& options = {});

  const ScenarioInfo& info() const { return scenario_->info(); }
  const EnvOptions& options() const { return options_; }
  int num_agents() const { return info().num_agents(); }

  // Reseeds and starts a new episode. Two Envs reset with the same seed behave identically.
  void Reset(uint64_t seed);
  // Starts the next episode from the current random streams (as an auto-reset does).
  void Reset();

  // Overwrites the dynamic state (positions, velocities, communication, colors, goal) and
  // starts a new episode from it. For parity checks against reference trajectories and tests.
  // Returns InvalidArgument naming the field on wrong entity counts or goal.
  absl::Status LoadState(const WorldState& state);

  // Steps with `joint` = every agent's action vector in agent order (info().agents[i].
  // action_dim values each; joint_action_dim() in all). float input is decoded in float (as
  // MADDPG's float32 actions are), double in double. Returns InvalidArgument naming agent and
  // index for a wrong size or a NaN/inf value, and
  // FailedPrecondition once the episode has reached its limit; nothing is stepped then.
  absl::Status Step(absl::Span<const double> joint);
  absl::Status Step(absl::Span<const float> joint);

  // Checks a joint action without stepping (what Step checks first).
  template <typename T>
  absl::Status ValidateActions(absl::Span<const T> joint) const;

  // Observation of `agent` after the last step or reset (obs_dim values).
  void Observe(int agent, double* out) const;
  void Observe(int agent, float* out) const;

  // Rewards of the last step, per agent: individual, true (shared where the scenario shares),
  // and true plus model error.
  absl::Span<const double> individual_rewards() const { return individual_; }
  absl::Span<const double> rewards() const { return rewards_; }
  absl::Span<const double> noisy_rewards() const { return noisy_; }

  // The reference's benchmark_data of `agent` (info().agents[agent].benchmark_dim values).
  void Benchmark(int agent, double* out) const { scenario_->Benchmark(world_, agent, out); }

  int steps() const { return episode_.steps; }
  bool time_limit_reached() const { return episode_.steps >= options_.episode_limit; }
  const EpisodeSummary& episode() const { return episode_; }
  const World& world() const { return world_; }

 private:
  friend class VectorEnv;
  Env(std::unique_ptr<Scenario> scenario, const EnvOptions& options);

  // Steps with agent i's action vector at agent_actions[i]; the input is already valid.
  template <typename T>
  void DoStep(const T* const* agent_actions);
  template <typename T>
  absl::Status CheckedStep(absl::Span<const T> joint);
  void StartEpisode();

  // Each agent's decoding: where its movement part starts (-1: none), its comm part (-1).
  struct Decode {
    int move = -1, comm = -1, comm_dim = 0, width = 0;
  };
  std::unique_ptr<Scenario> scenario_;
  std::vector<Decode> decode_;
  EnvOptions options_;
  RewardUncertainty uncertainty_;
  World world_;
  Rng reset_rng_;
  Rng noise_rng_;
  std::vector<double> individual_, rewards_, noisy_;
  EpisodeSummary episode_;
};

}  // namespace rmarl::envs

#endif  // RMARL_ENVS_ENV_H_
