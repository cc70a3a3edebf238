# rmarl_rpc: absl <-> gRPC status conversion, the retry classification, the channel factory
# and server settings, and the stream guards (stream counts, byte budget, idle watch).
# Depends on base and gRPC.
add_library(rmarl_rpc grpc_status.cc retry.cc channel.cc stream_guard.cc)
target_link_libraries(rmarl_rpc PUBLIC rmarl_base rmarl_proto gRPC::grpc++ absl::flat_hash_map
                      absl::synchronization PRIVATE rmarl_warnings)
