#include "replay/table.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace rmarl::replay {

absl::Status TableOptions::Validate() const {
  if (capacity < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("replay.capacity: must be >= 1, got ", capacity));
  }
  if (max_chunk_transitions < 1 || max_chunk_transitions > capacity) {
    return absl::InvalidArgumentError(absl::StrCat(
        "replay.max_chunk_transitions: must be in [1, capacity], got ", max_chunk_transitions));
  }
  if (schema.agents_size() < 1) {
    return absl::InvalidArgumentError("schema.agents: a table needs at least one agent");
  }
  for (int i = 0; i < schema.agents_size(); ++i) {
    if (schema.agents(i).obs_dim() < 1 || schema.agents(i).action_dim() < 1) {
      return absl::InvalidArgumentError(
          absl::StrCat("schema.agents[", i, "]: obs_dim and action_dim must be >= 1"));
    }
  }
  return rate_limiter.Validate();
}

absl::StatusOr<std::unique_ptr<Table>> Table::Create(TableOptions options) {
  RMARL_RETURN_IF_ERROR(options.Validate());
  return std::unique_ptr<Table>(new Table(std::move(options)));
}

Table::Table(TableOptions options)
    : options_(std::move(options)),
      columns_(ColumnsOf(options_.schema)),
      limiter_(options_.rate_limiter),
      sampler_(options_.make_sampler ? options_.make_sampler(options_.capacity)
                                     : std::make_unique<UniformSampler>()),
      rng_(options_.seed, /*stream=*/7) {
  // new char[] leaves pages untouched: resident memory grows with the rows written.
  for (const ColumnSpec& c : columns_) {
    data_.emplace_back(new char[static_cast<size_t>(options_.capacity) * c.width * sizeof(float)]);
  }
}

bool Table::InsertReady(Wait* w) ABSL_NO_THREAD_SAFETY_ANALYSIS {
  return w->table->closed_ || w->table->limiter_.CanInsert(w->n, w->table->size_);
}

bool Table::SampleReady(Wait* w) ABSL_NO_THREAD_SAFETY_ANALYSIS {
  return w->table->closed_ || (w->cancelled != nullptr && w->cancelled->load()) ||
         w->table->limiter_.CanSample(w->n, w->table->size_);
}

absl::Status Table::AwaitOrTimeout(bool (*ready)(Wait*), Wait* wait, absl::Time deadline,
                                   bool insert) {
  if (!ready(wait)) {
    int& waiting = insert ? inserts_waiting_ : samples_waiting_;
    ++waiting;
    const absl::Time start = absl::Now();
    const bool ok = mu_.AwaitWithDeadline(absl::Condition(ready, wait), deadline);
    --waiting;
    (insert ? insert_blocked_ns_ : sample_blocked_ns_) +=
        absl::ToInt64Nanoseconds(absl::Now() - start);
    if (!ok) {
      ++(insert ? insert_timeouts_ : sample_timeouts_);
      return absl::DeadlineExceededError(absl::StrCat(
          insert ? "insert" : "sample", ": the rate limiter held the call until its deadline (",
          insert ? "samplers are behind" : "inserts are behind", "; diff ", limiter_.diff(),
          " not within [", limiter_.min_diff(), ", ", limiter_.max_diff(), "], size ", size_, ")"));
    }
  }
  if (closed_) return absl::UnavailableError("replay table is closed (server shutting down)");
  return absl::OkStatus();
}

