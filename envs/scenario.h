// Scenario: immutable description of one particle game (the "Game" of OpenSpiel's split).
//
// A scenario builds its World (entity specs), resets it from an Rng, and computes each
// agent's observation, individual reward, benchmark values and the per-episode metrics of the
// paper's tables, all as pure functions of the post-step world. Instances are stateless and
// therefore thread-compatible: one Scenario may serve any number of Envs concurrently.
// Scenarios are created by name through the registry (CreateScenario).
#ifndef RMARL_ENVS_SCENARIO_H_
#define RMARL_ENVS_SCENARIO_H_

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "base/rng.h"
#include "envs/world.h"

namespace rmarl::envs {

struct AgentInfo {
  std::string name;  // "agent i", as in the reference.
  bool adversary = false;
  int obs_dim = 0;
  int benchmark_dim = 0;  // Values Benchmark() writes for this agent (0: none).
};

struct ScenarioInfo {
  std::string name;               // Canonical MPE name, e.g. "simple_spread".
  std::string paper_name;         // The paper's name, e.g. "cooperative_navigation".
  std::vector<AgentInfo> agents;  // Adversaries first, as in MPE.
  int num_landmarks = 0;
  bool shared_reward = false;             // Every agent receives the sum of individual rewards.
  bool has_goal = false;                  // A goal landmark is drawn at reset.
  std::vector<std::string> metric_names;  // Episode metrics, see Scenario::UpdateMetrics.

  int num_agents() const { return static_cast<int>(agents.size()); }
  int num_adversaries() const;
  int max_obs_dim() const;
};

class Scenario {
 public:
  virtual ~Scenario() = default;

  const ScenarioInfo& info() const { return info_; }

  // A world with this scenario's entities, all state zero.
  virtual World MakeWorld() const = 0;

  // Draws a fresh initial state (reference reset ranges, goal choice, colors).
  virtual void ResetWorld(Rng& rng, World* world) const = 0;

  // Writes agent's observation (info().agents[agent].obs_dim values) to out. The float
  // version writes the double values rounded to float32 (for batched inference buffers).
  virtual void Observe(const World& world, int agent, double* out) const = 0;
  virtual void Observe(const World& world, int agent, float* out) const = 0;

  // Writes every agent's individual (unshared) reward to out[0..num_agents).
  virtual void IndividualRewards(const World& world, double* out) const = 0;

  // Writes the reference's benchmark_data values for agent (benchmark_dim of them).
  virtual void Benchmark(const World& world, int agent, double* out) const = 0;

  // Updates the episode metrics (metric_names order) after step `t` (1-based) of an episode;
  // `metrics` was zeroed at reset. Values are valid after every step: "current" metrics hold
  // the latest step's value (final-step value at episode end), counts accumulate, and
  // per-step means are running means.
  virtual void UpdateMetrics(const World& world, int t, double* metrics) const = 0;

 protected:
  explicit Scenario(ScenarioInfo info) : info_(std::move(info)) {}

 private:
  ScenarioInfo info_;
};

// Creates the scenario registered under `name` (MPE name or paper alias). Returns
// InvalidArgument listing the valid names if unknown.
absl::StatusOr<std::unique_ptr<Scenario>> CreateScenario(std::string_view name);

// Canonical names of all registered scenarios, sorted.
std::vector<std::string> RegisteredScenarios();

// Factories, one per scenario file.
std::unique_ptr<Scenario> MakeSimpleSpread();
std::unique_ptr<Scenario> MakeSimplePush();
std::unique_ptr<Scenario> MakeSimpleAdversary();
std::unique_ptr<Scenario> MakeSimpleTag();

}  // namespace rmarl::envs

#endif  // RMARL_ENVS_SCENARIO_H_
