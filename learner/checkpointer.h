// Checkpointer: the learner's run directory. A checkpoint is the algorithm's own file
// (algorithm.ckpt, written by the `save` callback) and learner_state.pb, which names it, holds
// its SHA-256 and the counters (run id, weights version, updates, env steps). Every file is
// replaced atomically (write, fsync, rename, fsync the directory), and the state file commits
// the pair: the algorithm is written as algorithm.ckpt.pending, then the state, then the
// pending file is renamed over algorithm.ckpt. Resume finishes a rename a crash interrupted,
// drops a pending file no state names, and refuses (DataLoss naming both files) a pair whose
// digests differ.
// The state file is framed: the magic "RMLSTAT1", the CRC-32 of the payload and its length
// (little-endian u32, u64), then the LearnerState message, so an empty, truncated or
// bit-flipped file is refused rather than read as an empty state. Resume() reads it and loads
// the algorithm file it names. Failed saves are counted and their error kept for the status.
// Thread-safe (last_checkpoint() may be read while the training loop saves).
#ifndef RMARL_LEARNER_CHECKPOINTER_H_
#define RMARL_LEARNER_CHECKPOINTER_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "rmarl/v1/checkpoint.pb.h"

namespace rmarl::learner {

inline constexpr char kLearnerStateFile[] = "learner_state.pb";
inline constexpr char kAlgorithmFile[] = "algorithm.ckpt";

// Writes the algorithm's full state to a path (Algorithm::Save).
using SaveAlgorithmFn = std::function<absl::Status(const std::string& path)>;
// Loads it (Algorithm::Load) and returns the loaded algorithm's update count.
using LoadAlgorithmFn = std::function<absl::StatusOr<uint64_t>(const std::string& path)>;

struct LearnerCounters {
  std::string run_id;
  uint64_t weights_version = 0;
  uint64_t updates = 0;
  uint64_t env_steps = 0;
};

class Checkpointer {
 public:
  Checkpointer(std::string run_dir, SaveAlgorithmFn save, LoadAlgorithmFn load);

  absl::Status Save(const LearnerCounters& counters) ABSL_LOCKS_EXCLUDED(mu_);
  uint64_t failures() const ABSL_LOCKS_EXCLUDED(mu_);
  // The last failed save's error; empty once a save succeeds again.
  std::string last_error() const ABSL_LOCKS_EXCLUDED(mu_);
  // nullopt when the directory holds no state file (a fresh run). Else the state, with
  // `updates` the loaded algorithm's own count. DataLoss when the state file does not parse,
  // names no file in the run directory, or its algorithm file is not the one it was written
  // with; the load callback's error when the algorithm file does not load.
  absl::StatusOr<std::optional<v1::LearnerState>> Resume() ABSL_LOCKS_EXCLUDED(mu_);
  // "<path> at <n> updates (<UTC time>)", "<path> (resumed at <n> updates)" or empty.
  std::string last_checkpoint() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  static constexpr char kPendingSuffix[] = ".pending";
  const std::string run_dir_;
  absl::Status Write(const LearnerCounters& counters);
  // That `algo_path` is the file `state` was written with (finishing an interrupted commit).
  static absl::Status MatchPair(const v1::LearnerState& state, const std::string& state_path,
                                const std::string& algo_path);

  const SaveAlgorithmFn save_;
  const LoadAlgorithmFn load_;
  mutable absl::Mutex mu_;
  std::string last_ ABSL_GUARDED_BY(mu_);
  std::string last_error_ ABSL_GUARDED_BY(mu_);
  uint64_t failures_ ABSL_GUARDED_BY(mu_) = 0;
};

// The state file's bytes, and back (DataLoss naming `path` and what is wrong).
std::string FrameLearnerState(const v1::LearnerState& state);
absl::StatusOr<v1::LearnerState> ParseLearnerState(std::string_view bytes,
                                                   const std::string& path);

// The first weights version a resumed learner may publish: past every version it can have
// published after the checkpoint it resumed from. Between two checkpoints it publishes at most
// ceil(checkpoint_every / publish_every) versions; twice that covers a crash between writing
// the algorithm file and the state file (the state file is then one checkpoint behind).
uint64_t FirstVersionAfterResume(uint64_t checkpointed_version, int64_t checkpoint_every_updates,
                                 int64_t publish_every_updates);

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_CHECKPOINTER_H_
