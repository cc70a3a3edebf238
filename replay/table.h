// Table: the replay server's store of transitions, a columnar FIFO ring.
//
// One contiguous array per column (per agent obs, action, reward, next_obs; done; time_limit:
// see core/columnar.h), `capacity` rows each, allocated untouched so memory grows with use.
// Insert appends a validated chunk (evicting the oldest rows when full) and records the
// writer's (actor_id, incarnation, sequence); duplicates are dropped and gaps rejected.
// Sample draws rows through a Sampler into caller-owned column buffers. Both obey the
// RateLimiter and wait at most until a deadline (DeadlineExceeded), or until Close()
// (Unavailable). Thread-safe: one absl::Mutex guards rows, counters, limiter and sequence
// table, so a sampled row is never torn by a concurrent insert.
#ifndef RMARL_REPLAY_TABLE_H_
#define RMARL_REPLAY_TABLE_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "codec/columnar.h"
#include "base/rng.h"
#include "replay/rate_limiter.h"
#include "replay/sampler.h"
#include "rmarl/v1/checkpoint.pb.h"
#include "rmarl/v1/replay.pb.h"
#include "rmarl/v1/transition.pb.h"

namespace rmarl::replay {

struct TableOptions {
  v1::Schema schema;
  int64_t capacity = 1'000'000;
  int64_t max_chunk_transitions = 4096;
  // Bound on the sequence table (limits.max_replay_actors). When it is full, a new actor
  // first expires those that have written nothing for `actor_expiry`
  // (limits.replay_actor_expiry_s); only if none has, it gets RESOURCE_EXHAUSTED.
  int64_t max_actors = 100'000;
  absl::Duration actor_expiry = absl::Hours(1);
  // The table's clock for actor expiry; empty: absl::Now (tests pass a fake).
  std::function<absl::Time()> clock;
  // Largest forward jump of a sequence that accept_gap may make (limits.max_sequence_gap): a
  // server that lost acked chunks is behind by at most its checkpoint interval's worth.
  uint64_t max_sequence_gap = 1'000'000;
  RateLimiterOptions rate_limiter;
  uint64_t seed = 1;  // Of the sampling RNG.
  // Makes the sampler (called once, with the capacity); empty: UniformSampler.
  std::function<std::unique_ptr<Sampler>(int64_t capacity)> make_sampler;

  absl::Status Validate() const;
};

// Who wrote a chunk.
struct ChunkKey {
  uint64_t actor_id = 0;
  uint64_t incarnation = 0;
  uint64_t sequence = 0;
};

// What a prioritized sampler reports per sampled row.
struct SampledKeys {
  std::vector<uint64_t> keys;  // Global insert index of each row.
  std::vector<double> probabilities;
};

// Largest priority UpdatePriorities accepts: with exponents <= 1 the sum-tree's total stays
// finite for any capacity up to 2^32.
inline constexpr double kMaxPriority = 1e100;

struct UpdatePrioritiesResult {
  int64_t updated = 0;
  int64_t stale = 0;  // Rows evicted (or never written): ignored.
};

struct InsertResult {
  bool duplicate = false;  // Already stored: nothing was written.
  uint64_t next_expected_sequence = 0;
};

// A consistent copy of the table's counters for a checkpoint.
struct TableSnapshot {
  v1::ReplayCheckpointHeader header;  // Everything but format fields.
  uint64_t first_row = 0;             // Global index of the oldest row at the snapshot.
  uint64_t end_row = 0;               // One past the newest.
};

class Table {
 public:
  static absl::StatusOr<std::unique_ptr<Table>> Create(TableOptions options);

  const TableOptions& options() const { return options_; }
  const std::vector<ColumnSpec>& columns() const { return columns_; }

  // Stores `chunk` (validated against the schema: ViewColumns). Waits for the rate limiter
  // until `deadline`. Errors: OutOfRange for a sequence gap unless accept_gap,
  // DeadlineExceeded, Unavailable after Close, ResourceExhausted past max_actors. Nothing is
  // stored on error.
  absl::StatusOr<InsertResult> Insert(const ChunkKey& key, bool accept_gap,
                                      const ColumnsView& chunk, absl::Time deadline)
      ABSL_LOCKS_EXCLUDED(mu_);

  // Draws `n` rows into `dest` (one pointer per column, n * width float32 each). Errors:
  // InvalidArgument for n < 1 or n > capacity, DeadlineExceeded, Unavailable after Close,
  // Cancelled once *cancelled is set (followed by Wake()). Returns the total inserts and the
  // size at the draw.
  // With a prioritized sampler and `keys` non-null, also reports each row's key and
  // probability (keys is left empty with the uniform sampler).
  absl::StatusOr<std::pair<uint64_t, int64_t>> Sample(int64_t n, absl::Time deadline,
                                                      const std::vector<char*>& dest,
                                                      const std::atomic<bool>* cancelled = nullptr,
                                                      SampledKeys* keys = nullptr)
      ABSL_LOCKS_EXCLUDED(mu_);

  // Waits, as Sample would, until the rate limiter admits a draw of `n` rows (or the
  // deadline, Close, cancellation), without drawing: callers allocate a batch only then.
  absl::Status AwaitSampleable(int64_t n, absl::Time deadline,
                               const std::atomic<bool>* cancelled = nullptr)
      ABSL_LOCKS_EXCLUDED(mu_);

