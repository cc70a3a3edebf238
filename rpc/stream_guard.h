// Bounds on a server's long streams, shared by the replay and learner services:
//   StreamLimiter: at most N concurrent streams of one method, and at most M of them held by
//     one caller (one credential), so that one token cannot take every slot; the stream over
//     either is refused with RESOURCE_EXHAUSTED naming the limit, so the server keeps serving
//     the next client.
//   ByteBudget: a server-wide budget of bytes in flight (buffers a stream holds).
//   IdleWatch: cancels a stream that has seen no message for `idle` (a client that opened a
//     stream and went quiet holds a server thread otherwise).
// Thread-safe.
#ifndef RMARL_RPC_STREAM_GUARD_H_
#define RMARL_RPC_STREAM_GUARD_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "grpcpp/server_context.h"

namespace rmarl {

class StreamLimiter {
 public:
  // `what` names the method in errors ("Sample"); `limit_name` the config field.
  // `max_per_caller` streams per caller key (limits.max_streams_per_caller); 0: no such cap.
  StreamLimiter(std::string what, int max_streams, std::string limit_name,
                int max_per_caller = 0);

  // Holds one of the streams until destroyed.
  class Slot {
   public:
    Slot(StreamLimiter* owner, std::string key) : owner_(owner), key_(std::move(key)) {}
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    ~Slot() { owner_->Release(key_); }

   private:
    StreamLimiter* owner_;
    std::string key_;
  };
  // A slot, or RESOURCE_EXHAUSTED "<limit_name>: <max> <what> streams are open". `caller` is
  // the key of the per-caller cap (StreamKey); empty: exempt (open mode, admin).
  absl::StatusOr<std::unique_ptr<Slot>> Acquire(absl::string_view caller = "")
      ABSL_LOCKS_EXCLUDED(mu_);
  int open() const { return open_.load(); }
  int open_by(absl::string_view caller) const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Release(const std::string& key) ABSL_LOCKS_EXCLUDED(mu_);
  void ReleaseCaller(const std::string& key) ABSL_LOCKS_EXCLUDED(mu_);

  const std::string what_, limit_name_;
  const int max_;
  const int max_per_caller_;
  std::atomic<int> open_{0};
  mutable absl::Mutex mu_;
  absl::flat_hash_map<std::string, int> by_caller_ ABSL_GUARDED_BY(mu_);
};

class ByteBudget {
 public:
  ByteBudget(int64_t max_bytes, std::string limit_name);

  class Reservation {
   public:
    Reservation(ByteBudget* owner, int64_t bytes) : owner_(owner), bytes_(bytes) {}
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;
    ~Reservation() { owner_->used_.fetch_sub(bytes_); }

   private:
    ByteBudget* owner_;
    int64_t bytes_;
  };
  // `bytes` held until the reservation is destroyed, or RESOURCE_EXHAUSTED naming the limit.
  absl::StatusOr<std::unique_ptr<Reservation>> Reserve(int64_t bytes);
  int64_t used() const { return used_.load(); }

 private:
  const int64_t max_;
  const std::string limit_name_;
  std::atomic<int64_t> used_{0};
};

class IdleWatch {
 public:
  explicit IdleWatch(absl::Duration idle, absl::Duration poll = absl::Milliseconds(200));
  ~IdleWatch();

  // Watches `context` until destroyed; Touch() on every message.
  class Entry {
   public:
    Entry(IdleWatch* owner, uint64_t id) : owner_(owner), id_(id) {}
    Entry(const Entry&) = delete;
    Entry& operator=(const Entry&) = delete;
    ~Entry() { owner_->Forget(id_); }
    void Touch() { owner_->Touch(id_); }

   private:
    IdleWatch* owner_;
    uint64_t id_;
  };
  std::unique_ptr<Entry> Watch(grpc::ServerContextBase* context) ABSL_LOCKS_EXCLUDED(mu_);
  // Streams cancelled for idleness so far.
  uint64_t cancelled() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  struct Watched {
    grpc::ServerContextBase* context;
    absl::Time last;
  };
  void Touch(uint64_t id) ABSL_LOCKS_EXCLUDED(mu_);
  void Forget(uint64_t id) ABSL_LOCKS_EXCLUDED(mu_);
  void Run() ABSL_LOCKS_EXCLUDED(mu_);

  const absl::Duration idle_, poll_;
  mutable absl::Mutex mu_;
  absl::flat_hash_map<uint64_t, Watched> watched_ ABSL_GUARDED_BY(mu_);
  uint64_t next_id_ ABSL_GUARDED_BY(mu_) = 1;
  uint64_t cancelled_ ABSL_GUARDED_BY(mu_) = 0;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace rmarl

#endif  // RMARL_RPC_STREAM_GUARD_H_
