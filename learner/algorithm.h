// Algorithm: what the learner and the single-process trainer drive. Update takes one joint
// batch per agent (openai/maddpg draws an independent index set for each agent) or a single
// batch shared by all, and returns per-agent statistics measured before each step.
#ifndef RMARL_LEARNER_ALGORITHM_H_
#define RMARL_LEARNER_ALGORITHM_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "models/weights.h"
#include "learner/batch.h"
#include "learner/update_stats.h"

namespace rmarl::learner {

class Algorithm {
 public:
  virtual ~Algorithm() = default;

  // One update round of every agent, in agent order. batches.size() is 1 or num_agents.
  virtual UpdateStats Update(absl::Span<const Batch> batches) = 0;

  // The policies actors need, as "agent<i>.policy.<param>" tensors.
  virtual void ExportPolicies(models::NamedTensors* out) const = 0;

  // Full state: networks, targets, optimizers, counters, RNG; Save is atomic (temp + rename).
  // Load returns InvalidArgument naming a missing or mismatched tensor, leaving state unchanged.
  virtual absl::Status Save(const std::string& path) const = 0;
  virtual absl::Status Load(const std::string& path) = 0;

  virtual int64_t updates() const = 0;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_ALGORITHM_H_
