#include "actor/game_batch.h"

#include <utility>

#include "envs/vector_env.h"

namespace rmarl::actor {
namespace {

class VectorEnvGames final : public GameBatch {
 public:
  explicit VectorEnvGames(std::unique_ptr<envs::VectorEnv> vec) : vec_(std::move(vec)) {}
  const envs::ScenarioInfo& info() const override { return vec_->info(); }
  int num_envs() const override { return vec_->num_envs(); }
  absl::Span<const float> obs(int agent) const override { return vec_->obs(agent); }
  absl::Status Step(absl::Span<const absl::Span<const float>> actions) override {
    return vec_->Step(actions);
  }
  absl::Span<const float> next_obs(int agent) const override { return vec_->next_obs(agent); }
  absl::Span<const float> rewards(int agent) const override { return vec_->rewards(agent); }
  absl::Span<const float> noisy_rewards(int agent) const override {
    return vec_->noisy_rewards(agent);
  }
  absl::Span<const uint8_t> dones() const override { return vec_->dones(); }
  absl::Span<const uint8_t> time_limits() const override { return vec_->time_limits(); }
  std::vector<envs::EpisodeSummary> TakeFinishedEpisodes() override {
    return vec_->TakeFinishedEpisodes();
  }

 private:
  std::unique_ptr<envs::VectorEnv> vec_;
};

}  // namespace

std::unique_ptr<GameBatch> WrapVectorEnv(std::unique_ptr<envs::VectorEnv> vec) {
  return std::make_unique<VectorEnvGames>(std::move(vec));
}

}  // namespace rmarl::actor
