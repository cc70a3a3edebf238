# rmarl_models: networks, Gumbel-softmax, weight (de)serialization, the algorithm checkpoint's
# layout and reader. LibTorch lives here and in
# the targets above it (learner, actor, tools), never in base, codec, config, rpc or replay.
# dense.cc calls sgemm from the BLAS LibTorch itself links (libblas.so.3, OpenBLAS's once
# libopenblas0-openmp is installed): the same kernels, without LibTorch's dispatch.
find_library(RMARL_BLAS_LIBRARY NAMES libblas.so.3 blas REQUIRED)
add_library(rmarl_models networks.cc gumbel.cc action_head.cc dense.cc weights.cc checkpoint.cc)
target_link_libraries(rmarl_models PUBLIC rmarl_base rmarl_proto rmarl_codec ${TORCH_LIBRARIES}
                      PRIVATE ${RMARL_BLAS_LIBRARY} rmarl_warnings)
target_include_directories(rmarl_models SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
