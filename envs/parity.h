// Parity check: replays a reference trajectory through this engine and measures, per
// quantity, the largest absolute deviation and how many values are not bit-identical.
#ifndef RMARL_ENVS_PARITY_H_
#define RMARL_ENVS_PARITY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "envs/golden.h"

namespace rmarl::envs {

struct QuantityDeviation {
  std::string quantity;  // "p_pos", "p_vel", "c", "force", "observation", "reward", ...
  double max_abs = 0.0;
  int64_t values = 0;         // Values compared.
  int64_t not_identical = 0;  // Values whose bits differ (-0.0 == 0.0 counts as identical).
  std::string worst_at;       // Where max_abs occurred, e.g. "t=7 agent=2 index=3".
};

struct ParityReport {
  std::string scenario;
  int64_t seed = 0;
  int steps = 0;
  double tolerance = 0.0;
  std::vector<QuantityDeviation> quantities;
  bool passed = false;  // Every max_abs <= tolerance.
};

// Loads the initial state into a fresh Env of the file's scenario, feeds the recorded
// actions and compares every recorded quantity at every step. Returns InvalidArgument if the
// file's scenario is unknown or its static attributes (agent count, roles, sizes, masses,
// accelerations, speed limits, collide/movable flags, observation dims) differ from ours,
// naming the field; a step the engine rejects is also an error.
absl::StatusOr<ParityReport> CheckParity(const GoldenEpisode& episode, double tolerance = 1e-9);

// Human-readable multi-line rendering of a report.
std::string FormatReport(const ParityReport& report);

}  // namespace rmarl::envs

#endif  // RMARL_ENVS_PARITY_H_
