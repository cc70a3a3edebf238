// The one place that converts between absl::Status and grpc::Status (same canonical codes).
#ifndef RMARL_RPC_GRPC_STATUS_H_
#define RMARL_RPC_GRPC_STATUS_H_

#include "absl/status/status.h"
#include "grpcpp/support/status.h"

namespace rmarl {

grpc::Status ToGrpcStatus(const absl::Status& status);
absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace rmarl

#endif  // RMARL_RPC_GRPC_STATUS_H_
