#include "rpc/retry.h"

#include "gtest/gtest.h"

namespace rmarl {
namespace {

TEST(RetryTest, EveryCanonicalCodeHasItsClass) {
  using C = absl::StatusCode;
  EXPECT_EQ(RetryFor(C::kDeadlineExceeded), Retry::kNow);
  for (C c : {C::kUnavailable, C::kAborted, C::kCancelled, C::kInternal, C::kUnknown}) {
    EXPECT_EQ(RetryFor(c), Retry::kAfterBackoff) << absl::StatusCodeToString(c);
    EXPECT_TRUE(IsRetryable(c));
  }
  for (C c : {C::kOk, C::kInvalidArgument, C::kFailedPrecondition, C::kNotFound,
              C::kAlreadyExists, C::kPermissionDenied, C::kUnauthenticated, C::kOutOfRange,
              C::kUnimplemented, C::kDataLoss, C::kResourceExhausted}) {
    EXPECT_EQ(RetryFor(c), Retry::kNo) << absl::StatusCodeToString(c);
    EXPECT_FALSE(IsRetryable(c));
  }
}

}  // namespace
}  // namespace rmarl
