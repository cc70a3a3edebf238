# rmarl_codec: the columnar transition layout (ColumnLayout, ColumnsOf), chunk validation and
# allocation, the ChunkBuilder the actor and the trainer share, and the check of incoming
# weights (MatchWeights), and the policy export's file (policy_export.h). Depends on base and
# proto.
add_library(rmarl_codec columnar.cc chunk_builder.cc weights_check.cc policy_export.cc)
target_link_libraries(rmarl_codec PUBLIC rmarl_base rmarl_proto
                      PRIVATE absl::flat_hash_map absl::strings OpenSSL::Crypto rmarl_warnings)
