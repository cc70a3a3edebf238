# rmarl_models: networks, Gumbel-softmax, weight (de)serialization (LibTorch lives here, in the
# algorithms and in the actor's policy only).
add_library(rmarl_models networks.cc gumbel.cc weights.cc)
target_link_libraries(rmarl_models PUBLIC rmarl_core ${TORCH_LIBRARIES} PRIVATE rmarl_warnings)
target_include_directories(rmarl_models SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
