# rmarl_codec: the columnar transition layout (ColumnLayout, ColumnsOf), chunk validation and
# allocation, and the ChunkBuilder the actor and the trainer share. Depends on base and proto.
add_library(rmarl_codec columnar.cc chunk_builder.cc)
target_link_libraries(rmarl_codec PUBLIC rmarl_base rmarl_proto PRIVATE rmarl_warnings)