absl::Status Table::CheckSequence(const ChunkKey& key, bool accept_gap,
                                  InsertResult* result) const {
  result->duplicate = false;
  result->next_expected_sequence = key.sequence + 1;
  auto it = actors_.find(key.actor_id);
  if (it == actors_.end()) {
    if (static_cast<int64_t>(actors_.size()) >= options_.max_actors) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "actor_id: the sequence table is full (", options_.max_actors,
          " actors, limits.max_replay_actors) and none has been idle for ",
          absl::FormatDuration(options_.actor_expiry), " (limits.replay_actor_expiry_s)"));
    }
    return absl::OkStatus();
  }
  const ActorState& a = it->second;
  if (a.incarnation != key.incarnation) return absl::OkStatus();  // A restarted actor.
  if (key.sequence <= a.last_sequence) {
    result->duplicate = true;
    result->next_expected_sequence = a.last_sequence + 1;
    return absl::OkStatus();
  }
  if (key.sequence > a.last_sequence + 1 && accept_gap &&
      key.sequence - (a.last_sequence + 1) > options_.max_sequence_gap) {
    result->next_expected_sequence = a.last_sequence + 1;
    return absl::InvalidArgumentError(absl::StrCat(
        "sequence: accept_gap jump from ", a.last_sequence + 1, " to ", key.sequence,
        " for actor ", key.actor_id, " exceeds limits.max_sequence_gap (",
        options_.max_sequence_gap, " chunks)"));
  }
  if (key.sequence > a.last_sequence + 1 && !accept_gap) {
    result->next_expected_sequence = a.last_sequence + 1;
    return absl::OutOfRangeError(absl::StrCat(
        "sequence: gap for actor ", key.actor_id, " incarnation ", key.incarnation, ": expected ",
        a.last_sequence + 1, ", got ", key.sequence,
        "; resend from the expected sequence, or set accept_gap if those chunks are lost"));
  }
  return absl::OkStatus();
}

absl::StatusOr<InsertResult> Table::Insert(const ChunkKey& key, bool accept_gap,
                                           const ColumnsView& chunk, absl::Time deadline) {
  absl::MutexLock lock(&mu_);
  if (closed_) return absl::UnavailableError("replay table is closed (server shutting down)");
  if (chunk.rows < 1 || chunk.rows > options_.max_chunk_transitions ||
      chunk.columns.size() != columns_.size()) {
    ++rejected_chunks_;
    return absl::InvalidArgumentError(absl::StrCat("columns: a chunk holds 1 to ",
                                                   options_.max_chunk_transitions,
                                                   " transitions, got ", chunk.rows));
  }
  InsertResult result;
  MakeRoomFor(key.actor_id);
  for (int pass = 0; pass < 2; ++pass) {  // Again after waiting: another stream may have won.
    if (absl::Status s = CheckSequence(key, accept_gap, &result); !s.ok()) {
      ++rejected_chunks_;
      return s;
    }
    if (result.duplicate) {
      ++duplicate_chunks_;
      return result;
    }
    if (pass == 0) {
      Wait wait{this, chunk.rows, nullptr};
      RMARL_RETURN_IF_ERROR(AwaitOrTimeout(&InsertReady, &wait, deadline, /*insert=*/true));
    }
  }
  WriteRows(chunk.columns, chunk.rows);
  limiter_.Inserted(chunk.rows);
  ActorState& a = actors_[key.actor_id];
  if (a.incarnation != key.incarnation) a = ActorState{key.incarnation, 0, 0, 0};
  a.last_sequence = key.sequence;
  ++a.chunks;
  a.transitions += chunk.rows;
  a.last_write = Now();
  return result;
}

absl::Time Table::Now() const { return options_.clock ? options_.clock() : absl::Now(); }

void Table::MakeRoomFor(uint64_t actor_id) {
  if (static_cast<int64_t>(actors_.size()) < options_.max_actors) return;
  if (actors_.contains(actor_id)) return;
  // One sweep frees every idle place, so a full table costs one scan per expiry interval,
  // not one per new actor.
  const absl::Time cutoff = Now() - options_.actor_expiry;
  // The count is taken from the size change: clang's thread-safety analysis cannot see that
  // a lambda runs under mu_.
  const size_t before = actors_.size();
  absl::erase_if(actors_,
                 [cutoff](const auto& entry) { return entry.second.last_write <= cutoff; });
  expired_actors_ += before - actors_.size();
}

