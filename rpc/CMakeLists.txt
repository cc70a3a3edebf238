# rmarl_rpc: absl <-> gRPC status conversion, the retry classification, the channel factory.
# Depends on base and gRPC.
add_library(rmarl_rpc grpc_status.cc retry.cc)
target_link_libraries(rmarl_rpc PUBLIC rmarl_base gRPC::grpc++ PRIVATE rmarl_warnings)
