// Replay checkpoints: the table's rows and every counter (rate limiter, sequence table) in
// one file, written atomically (temp file, fsync, rename, fsync of the directory) with a
// CRC-32 over all of it. Rows are copied out in blocks under brief table locks, so inserts
// and samples go on while a checkpoint is written; rows evicted meanwhile are left out (the
// rows on both sides of such a gap are kept), and rows inserted after the snapshot belong to
// the next checkpoint. File layout: see proto/rmarl/v1/checkpoint.proto.
#ifndef RMARL_REPLAY_CHECKPOINT_H_
#define RMARL_REPLAY_CHECKPOINT_H_

#include <cstdint>
#include <functional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "replay/table.h"
#include "rmarl/v1/replay.pb.h"

namespace rmarl::replay {

inline constexpr char kCheckpointFile[] = "replay.ckpt";

// Called after each block with the rows written so far and the rows the snapshot held.
using CheckpointProgress = std::function<void(int64_t rows_written, int64_t snapshot_rows)>;

// Writes `table` to dir/replay.ckpt (creating dir). Errors: Internal/Unavailable on I/O.
absl::StatusOr<v1::CheckpointInfo> WriteCheckpoint(const Table& table, const std::string& dir,
                                                   int64_t rows_per_block = 4096,
                                                   const CheckpointProgress& progress = nullptr);

// Restores a checkpoint file into an empty `table`. Errors, each naming what is wrong:
// DataLoss for a truncated or corrupt file (bad magic, lengths, CRC), FailedPrecondition for a
// checkpoint of another schema, capacity or column layout.
absl::Status RestoreCheckpoint(const std::string& path, Table* table);

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_CHECKPOINT_H_