  // Sets the priorities of rows by key (prioritized sampler). FailedPrecondition with the
  // uniform sampler; InvalidArgument naming the entry for a size mismatch or a priority
  // outside [0, kMaxPriority] (then nothing changes). Keys of rows no longer (or never) in
  // the table count as stale.
  absl::StatusOr<UpdatePrioritiesResult> UpdatePriorities(const std::vector<uint64_t>& keys,
                                                          const std::vector<double>& priorities)
      ABSL_LOCKS_EXCLUDED(mu_);

  // Makes blocked calls re-check their conditions (after setting a cancellation flag).
  void Wake() const ABSL_LOCKS_EXCLUDED(mu_);

  // Wakes every waiter with Unavailable and refuses new calls.
  void Close() ABSL_LOCKS_EXCLUDED(mu_);

  // Counts a chunk rejected before it reached Insert (bad schema or columns).
  void CountRejected() ABSL_LOCKS_EXCLUDED(mu_);

  // The sequence the table expects next from (actor_id, incarnation); 0 if unknown.
  uint64_t NextExpectedSequence(uint64_t actor_id, uint64_t incarnation) const
      ABSL_LOCKS_EXCLUDED(mu_);

  void FillInfo(v1::ReplayInfo* info) const ABSL_LOCKS_EXCLUDED(mu_);
  int64_t size() const ABSL_LOCKS_EXCLUDED(mu_);

  // Checkpoint support. Snapshot() takes the counters; CopyRows copies up to max_rows rows
  // starting at global row `from` (skipping rows evicted since) into `dest` (column-major
  // block, max_rows * width per column), returning the first row copied and the count.
  TableSnapshot Snapshot() const ABSL_LOCKS_EXCLUDED(mu_);
  std::pair<uint64_t, int64_t> CopyRows(uint64_t from, uint64_t end, int64_t max_rows,
                                        const std::vector<char*>& dest) const
      ABSL_LOCKS_EXCLUDED(mu_);
  // Restore into an empty table: BeginRestore(first global row), AppendRows for each block
  // (column-major, no limiter or sequence bookkeeping), then RestoreCounters, which sets
  // every counter from the checkpoint header (DataLoss if the rows do not end where the
  // header says).
  void BeginRestore(uint64_t first_row) ABSL_LOCKS_EXCLUDED(mu_);
  void AppendRows(const std::vector<const char*>& src, int64_t rows)
      ABSL_LOCKS_EXCLUDED(mu_);
  absl::Status RestoreCounters(const v1::ReplayCheckpointHeader& header)
      ABSL_LOCKS_EXCLUDED(mu_);

 private:
  struct ActorState {
    uint64_t incarnation = 0;
    uint64_t last_sequence = 0;
    uint64_t chunks = 0;
    uint64_t transitions = 0;
    absl::Time last_write = absl::InfinitePast();
  };
  struct Wait {
    const Table* table;
    int64_t n;
    const std::atomic<bool>* cancelled;
  };
  static bool InsertReady(Wait* w);
  static bool SampleReady(Wait* w);

  explicit Table(TableOptions options);
  absl::Status CheckSequence(const ChunkKey& key, bool accept_gap, InsertResult* result) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void WriteRows(const std::vector<const char*>& src, int64_t rows)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Time Now() const;
  // Drops the actors idle for options_.actor_expiry when the sequence table is full and
  // `actor_id` is new.
  void MakeRoomFor(uint64_t actor_id) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void FillActors(google::protobuf::RepeatedPtrField<v1::ActorSequence>* out) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void CopySlots(const int64_t* slots, int64_t n, const std::vector<char*>& dest) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status AwaitOrTimeout(bool (*ready)(Wait*), Wait* wait, absl::Time deadline, bool insert)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const TableOptions options_;
  const std::vector<ColumnSpec> columns_;
  std::vector<std::unique_ptr<char[]>> data_;  // Per column, capacity * width float32.

  mutable absl::Mutex mu_;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  uint64_t total_inserts_ ABSL_GUARDED_BY(mu_) = 0;  // Global index of the next row.
  int64_t size_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t total_sampled_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t evictions_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t rejected_chunks_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t duplicate_chunks_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t expired_actors_ ABSL_GUARDED_BY(mu_) = 0;
  RateLimiter limiter_ ABSL_GUARDED_BY(mu_);
  int64_t insert_blocked_ns_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t sample_blocked_ns_ ABSL_GUARDED_BY(mu_) = 0;
  int inserts_waiting_ ABSL_GUARDED_BY(mu_) = 0;
  int samples_waiting_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t insert_timeouts_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t sample_timeouts_ ABSL_GUARDED_BY(mu_) = 0;
  absl::flat_hash_map<uint64_t, ActorState> actors_ ABSL_GUARDED_BY(mu_);
  std::unique_ptr<Sampler> sampler_ ABSL_GUARDED_BY(mu_);
  Rng rng_ ABSL_GUARDED_BY(mu_);
  std::vector<int64_t> slots_ ABSL_GUARDED_BY(mu_);
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_TABLE_H_
