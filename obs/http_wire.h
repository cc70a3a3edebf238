// The HTTP/1.1 text of HttpServer, apart from its sockets so that it can be tested alone:
// finding the end of a request head, parsing it (request line, the few headers the server
// reads, the query string with percent-decoding) and writing a `Connection: close` response.
// Pure functions; thread-safe.
#ifndef RMARL_OBS_HTTP_WIRE_H_
#define RMARL_OBS_HTTP_WIRE_H_

#include <cstddef>
#include <map>
#include <string>

#include "absl/strings/string_view.h"

namespace rmarl::obs {

struct RequestHead {
  std::string method;
  std::string path;                           // Percent-decoded, without the query.
  std::map<std::string, std::string> params;  // The query's parameters (the last of each).
  std::string authorization;                  // The first Authorization header ("" if none).
};

// The length of the request head at the start of `data` (through the blank line that ends it;
// a bare LF is taken for CRLF), or 0 while it is incomplete. Bytes before `from` were searched
// by an earlier call on a prefix of `data`: a head read in pieces is scanned once.
size_t RequestHeadLength(absl::string_view data, size_t from = 0);

// Parses a complete head. Returns 0 and fills *head, or the status to answer: 400 for a
// malformed head, 505 for a version other than HTTP/1.x.
int ParseRequestHead(absl::string_view text, RequestHead* head);

// %XX escapes decoded (a malformed one is kept as is); '+' is a space when plus_is_space (the
// query of a form, not a path).
std::string PercentDecode(absl::string_view s, bool plus_is_space);

// The whole response: status line, Content-Type (when not empty), Content-Length,
// Cache-Control: no-store (nothing here may be cached: metrics, the status of a run),
// `extra_headers` (each "Name: value\r\n"), Connection: close, and the body unless head_only.
std::string FormatResponse(int status, absl::string_view content_type, absl::string_view body,
                           absl::string_view extra_headers = "", bool head_only = false);

}  // namespace rmarl::obs

#endif  // RMARL_OBS_HTTP_WIRE_H_
