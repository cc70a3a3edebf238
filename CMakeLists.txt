# rmarl: distributed training service for robust multi-agent RL.
cmake_minimum_required(VERSION 3.25)
project(rmarl LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(RMARL_SANITIZE "" CACHE STRING "Sanitizers: empty, address (address+undefined) or thread")
option(RMARL_WERROR "Treat warnings in rmarl's own code as errors" OFF)
# The LibTorch targets: core/models, learner, actor, rmarlctl (its eval). OFF builds the
# engine and the replay server alone.
option(RMARL_WITH_TORCH "Build the LibTorch targets (learner, actor, rmarlctl)" ON)
if(RMARL_WITH_TORCH)
  # The Python module (python/, a shared object) links the static libraries: they must be
  # position-independent. -fno-semantic-interposition keeps GCC inlining and calling global
  # functions directly within a library, as without -fPIC (nothing here is interposed).
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()
option(RMARL_THREAD_SAFETY "Clang only: -Wthread-safety as errors (scripts/thread-safety-check.sh)" OFF)
# libFuzzer harnesses (fuzz/, scripts/fuzz.sh): clang only; every target is built with
# coverage instrumentation, AddressSanitizer and UBSan. Needs RMARL_WITH_TORCH=OFF.
option(RMARL_FUZZ "Clang only: build the libFuzzer harnesses of fuzz/" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# --- Dependencies: all from Debian bookworm packages (see scripts/setup.sh). -------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # The tests' HTTP(S) client (the server is obs/).
find_package(OpenSSL REQUIRED)  # SHA-256 of bearer tokens (gRPC links it anyway).
# The executables' allocator. glibc's malloc gives each thread its own arena and unmaps or
# re-carves the hundreds of KB-sized tensors an update allocates and frees each round, so the
# learner's agent threads paid page faults on most GEMM outputs (perf: 270k-620k faults in a
# 5,000-episode rmarl-train run, against 40k with jemalloc; figures in bench/RESULTS.md,
# "The allocator"). Sanitizer and fuzz builds keep the system allocator (they bring their own).
set(RMARL_MALLOC "jemalloc" CACHE STRING "Allocator linked into the executables: jemalloc or system")
add_library(rmarl_malloc INTERFACE)
if(RMARL_SANITIZE STREQUAL "address" OR RMARL_SANITIZE STREQUAL "thread" OR RMARL_FUZZ)
  set(RMARL_MALLOC "system")
endif()
if(RMARL_MALLOC STREQUAL "jemalloc")
  pkg_check_modules(JEMALLOC IMPORTED_TARGET jemalloc)
  if(NOT JEMALLOC_FOUND)
    message(FATAL_ERROR "RMARL_MALLOC=jemalloc: jemalloc.pc not found. Install libjemalloc-dev "
                        "(scripts/setup.sh does) or configure with -DRMARL_MALLOC=system")
  endif()
  target_link_libraries(rmarl_malloc INTERFACE PkgConfig::JEMALLOC)
elseif(NOT RMARL_MALLOC STREQUAL "system")
  message(FATAL_ERROR "RMARL_MALLOC must be 'jemalloc' or 'system', got '${RMARL_MALLOC}'")
endif()
if(RMARL_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

# --- Warnings and sanitizers for our own targets. ----------------------------------------
add_library(rmarl_warnings INTERFACE)
target_compile_options(rmarl_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(RMARL_WERROR)
  target_compile_options(rmarl_warnings INTERFACE -Werror)
endif()
if(RMARL_THREAD_SAFETY)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RMARL_THREAD_SAFETY needs clang (GCC ignores the annotations)")
  endif()
  target_compile_options(rmarl_warnings INTERFACE -Wthread-safety -Werror=thread-safety)
endif()
if(RMARL_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(RMARL_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT RMARL_SANITIZE STREQUAL "" AND NOT RMARL_SANITIZE STREQUAL "OFF")
  message(FATAL_ERROR "RMARL_SANITIZE must be '', 'address' or 'thread', got '${RMARL_SANITIZE}'")
endif()

if(RMARL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang" OR RMARL_WITH_TORCH)
    message(FATAL_ERROR "RMARL_FUZZ needs clang and RMARL_WITH_TORCH=OFF (scripts/fuzz.sh sets both)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include_directories(${PROJECT_SOURCE_DIR})

add_subdirectory(proto)
add_subdirectory(base)
add_subdirectory(envs)
add_subdirectory(codec)
add_subdirectory(config)
add_subdirectory(obs)
add_subdirectory(rpc)
add_subdirectory(replay)
add_subdirectory(tabular)
# learner/ and actor/: their network sides build without LibTorch; the rest needs it.
add_subdirectory(learner)
add_subdirectory(actor)
if(RMARL_WITH_TORCH)
  add_subdirectory(models)
  add_subdirectory(tools)
  add_subdirectory(python)  # The Python module (needs rmarl_eval, so LibTorch).
endif()
add_subdirectory(bench)
if(RMARL_FUZZ)
  add_subdirectory(fuzz)
endif()

enable_testing()
add_subdirectory(tests)
