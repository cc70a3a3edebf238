// GameBatch: the K games an actor loop steps together. The built-in particle games are an
// envs::VectorEnv (WrapVectorEnv); rmarl.Actor's Python games (PettingZoo's Parallel API) are
// another implementation, in the Python module. The loop reads the buffers after each Step
// exactly as VectorEnv lays them out: per agent, obs and next_obs [K, obs_dim] and rewards
// [K] float32; dones and time limits [K] as 0/1.
#ifndef RMARL_ACTOR_GAME_BATCH_H_
#define RMARL_ACTOR_GAME_BATCH_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "envs/env.h"
#include "envs/scenario.h"

namespace rmarl::envs {
class VectorEnv;
}  // namespace rmarl::envs

namespace rmarl::actor {

class GameBatch {
 public:
  virtual ~GameBatch() = default;
  virtual const envs::ScenarioInfo& info() const = 0;
  virtual int num_envs() const = 0;
  // The observation to act on next.
  virtual absl::Span<const float> obs(int agent) const = 0;
  // Steps every game with actions[i] ([K, action_dim_i]); on an error nothing is stored.
  virtual absl::Status Step(absl::Span<const absl::Span<const float>> actions) = 0;
  // After Step, agent i's action as played where it differs from the one given (a Discrete
  // agent of a Python game plays the one-hot vector of its sample's argmax); empty: as given.
  virtual absl::Span<const float> played(int agent) const {
    (void)agent;
    return {};
  }
  virtual absl::Span<const float> next_obs(int agent) const = 0;
  virtual absl::Span<const float> rewards(int agent) const = 0;        // True rewards.
  virtual absl::Span<const float> noisy_rewards(int agent) const = 0;  // With the model error.
  virtual absl::Span<const uint8_t> dones() const = 0;
  virtual absl::Span<const uint8_t> time_limits() const = 0;
  virtual std::vector<envs::EpisodeSummary> TakeFinishedEpisodes() = 0;
};

// The built-in games of a VectorEnv as a GameBatch.
std::unique_ptr<GameBatch> WrapVectorEnv(std::unique_ptr<envs::VectorEnv> vec);

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_GAME_BATCH_H_
