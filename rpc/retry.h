// The one answer to "should this be tried again?" for a status from an RPC, or for an item a
// server refused with a status (an Insert ack). Pure functions; thread-safe.
#ifndef RMARL_RPC_RETRY_H_
#define RMARL_RPC_RETRY_H_

#include "absl/status/status.h"

namespace rmarl {

enum class Retry {
  kNo,            // The request itself is wrong (INVALID_ARGUMENT, FAILED_PRECONDITION, ...).
  kNow,           // DEADLINE_EXCEEDED: the server held it past its deadline (a rate limiter
                  // wait), nothing is broken: send it again at once.
  kAfterBackoff,  // UNAVAILABLE, ABORTED, CANCELLED, INTERNAL, UNKNOWN: transport or server
                  // trouble: reconnect after a backoff and send it again.
};

// OK maps to kNo (nothing to retry). OUT_OF_RANGE (a sequence gap) is the writer's own case
// and maps to kNo here.
Retry RetryFor(absl::StatusCode code);

inline bool IsRetryable(absl::StatusCode code) { return RetryFor(code) != Retry::kNo; }

}  // namespace rmarl

#endif  // RMARL_RPC_RETRY_H_
