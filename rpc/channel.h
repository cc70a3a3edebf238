// The one place that builds gRPC channels and configures servers: message-size limits and
// keepalive on both sides, and a cap on concurrent streams per connection. Every client
// (actors, learner, rmarlctl, tests) and both servers go through here, so a limit set in
// the config's `limits` holds everywhere.
#ifndef RMARL_RPC_CHANNEL_H_
#define RMARL_RPC_CHANNEL_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/time/time.h"
#include "grpcpp/channel.h"
#include "grpcpp/server_builder.h"
#include "rmarl/v1/config.pb.h"
#include "rpc/security.h"

namespace rmarl {

struct RpcOptions {
  int64_t max_message_bytes = int64_t{64} << 20;  // Each direction (limits.max_message_bytes).
  absl::Duration keepalive_time = absl::Seconds(10);     // Ping an idle connection this often.
  absl::Duration keepalive_timeout = absl::Seconds(10);  // An unanswered ping closes it.
  int max_concurrent_streams = 256;  // Per connection, server side.
  int max_server_threads = 512;      // A server's threads (gRPC ResourceQuota): past it, calls
                                     // get RESOURCE_EXHAUSTED instead of a new thread.
  ClientSecurity security;           // Client side: TLS and the bearer token.
};

// The options `limits` sets (streams per connection: 4 x max_streams_per_method, one per
// streaming method), with `security` for the client side.
RpcOptions RpcOptionsFor(const v1::LimitsConfig& limits, ClientSecurity security = {});

// A channel to `address` with these limits and keepalive (pings also while no call is open,
// so a half-open connection is noticed within keepalive_time + keepalive_timeout). A bearer
// token goes only over TLS or to loopback: otherwise (CheckTokenTransport) the channel sends
// nothing, and every call fails with FAILED_PRECONDITION saying why.
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address,
                                           const RpcOptions& options = RpcOptions());

// Sleeps until `until`, or until `stop` (when given) returns true, checked every 100 ms,
// watching `channel` meanwhile (and asking it to connect). Retry loops back off with this,
// not with a plain sleep: a channel in TRANSIENT_FAILURE fails calls at once, and while no
// thread waits on it only gRPC's backup poller (every 5 s) drives its reconnection. A TLS
// handshake then takes several of those polls, and a connection that does come up is closed
// by its own keepalive when limits.keepalive_timeout_ms is below 5 s (no one reads the ping's
// ack): after a partition a client would not reconnect (scripts/netfault-test.sh).
void SleepWatchingChannel(grpc::Channel& channel, absl::Time until,
                          const std::function<bool()>& stop = {});

// Message sizes, keepalive (accepting the clients' pings at their rate, and closing a
// connection that pings faster), the stream cap and the thread quota.
void ConfigureServer(const RpcOptions& options, grpc::ServerBuilder* builder);

}  // namespace rmarl

#endif  // RMARL_RPC_CHANNEL_H_
