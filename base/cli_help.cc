#include "base/cli_help.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "absl/flags/commandlineflag.h"
#include "absl/flags/reflection.h"
#include "absl/strings/str_cat.h"

namespace rmarl {

bool HelpRequested(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strcmp(a, "--") == 0) return false;
    if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-help") == 0 || std::strcmp(a, "-h") == 0)
      return true;
  }
  return false;
}

std::string HelpText(const std::string& usage, const std::vector<std::string>& flags) {
  std::string out = usage;
  if (!out.empty() && out.back() != '\n') out += '\n';
  const auto all = absl::GetAllFlags();
  bool any = false;
  for (const std::string& name : flags) {
    const auto it = all.find(name);
    if (it == all.end()) continue;
    if (!any) absl::StrAppend(&out, "\nflags:\n");
    any = true;
    const absl::CommandLineFlag& f = *it->second;
    std::string left = absl::StrCat("  --", f.Name(), "=", f.DefaultValue());
    if (left.size() < 30) left.resize(30, ' ');
    absl::StrAppend(&out, left, "  ", f.Help(), "\n");
  }
  return out;
}

std::vector<std::string> FlagsDefinedIn(const std::vector<std::string>& files) {
  std::vector<std::string> names;
  for (const auto& [name, flag] : absl::GetAllFlags()) {
    const std::string file = flag->Filename();
    for (const std::string& f : files) {
      if (file.find(f) != std::string::npos) {
        names.emplace_back(name);
        break;
      }
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

void ExitWithHelpIfRequested(int argc, char** argv, const std::string& usage,
                             const std::vector<std::string>& flags) {
  if (!HelpRequested(argc, argv)) return;
  const std::string text = HelpText(usage, flags);
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
  std::exit(0);
}

}  // namespace rmarl
