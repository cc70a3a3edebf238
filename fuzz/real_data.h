// Real transitions for seed corpora: a game of this engine played with random actions,
// staged by the actor's own ChunkBuilder, so seeds are the messages actors really send.
#ifndef RMARL_FUZZ_REAL_DATA_H_
#define RMARL_FUZZ_REAL_DATA_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/types/span.h"
#include "base/rng.h"
#include "codec/chunk_builder.h"
#include "config/config.h"
#include "envs/vector_env.h"
#include "rmarl/v1/transition.pb.h"

namespace rmarl::fuzz {

// `chunks` chunks of `steps` steps of `games` lock-stepped games of `scenario`, numbered
// 0, 1, ... for actor `actor_id`, incarnation 1.
inline std::vector<v1::TransitionChunk> RealChunks(const std::string& scenario, int games,
                                                   int steps, int chunks, uint64_t seed,
                                                   uint64_t actor_id = 7) {
  std::unique_ptr<envs::VectorEnv> vec = *envs::VectorEnv::Create(scenario, games, seed);
  const int n = vec->num_agents();
  const v1::Schema schema = SchemaOf(vec->info());
  ChunkBuilder builder(schema, games);
  Rng rng(seed);
  std::vector<std::vector<float>> obs(n), actions(n);
  std::vector<float> done(games), time_limit(games);
  std::vector<v1::TransitionChunk> out;
  for (int c = 0; c < chunks; ++c) {
    for (int t = 0; t < steps; ++t) {
      std::vector<absl::Span<const float>> spans;
      for (int i = 0; i < n; ++i) {
        obs[i].assign(vec->obs(i).begin(), vec->obs(i).end());
        actions[i].resize(static_cast<size_t>(games) * 5);
        for (float& a : actions[i]) a = static_cast<float>(rng.Uniform());
        spans.emplace_back(actions[i]);
      }
      (void)vec->Step(spans);
      StepColumns step(n);
      for (int i = 0; i < n; ++i) {
        step.obs[i] = obs[i].data();
        step.action[i] = actions[i].data();
        step.reward[i] = vec->noisy_rewards(i).data();
        step.next_obs[i] = vec->next_obs(i).data();
      }
      for (int e = 0; e < games; ++e) {
        done[e] = vec->dones()[e];
        time_limit[e] = vec->time_limits()[e];
      }
      step.done = done.data();
      step.time_limit = time_limit.data();
      builder.AppendStep(step);
    }
    v1::TransitionChunk chunk = builder.Take(/*policy_version=*/1);
    chunk.set_actor_id(actor_id);
    chunk.set_incarnation(1);
    chunk.set_sequence(static_cast<uint64_t>(c));
    out.push_back(std::move(chunk));
  }
  return out;
}

}  // namespace rmarl::fuzz

#endif  // RMARL_FUZZ_REAL_DATA_H_
