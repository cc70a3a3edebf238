#include "actor/ack_policy.h"

#include "absl/status/status.h"
#include "gtest/gtest.h"

namespace rmarl::actor {
namespace {

v1::InsertAck Ack(absl::StatusCode code, bool duplicate = false) {
  v1::InsertAck ack;
  ack.mutable_status()->set_code(static_cast<int>(code));
  ack.set_duplicate(duplicate);
  return ack;
}

TEST(AckPolicyTest, ClassifiesEveryOutcome) {
  using C = absl::StatusCode;
  EXPECT_EQ(ClassifyAck(Ack(C::kOk)), AckAction::kStored);
  EXPECT_EQ(ClassifyAck(Ack(C::kOk, /*duplicate=*/true)), AckAction::kStored);
  EXPECT_EQ(ClassifyAck(Ack(C::kOutOfRange)), AckAction::kResendWithGap);
  EXPECT_EQ(ClassifyAck(Ack(C::kDeadlineExceeded)), AckAction::kResendNow);
  // The server's "table closed (shutting down)" is UNAVAILABLE: transient, not permanent.
  EXPECT_EQ(ClassifyAck(Ack(C::kUnavailable)), AckAction::kResendAfterReconnect);
  EXPECT_EQ(ClassifyAck(Ack(C::kAborted)), AckAction::kResendAfterReconnect);
  // A full actor table or byte budget may have room later: back off, never exit.
  EXPECT_EQ(ClassifyAck(Ack(C::kResourceExhausted)), AckAction::kResendAfterReconnect);
  EXPECT_EQ(ClassifyAck(Ack(C::kInvalidArgument)), AckAction::kFail);
  EXPECT_EQ(ClassifyAck(Ack(C::kFailedPrecondition)), AckAction::kFail);
  v1::InsertAck unknown_code;
  unknown_code.mutable_status()->set_code(99);  // Not a canonical code: never retried.
  EXPECT_EQ(ClassifyAck(unknown_code), AckAction::kFail);
}

}  // namespace
}  // namespace rmarl::actor
