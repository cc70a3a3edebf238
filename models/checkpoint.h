// The algorithm checkpoint's layout, one place for the writer (MultiAgentDdpg) and the readers
// (its Load, rmarlctl eval): a LibTorch archive with "num_agents" and "updates" (int64
// scalars), "generator" (the noise generator's state) and, per agent i, "agent<i>.<network>"
// sub-archives (actor, critic, their targets, with twin critics critic2 and target_critic2,
// and R-MADDPG's reward_model / nature with targets) and "agent<i>.<optimizer>.<key>" tensors
// (actor_opt, critic_opt, critic2_opt, nature_opt, reward_opt).
#ifndef RMARL_MODELS_CHECKPOINT_H_
#define RMARL_MODELS_CHECKPOINT_H_

#include <torch/serialize/input-archive.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/networks.h"

namespace rmarl::models {

inline constexpr char kNumAgentsKey[] = "num_agents";
inline constexpr char kUpdatesKey[] = "updates";
inline constexpr char kGeneratorKey[] = "generator";

// "agent<i>.<name>": a network's sub-archive, or (with ".<key>") an optimizer tensor.
std::string AgentKey(int agent, std::string_view name);

// Reads the sub-archive `key` into `net`: into a scratch network first (an archive replaces
// tensors whatever their shape), every shape checked, then copied into net's flat buffers.
// InvalidArgument "<path>: tensor <key>.<param> has shape [..], this run needs [..]" on a
// mismatch. LibTorch's c10::Error (a missing key, a corrupt file) propagates to the caller.
absl::Status ReadNetwork(torch::serialize::InputArchive& archive, const std::string& key,
                         const std::string& path, MlpImpl& net);

// The int64 scalar at `key` (kNumAgentsKey, kUpdatesKey). Throws c10::Error like ReadNetwork.
int64_t ReadInt64(torch::serialize::InputArchive& archive, const std::string& key);

}  // namespace rmarl::models

#endif  // RMARL_MODELS_CHECKPOINT_H_