void Table::WriteRows(const std::vector<const char*>& src, int64_t rows) {
  const int64_t cap = options_.capacity;
  const int64_t slot = static_cast<int64_t>(total_inserts_ % static_cast<uint64_t>(cap));
  const int64_t first_part = std::min(rows, cap - slot);
  for (size_t c = 0; c < columns_.size(); ++c) {
    const size_t row_bytes = columns_[c].width * sizeof(float);
    std::memcpy(data_[c].get() + slot * row_bytes, src[c], first_part * row_bytes);
    if (rows > first_part) {
      std::memcpy(data_[c].get(), src[c] + first_part * row_bytes, (rows - first_part) * row_bytes);
    }
  }
  sampler_->OnInsert(slot, rows);
  total_inserts_ += rows;
  const int64_t overflow = std::max<int64_t>(0, size_ + rows - cap);
  evictions_ += overflow;
  size_ = std::min(size_ + rows, cap);
}

absl::Status Table::AwaitSampleable(int64_t n, absl::Time deadline,
                                    const std::atomic<bool>* cancelled) {
  if (n < 1 || n > options_.capacity) {
    return absl::InvalidArgumentError(
        absl::StrCat("batch_size: must be in [1, capacity = ", options_.capacity, "], got ", n));
  }
  absl::MutexLock lock(&mu_);
  if (closed_) return absl::UnavailableError("replay table is closed (server shutting down)");
  Wait wait{this, n, cancelled};
  RMARL_RETURN_IF_ERROR(AwaitOrTimeout(&SampleReady, &wait, deadline, /*insert=*/false));
  if (cancelled != nullptr && cancelled->load()) return absl::CancelledError("sample: cancelled");
  return absl::OkStatus();
}

absl::StatusOr<std::pair<uint64_t, int64_t>> Table::Sample(int64_t n, absl::Time deadline,
                                                           const std::vector<char*>& dest,
                                                           const std::atomic<bool>* cancelled,
                                                           SampledKeys* keys) {
  if (n < 1 || n > options_.capacity) {
    return absl::InvalidArgumentError(
        absl::StrCat("batch_size: must be in [1, capacity = ", options_.capacity, "], got ", n));
  }
  if (dest.size() != columns_.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("sample: expected ", columns_.size(), " column buffers, got ", dest.size()));
  }
  absl::MutexLock lock(&mu_);
  if (closed_) return absl::UnavailableError("replay table is closed (server shutting down)");
  Wait wait{this, n, cancelled};
  RMARL_RETURN_IF_ERROR(AwaitOrTimeout(&SampleReady, &wait, deadline, /*insert=*/false));
  if (cancelled != nullptr && cancelled->load()) return absl::CancelledError("sample: cancelled");
  const int64_t cap = options_.capacity;
  const int64_t oldest = static_cast<int64_t>((total_inserts_ - static_cast<uint64_t>(size_)) %
                                              static_cast<uint64_t>(cap));
  slots_.resize(n);
  sampler_->Sample(oldest, size_, cap, n, rng_, slots_.data());
  CopySlots(slots_.data(), n, dest);
  if (keys != nullptr) {
    keys->keys.clear();
    keys->probabilities.clear();
    if (sampler_->prioritized()) {
      const uint64_t first = total_inserts_ - static_cast<uint64_t>(size_);
      for (int64_t k = 0; k < n; ++k) {
        const int64_t age = slots_[k] >= oldest ? slots_[k] - oldest : slots_[k] + cap - oldest;
        keys->keys.push_back(first + static_cast<uint64_t>(age));
        keys->probabilities.push_back(sampler_->Probability(slots_[k], size_));
      }
    }
  }
  limiter_.Sampled(n);
  total_sampled_ += n;
  return std::make_pair(total_inserts_, size_);
}

