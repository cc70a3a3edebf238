// Shared by the libFuzzer harnesses: invariant checks that abort (libFuzzer then saves the
// input), the seed corpus each harness writes from real messages and files, and quiet
// logging.
#ifndef RMARL_FUZZ_FUZZ_UTIL_H_
#define RMARL_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "google/protobuf/stubs/logging.h"
#include "spdlog/spdlog.h"

// A property every accepted (or refused) input must keep; failing one is a finding.
#define FUZZ_CHECK(cond)                                                                   \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::fprintf(stderr, "fuzz invariant failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                                        \
    }                                                                                      \
  } while (0)

namespace rmarl::fuzz {

// (file name, bytes) of one seed input.
using Seeds = std::vector<std::pair<std::string, std::string>>;

inline std::string ReadFileOrDie(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "fuzz: cannot read %s\n", path.c_str());
    std::exit(2);
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Where harnesses write files: /dev/shm when there is one, since the durable writes they
// exercise fsync, which on a disk would cost more than the parsing under test.
inline std::filesystem::path ScratchDir() {
  std::error_code ec;
  if (std::filesystem::is_directory("/dev/shm", ec)) return "/dev/shm";
  return std::filesystem::temp_directory_path();
}

// A fresh folder of this process under ScratchDir(), made once per name.
inline std::string ScratchSubdir(const std::string& name) {
  const std::filesystem::path dir =
      ScratchDir() / ("rmarl_fuzz_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

// The files of a source-tree folder with extension `ext` (".json"), sorted.
inline std::vector<std::filesystem::path> SourceFiles(const std::string& folder,
                                                      const std::string& ext) {
  std::vector<std::filesystem::path> files;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(RMARL_SOURCE_DIR) + "/" + folder)) {
    if (e.path().extension() == ext) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// A file of the source tree (seeds come from the project's own configs, games and data).
inline std::string SourceFile(const std::string& relative) {
  return ReadFileOrDie(std::string(RMARL_SOURCE_DIR) + "/" + relative);
}

// What every harness's LLVMFuzzerInitialize does: silence the project's logs (a refused
// input is expected, not news), and, when RMARL_FUZZ_WRITE_SEEDS names a directory, write
// the seeds `make` returns there and exit.
inline void Initialize(const std::function<Seeds()>& make) {
  spdlog::set_level(spdlog::level::off);
  google::protobuf::SetLogHandler(nullptr);  // "invalid UTF-8" on every mutated string.
  const char* dir = std::getenv("RMARL_FUZZ_WRITE_SEEDS");
  if (dir == nullptr || *dir == '\0') return;
  const Seeds seeds = make();
  for (const auto& [name, bytes] : seeds) {
    const std::string path = std::string(dir) + "/" + name;
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
      std::exit(2);
    }
  }
  std::fprintf(stderr, "fuzz: wrote %zu seeds to %s\n", seeds.size(), dir);
  std::exit(0);
}

}  // namespace rmarl::fuzz

// Defines libFuzzer's entry points: LLVMFuzzerInitialize runs Initialize(make_seeds), and
// LLVMFuzzerTestOneInput calls test_one(data, size), which returns 0.
#define RMARL_FUZZ_HARNESS(make_seeds, test_one)                            \
  extern "C" int LLVMFuzzerInitialize(int*, char***) {                      \
    ::rmarl::fuzz::Initialize(make_seeds);                                  \
    return 0;                                                               \
  }                                                                         \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    return test_one(data, size);                                            \
  }

#endif  // RMARL_FUZZ_FUZZ_UTIL_H_
