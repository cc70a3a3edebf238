#include "rpc/retry.h"

namespace rmarl {

Retry RetryFor(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kDeadlineExceeded:
      return Retry::kNow;
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kAborted:
    case absl::StatusCode::kCancelled:
    case absl::StatusCode::kInternal:
    case absl::StatusCode::kUnknown:
      return Retry::kAfterBackoff;
    default:
      return Retry::kNo;
  }
}

}  // namespace rmarl
