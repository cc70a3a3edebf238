#include "actor/ack_policy.h"

#include "rpc/retry.h"

namespace rmarl::actor {

AckAction ClassifyAck(const v1::InsertAck& ack) {
  const auto code = static_cast<absl::StatusCode>(ack.status().code());
  if (code == absl::StatusCode::kOk) return AckAction::kStored;
  if (code == absl::StatusCode::kOutOfRange) return AckAction::kResendWithGap;
  // The server's actor table or byte budget is full: it may have room later (dead actors
  // expire, streams end), so back off and resend rather than give up.
  if (code == absl::StatusCode::kResourceExhausted) return AckAction::kResendAfterReconnect;
  switch (RetryFor(code)) {
    case Retry::kNow:
      return AckAction::kResendNow;
    case Retry::kAfterBackoff:
      return AckAction::kResendAfterReconnect;
    case Retry::kNo:
      break;
  }
  return AckAction::kFail;
}

}  // namespace rmarl::actor
