// Writer: an actor's side of ReplayService.Insert. Chunks get (actor_id, incarnation,
// sequence) and wait in a bounded queue until the server acks them; Write blocks while the
// queue is full (backpressure: an actor never outruns the replay server's rate limiter).
// One background thread holds the Insert stream; after any stream failure it reconnects
// with exponential backoff and jitter and resends every unacked chunk in order (the server
// drops duplicates). Acks arrive in order, one per chunk:
//   OK (or duplicate)   -> the chunk is stored; dropped from the queue.
//   OUT_OF_RANGE (gap)  -> the server lost acked chunks (it restarted from an older
//                          checkpoint): resend from the oldest unacked with accept_gap.
//   DEADLINE_EXCEEDED   -> the rate limiter held it too long: resend after a backoff.
//   UNAVAILABLE, ABORTED, CANCELLED, INTERNAL, UNKNOWN, RESOURCE_EXHAUSTED
//                       -> transient (e.g. the server is shutting down, or its actor table
//                          is full until dead actors expire): the same.
//   anything else       -> permanent (e.g. INVALID_ARGUMENT: the schema differs from the
//                          server's); the writer stops and every call returns that error.
// Each stream has a deadline; a chunk unacked for ack_timeout ends the stream (a hung server).
// Thread-safe.
#ifndef RMARL_ACTOR_WRITER_H_
#define RMARL_ACTOR_WRITER_H_

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "grpcpp/client_context.h"
#include "rmarl/v1/replay.grpc.pb.h"
#include "rpc/channel.h"

namespace rmarl::actor {

struct WriterOptions {
  std::string address;  // The replay server, host:port.
  uint64_t actor_id = 0;
  uint64_t incarnation = 0;  // Random per process start.
  int max_unacked_chunks = 16;
  absl::Duration ack_timeout = absl::Seconds(60);
  absl::Duration stream_lifetime = absl::Minutes(30);
  absl::Duration backoff_initial = absl::Milliseconds(50);
  absl::Duration backoff_max = absl::Seconds(5);
  RpcOptions rpc;  // Message sizes and keepalive of the channel.
};

struct WriterStats {
  uint64_t chunks_acked = 0;
  uint64_t transitions_acked = 0;
  uint64_t duplicates = 0;
  uint64_t resent = 0;      // Chunks sent more than once.
  uint64_t reconnects = 0;  // Streams opened after the first.
  uint64_t gaps_accepted = 0;
  int unacked = 0;
  bool connected = false;
};

class Writer {
 public:
  explicit Writer(WriterOptions options);
  ~Writer();  // Stops at once; unacked chunks are dropped (Flush first to keep them).

  // Queues `*chunk`, moving it out only on OK (its actor_id, incarnation and sequence are set
  // here). Blocks while max_unacked_chunks are unacked; DeadlineExceeded if that lasts past
  // `deadline`. Returns the writer's permanent error once there is one.
  absl::Status Write(v1::TransitionChunk* chunk, absl::Time deadline) ABSL_LOCKS_EXCLUDED(mu_);
  // Waits until every queued chunk is acked (OK) or `deadline` (DeadlineExceeded).
  absl::Status Flush(absl::Time deadline) ABSL_LOCKS_EXCLUDED(mu_);

  WriterStats stats() const ABSL_LOCKS_EXCLUDED(mu_);
  uint64_t next_sequence() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  struct Pending {
    std::shared_ptr<v1::InsertRequest> request;
    bool sent_before = false;
    absl::Time sent_at;
  };
  using InsertStream = grpc::ClientReaderWriter<v1::InsertRequest, v1::InsertAck>;
  void Run() ABSL_LOCKS_EXCLUDED(mu_);
  // One stream: returns true if it made progress (an ack arrived). A reader thread runs
  // ReadAcks while this thread runs SendPending; either ends the stream.
  bool Session(v1::ReplayService::Stub& stub) ABSL_LOCKS_EXCLUDED(mu_);
  void ReadAcks(InsertStream& stream, grpc::ClientContext* context, bool* progressed)
      ABSL_LOCKS_EXCLUDED(mu_);
  // Applies one ack to the queue (see the table above); false ends the stream.
  bool HandleAck(const v1::InsertAck& ack, bool* progressed) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Sends queued chunks in order until the stream breaks, an ack times out, or stop.
  void SendPending(InsertStream& stream) ABSL_LOCKS_EXCLUDED(mu_);

  const WriterOptions options_;
  mutable absl::Mutex mu_;
  std::deque<Pending> queue_ ABSL_GUARDED_BY(mu_);
  size_t in_flight_ ABSL_GUARDED_BY(mu_) = 0;  // queue_[0, in_flight_) sent on this stream.
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  bool stream_broken_ ABSL_GUARDED_BY(mu_) = false;
  bool accept_gap_ ABSL_GUARDED_BY(mu_) = false;  // For the front chunk's next send.
  absl::Status error_ ABSL_GUARDED_BY(mu_);
  uint64_t next_sequence_ ABSL_GUARDED_BY(mu_) = 0;
  WriterStats stats_ ABSL_GUARDED_BY(mu_);
  grpc::ClientContext* context_ ABSL_GUARDED_BY(mu_) = nullptr;
  std::thread thread_;
};

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_WRITER_H_
