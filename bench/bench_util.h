// Helpers shared by the benchmark drivers: medians and --name=value flag parsing.
#ifndef RMARL_BENCH_BENCH_UTIL_H_
#define RMARL_BENCH_BENCH_UTIL_H_

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"

namespace rmarl::bench {

inline double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Parses --name=value flags into positive integers or strings; prints the bad flag and
// `usage` to stderr and returns false on anything else.
inline bool ParseFlags(int argc, char** argv, const std::map<std::string, int64_t*>& ints,
                       const std::map<std::string, std::string*>& strings, const char* usage) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const size_t eq = a.find('=');
    bool ok = eq != std::string::npos;
    if (ok) {
      const std::string key = a.substr(0, eq), value = a.substr(eq + 1);
      if (auto it = ints.find(key); it != ints.end()) {
        ok = absl::SimpleAtoi(value, it->second) && *it->second > 0;
      } else if (auto st = strings.find(key); st != strings.end()) {
        *st->second = value;
      } else {
        ok = false;
      }
    }
    if (!ok) {
      std::fprintf(stderr, "bad flag '%s'\nusage: %s\n", a.c_str(), usage);
      return false;
    }
  }
  return true;
}

}  // namespace rmarl::bench

#endif  // RMARL_BENCH_BENCH_UTIL_H_
