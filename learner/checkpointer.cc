#include "learner/checkpointer.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "base/file_util.h"
#include "base/status_macros.h"

namespace rmarl::learner {

Checkpointer::Checkpointer(std::string run_dir, SaveAlgorithmFn save, LoadAlgorithmFn load)
    : run_dir_(std::move(run_dir)), save_(std::move(save)), load_(std::move(load)) {}

absl::Status Checkpointer::Save(const LearnerCounters& c) {
  const std::string algo_path = absl::StrCat(run_dir_, "/", kAlgorithmFile);
  RMARL_RETURN_IF_ERROR(save_(algo_path));
  v1::LearnerState state;
  state.set_run_id(c.run_id);
  state.set_weights_version(c.weights_version);
  state.set_updates(c.updates);
  state.set_env_steps(c.env_steps);
  state.set_unix_time_ms(absl::ToUnixMillis(absl::Now()));
  state.set_algorithm_checkpoint(kAlgorithmFile);
  RMARL_RETURN_IF_ERROR(WriteFileAtomically(absl::StrCat(run_dir_, "/", kLearnerStateFile),
                                            state.SerializeAsString()));
  absl::MutexLock lock(&mu_);
  last_ = absl::StrCat(algo_path, " at ", c.updates, " updates (",
                       absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", absl::Now(), absl::UTCTimeZone()),
                       ")");
  return absl::OkStatus();
}

absl::StatusOr<std::optional<v1::LearnerState>> Checkpointer::Resume() {
  const std::string path = absl::StrCat(run_dir_, "/", kLearnerStateFile);
  if (!std::filesystem::exists(path)) return std::optional<v1::LearnerState>();
  std::ifstream in(path, std::ios::binary);
  v1::LearnerState state;
  if (!in || !state.ParseFromIstream(&in)) {
    return absl::DataLossError(absl::StrCat(path, ": does not parse (corrupt); move it and ",
                                            kAlgorithmFile, " aside to start fresh"));
  }
  if (state.algorithm_checkpoint().empty() ||
      state.algorithm_checkpoint().find('/') != std::string::npos) {
    return absl::DataLossError(absl::StrCat(path, ": algorithm_checkpoint '",
                                            state.algorithm_checkpoint(),
                                            "' is not a file name inside the run directory"));
  }
  RMARL_ASSIGN_OR_RETURN(const uint64_t updates,
                         load_(absl::StrCat(run_dir_, "/", state.algorithm_checkpoint())));
  state.set_updates(updates);
  absl::MutexLock lock(&mu_);
  last_ = absl::StrCat(run_dir_, "/", state.algorithm_checkpoint(), " (resumed at ",
                       state.updates(), " updates)");
  return std::optional<v1::LearnerState>(std::move(state));
}

std::string Checkpointer::last_checkpoint() const {
  absl::MutexLock lock(&mu_);
  return last_;
}

uint64_t FirstVersionAfterResume(uint64_t checkpointed_version, int64_t checkpoint_every_updates,
                                 int64_t publish_every_updates) {
  const uint64_t publish = static_cast<uint64_t>(std::max<int64_t>(publish_every_updates, 1));
  const uint64_t every = static_cast<uint64_t>(std::max<int64_t>(checkpoint_every_updates, 1));
  const uint64_t per_checkpoint = (every + publish - 1) / publish;
  return checkpointed_version + 2 * per_checkpoint;
}

}  // namespace rmarl::learner
