# rmarl_obs: observability without LibTorch or gRPC: TensorBoard event files (TFRecord framing,
# CRC-32C) and the metrics.csv/jsonl/event-file log of a run. Depends on base and the generated protos.
add_library(rmarl_obs crc32c.cc event_file.cc metrics_log.cc)
target_link_libraries(rmarl_obs PUBLIC rmarl_base rmarl_proto PRIVATE rmarl_warnings)