absl::StatusOr<UpdatePrioritiesResult> Table::UpdatePriorities(
    const std::vector<uint64_t>& keys, const std::vector<double>& priorities) {
  absl::MutexLock lock(&mu_);
  if (!sampler_->prioritized()) {
    return absl::FailedPreconditionError(
        "UpdatePriorities: the table samples uniformly; set replay.sampler=SAMPLER_PRIORITIZED");
  }
  if (keys.size() != priorities.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("priorities: ", priorities.size(), " values for ", keys.size(), " keys"));
  }
  for (size_t k = 0; k < priorities.size(); ++k) {
    if (!(priorities[k] >= 0 && priorities[k] <= kMaxPriority)) {  // Also false for NaN.
      return absl::InvalidArgumentError(absl::StrCat("priorities[", k, "]: must be in [0, ",
                                                     kMaxPriority, "], got ", priorities[k]));
    }
  }
  UpdatePrioritiesResult result;
  const uint64_t first = total_inserts_ - static_cast<uint64_t>(size_);
  const uint64_t cap = static_cast<uint64_t>(options_.capacity);
  for (size_t k = 0; k < keys.size(); ++k) {
    if (keys[k] < first || keys[k] >= total_inserts_) {
      ++result.stale;
      continue;
    }
    sampler_->SetPriority(static_cast<int64_t>(keys[k] % cap), priorities[k]);
    ++result.updated;
  }
  sampler_->EndPriorityUpdate();
  return result;
}

void Table::CopySlots(const int64_t* slots, int64_t n, const std::vector<char*>& dest) const {
  // Random rows of a table far larger than the caches: each copy is a cache miss. Prefetching
  // a few rows ahead keeps several misses in flight instead of one at a time.
  constexpr int64_t kAhead = 16;
  for (size_t c = 0; c < columns_.size(); ++c) {
    const size_t row_bytes = columns_[c].width * sizeof(float);
    const char* column = data_[c].get();
    char* out = dest[c];
    for (int64_t k = 0; k < std::min(kAhead, n); ++k)
      __builtin_prefetch(column + slots[k] * row_bytes);
    for (int64_t k = 0; k < n; ++k) {
      if (k + kAhead < n) __builtin_prefetch(column + slots[k + kAhead] * row_bytes);
      std::memcpy(out + k * row_bytes, column + slots[k] * row_bytes, row_bytes);
    }
  }
}

void Table::Close() {
  absl::MutexLock lock(&mu_);
  closed_ = true;
}

void Table::Wake() const {
  // Releasing the mutex re-evaluates every waiter's condition (e.g. a cancellation flag).
  absl::MutexLock lock(&mu_);
}

void Table::CountRejected() {
  absl::MutexLock lock(&mu_);
  ++rejected_chunks_;
}

uint64_t Table::NextExpectedSequence(uint64_t actor_id, uint64_t incarnation) const {
  absl::MutexLock lock(&mu_);
  auto it = actors_.find(actor_id);
  if (it == actors_.end() || it->second.incarnation != incarnation) return 0;
  return it->second.last_sequence + 1;
}

int64_t Table::size() const {
  absl::MutexLock lock(&mu_);
  return size_;
}

void Table::FillInfo(v1::ReplayInfo* info) const {
  absl::MutexLock lock(&mu_);
  *info->mutable_schema() = options_.schema;
  info->set_capacity(options_.capacity);
  info->set_size(size_);
  info->set_total_inserts(total_inserts_);
  info->set_total_sampled(total_sampled_);
  info->set_evictions(evictions_);
  info->set_sampler(sampler_->Describe());
  info->set_rejected_chunks(rejected_chunks_);
  info->set_duplicate_chunks(duplicate_chunks_);
  info->set_expired_actors(expired_actors_);
  v1::RateLimiterInfo* l = info->mutable_rate_limiter();
  l->set_samples_per_insert(limiter_.options().samples_per_insert);
  l->set_min_size_to_sample(limiter_.options().min_size_to_sample);
  l->set_error_buffer(limiter_.options().error_buffer);
  l->set_min_diff(limiter_.min_diff());
  l->set_max_diff(limiter_.max_diff());
  l->set_current_diff(limiter_.diff());
  l->set_inserts(limiter_.inserts());
  l->set_samples(limiter_.samples());
  l->set_insert_blocked_ns(insert_blocked_ns_);
  l->set_sample_blocked_ns(sample_blocked_ns_);
  l->set_inserts_waiting(inserts_waiting_);
  l->set_samples_waiting(samples_waiting_);
  l->set_insert_timeouts(insert_timeouts_);
  l->set_sample_timeouts(sample_timeouts_);
  FillActors(info->mutable_actors());
}

