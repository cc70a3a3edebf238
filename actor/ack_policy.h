// What the writer does with one InsertAck: a pure classification, so that the policy is
// tested without a server (tests/actor/ack_policy_test.cc).
#ifndef RMARL_ACTOR_ACK_POLICY_H_
#define RMARL_ACTOR_ACK_POLICY_H_

#include "rmarl/v1/replay.pb.h"

namespace rmarl::actor {

enum class AckAction {
  kStored,                // OK (a duplicate too): pop the chunk.
  kResendWithGap,         // OUT_OF_RANGE: the server restarted from an older checkpoint and
                          // lost acked chunks; resend with accept_gap (the loss is explicit).
  kResendNow,             // DEADLINE_EXCEEDED: held by the rate limiter past its timeout.
  kResendAfterReconnect,  // Transient server or transport trouble, or RESOURCE_EXHAUSTED (the
                          // server's actor table or byte budget is full for now).
  kFail,                  // Anything else (INVALID_ARGUMENT: the schema): permanent.
};

AckAction ClassifyAck(const v1::InsertAck& ack);

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_ACK_POLICY_H_
