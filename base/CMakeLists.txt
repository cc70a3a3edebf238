# rmarl_base: status macros, logging (client text escaped, per-peer line limits), backoff, stop
# signal, text-format parsing, the seedable Rng, durable file writes, malloc tuning, --help.
# Depends on Abseil, spdlog and protobuf only.
add_library(rmarl_base logging.cc text_proto.cc rng.cc file_util.cc malloc_tuning.cc cli_help.cc
            client_text.cc log_limiter.cc)
target_link_libraries(rmarl_base
  PUBLIC absl::status absl::statusor absl::strings absl::str_format absl::time absl::random_random
         absl::synchronization absl::flat_hash_map spdlog::spdlog
         protobuf::libprotobuf
  PRIVATE absl::flags absl::flags_reflection rmarl_warnings)
target_compile_definitions(rmarl_base PUBLIC SPDLOG_ACTIVE_LEVEL=SPDLOG_LEVEL_DEBUG)
# The engine's reward noise draws from Rng::Normal: keep its arithmetic exactly as the envs'.
set_source_files_properties(rng.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-fast-math")