void Table::FillActors(google::protobuf::RepeatedPtrField<v1::ActorSequence>* out) const {
  std::vector<uint64_t> ids;
  for (const auto& [id, unused] : actors_) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  for (uint64_t id : ids) {
    const ActorState& a = actors_.at(id);
    v1::ActorSequence* s = out->Add();
    s->set_actor_id(id);
    s->set_incarnation(a.incarnation);
    s->set_last_sequence(a.last_sequence);
    s->set_chunks(a.chunks);
    s->set_transitions(a.transitions);
  }
}

TableSnapshot Table::Snapshot() const {
  absl::MutexLock lock(&mu_);
  TableSnapshot snap;
  v1::ReplayCheckpointHeader& h = snap.header;
  *h.mutable_schema() = options_.schema;
  h.set_capacity(options_.capacity);
  for (const ColumnSpec& c : columns_) {
    v1::ColumnLayout* layout = h.add_columns();
    layout->set_name(c.name);
    layout->set_width(c.width);
  }
  h.set_total_inserts(total_inserts_);
  h.set_total_sampled(total_sampled_);
  h.set_evictions(evictions_);
  h.set_limiter_inserts(limiter_.inserts());
  h.set_limiter_samples(limiter_.samples());
  FillActors(h.mutable_actors());
  snap.first_row = total_inserts_ - static_cast<uint64_t>(size_);
  snap.end_row = total_inserts_;
  return snap;
}

std::pair<uint64_t, int64_t> Table::CopyRows(uint64_t from, uint64_t end, int64_t max_rows,
                                             const std::vector<char*>& dest) const {
  absl::MutexLock lock(&mu_);
  const uint64_t oldest = total_inserts_ - static_cast<uint64_t>(size_);
  const uint64_t start = std::max(from, oldest);
  if (start >= end) return {start, 0};
  const int64_t rows = std::min<int64_t>(max_rows, static_cast<int64_t>(end - start));
  const int64_t cap = options_.capacity;
  const int64_t slot = static_cast<int64_t>(start % static_cast<uint64_t>(cap));
  const int64_t first_part = std::min(rows, cap - slot);
  for (size_t c = 0; c < columns_.size(); ++c) {
    const size_t row_bytes = columns_[c].width * sizeof(float);
    std::memcpy(dest[c], data_[c].get() + slot * row_bytes, first_part * row_bytes);
    if (rows > first_part) {
      std::memcpy(dest[c] + first_part * row_bytes, data_[c].get(),
                  (rows - first_part) * row_bytes);
    }
  }
  return {start, rows};
}

void Table::BeginRestore(uint64_t first_row) {
  absl::MutexLock lock(&mu_);
  total_inserts_ = first_row;
  size_ = 0;
  sampler_->Clear();
}

void Table::AppendRows(const std::vector<const char*>& src, int64_t rows) {
  absl::MutexLock lock(&mu_);
  for (int64_t done = 0; done < rows;) {
    const int64_t n = std::min(rows - done, options_.capacity);
    std::vector<const char*> part(src.size());
    for (size_t c = 0; c < src.size(); ++c)
      part[c] = src[c] + done * columns_[c].width * sizeof(float);
    WriteRows(part, n);
    done += n;
  }
}

absl::Status Table::RestoreCounters(const v1::ReplayCheckpointHeader& h) {
  absl::MutexLock lock(&mu_);
  if (total_inserts_ != h.total_inserts()) {
    return absl::DataLossError(absl::StrCat("checkpoint: rows end at global index ", total_inserts_,
                                            ", header says total_inserts ", h.total_inserts()));
  }
  total_sampled_ = h.total_sampled();
  evictions_ = h.evictions();
  limiter_.Restore(h.limiter_inserts(), h.limiter_samples());
  actors_.clear();
  for (const v1::ActorSequence& s : h.actors()) {
    actors_[s.actor_id()] =
        ActorState{s.incarnation(), s.last_sequence(), s.chunks(), s.transitions(), Now()};
  }
  return absl::OkStatus();
}

}  // namespace rmarl::replay
