// The security flags every binary has (rmarl-replay, rmarl-learner, rmarl-actor, rmarlctl):
// --tls_cert, --tls_key, --tls_ca, --token_file, --tokens_file, --allow_insecure_remote,
// --allow_unauthenticated.
// Each one given overrides the config's security field of the same name.
#ifndef RMARL_RPC_SECURITY_FLAGS_H_
#define RMARL_RPC_SECURITY_FLAGS_H_

#include "rmarl/v1/config.pb.h"

namespace rmarl {

void ApplySecurityFlags(v1::SecurityConfig* security);

}  // namespace rmarl

#endif  // RMARL_RPC_SECURITY_FLAGS_H_
