// `--help` for rmarl's binaries: usage and flags on stdout, exit 0 (Abseil's own handler lists
// every linked flag, gRPC's included, and exits 1). Call before absl::ParseCommandLine.
#ifndef RMARL_BASE_CLI_HELP_H_
#define RMARL_BASE_CLI_HELP_H_

#include <string>
#include <vector>

namespace rmarl {

// True when argv (before a "--") holds --help, -help or -h.
bool HelpRequested(int argc, char** argv);

// `usage` and then each named flag with its help text and default, in the given order, as
// "  --name=DEFAULT  help". Names that are not defined flags are skipped.
std::string HelpText(const std::string& usage, const std::vector<std::string>& flags);

// The names of the flags defined in source files whose path contains one of `files`
// (e.g. "learner/train_main.cc", "rpc/security_flags.cc"), sorted.
std::vector<std::string> FlagsDefinedIn(const std::vector<std::string>& files);

// If HelpRequested: prints HelpText(usage, flags) to stdout and exits 0.
void ExitWithHelpIfRequested(int argc, char** argv, const std::string& usage,
                             const std::vector<std::string>& flags);

}  // namespace rmarl

#endif  // RMARL_BASE_CLI_HELP_H_
