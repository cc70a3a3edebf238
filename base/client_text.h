// Client-supplied text made safe for a log line or an error message: at most `max_bytes` of
// the input, every byte outside printable ASCII written as an escape (\n, \r, \t, \\, \xNN),
// so a client can neither forge a log line (a newline and a timestamp of its choosing) nor
// grow a log or an error by the size of what it sent. A cut string ends with "...(N bytes)".
#ifndef RMARL_BASE_CLIENT_TEXT_H_
#define RMARL_BASE_CLIENT_TEXT_H_

#include <cstddef>
#include <string>

#include "absl/strings/string_view.h"

namespace rmarl {

inline constexpr size_t kClientTextBytes = 128;

std::string ClientText(absl::string_view text, size_t max_bytes = kClientTextBytes);

}  // namespace rmarl

#endif  // RMARL_BASE_CLIENT_TEXT_H_
