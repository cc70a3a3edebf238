# rmarl_rpc: absl <-> gRPC status conversion, the retry classification, the channel factory
# and server settings, TLS and per-role authorization (security.h), and the stream guards
# (stream counts, byte budget, idle watch), the HTTP port's security (http_security.h).
# Depends on base and gRPC.
add_library(rmarl_rpc grpc_status.cc retry.cc channel.cc security.cc stream_guard.cc
            http_security.cc)
target_link_libraries(rmarl_rpc PUBLIC rmarl_base rmarl_proto rmarl_obs gRPC::grpc++ absl::flat_hash_map
                      absl::synchronization PRIVATE rmarl_warnings OpenSSL::Crypto)

# The security flags shared by every binary (a separate library: a flag is defined once).
add_library(rmarl_security_flags security_flags.cc)
target_link_libraries(rmarl_security_flags PUBLIC rmarl_proto absl::flags PRIVATE rmarl_warnings)
