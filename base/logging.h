// Named spdlog loggers ("env", "replay", "learner", "actor", "tools"), set up once per main.
// Thread-safe: spdlog's registry is internally synchronized; GetLogger never returns null.
#ifndef RMARL_BASE_LOGGING_H_
#define RMARL_BASE_LOGGING_H_

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "spdlog/spdlog.h"

namespace rmarl {

// Sets the default level for every rmarl logger from a name ("trace", "debug", "info",
// "warn", "error", "off"). Returns InvalidArgument naming the flag value if unknown.
absl::Status InitLogging(const std::string& level);

// Returns the named stderr logger, creating it on first use.
std::shared_ptr<spdlog::logger> GetLogger(const std::string& name);

}  // namespace rmarl

#endif  // RMARL_BASE_LOGGING_H_
