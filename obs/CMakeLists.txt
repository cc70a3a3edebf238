# rmarl_obs: observability without LibTorch or gRPC: TensorBoard event files (TFRecord framing,
# CRC-32C), the metrics.csv/jsonl/event-file log of a run, Prometheus text exposition and
# histograms, and the HTTP(S) server of /metrics and the dashboard (its own poll loop and OpenSSL,
# so that slow clients hold no worker). Depends on base and the generated protos.
add_library(rmarl_obs crc32c.cc event_file.cc metrics_log.cc prometheus.cc http_server.cc
            http_wire.cc tls_server_context.cc)
target_link_libraries(rmarl_obs PUBLIC rmarl_base rmarl_proto
                      PRIVATE OpenSSL::SSL OpenSSL::Crypto rmarl_warnings)
