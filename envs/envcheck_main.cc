// rmarl-envcheck FILE... : replays reference MPE trajectories (golden JSON schema v1) through
// the C++ engine and prints, per file, the max abs deviation per quantity and PASS/FAIL.
// Exit status: 0 if every file passes, 1 if any fails or cannot be read, 2 on bad usage.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "envs/golden.h"
#include "envs/parity.h"

namespace {

constexpr char kUsage[] =
    "usage: rmarl-envcheck [--tolerance=1e-9] FILE...\n"
    "Replays each reference trajectory file through the engine and reports the maximum\n"
    "absolute deviation per quantity. Exit 0 only if every file passes.\n";

}  // namespace

int main(int argc, char** argv) {
  double tolerance = 1e-9;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (absl::StartsWith(arg, "--tolerance=")) {
      if (!absl::SimpleAtod(arg.substr(12), &tolerance) || !(tolerance >= 0)) {
        std::fprintf(stderr, "--tolerance: expected a number >= 0, got '%s'\n", arg.c_str() + 12);
        return 2;
      }
      continue;
    }
    if (absl::StartsWith(arg, "--")) {
      std::fprintf(stderr, "unknown flag '%s'\n%s", arg.c_str(), kUsage);
      return 2;
    }
    files.push_back(arg);
  }
  if (files.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  int failed = 0;
  for (const std::string& file : files) {
    absl::StatusOr<rmarl::envs::GoldenEpisode> ep = rmarl::envs::LoadGoldenEpisode(file);
    absl::StatusOr<rmarl::envs::ParityReport> report =
        ep.ok() ? rmarl::envs::CheckParity(*ep, tolerance) : ep.status();
    if (!report.ok()) {
      std::printf("%s: FAIL (error: %s)\n", file.c_str(), report.status().ToString().c_str());
      ++failed;
      continue;
    }
    std::printf("%s: %s", file.c_str(), rmarl::envs::FormatReport(*report).c_str());
    if (!report->passed) ++failed;
  }
  std::printf("%d of %zu file(s) passed\n", static_cast<int>(files.size()) - failed, files.size());
  return failed == 0 ? 0 : 1;
}
