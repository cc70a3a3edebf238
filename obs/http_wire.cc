#include "obs/http_wire.h"

#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace rmarl::obs {
namespace {

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

const char* Reason(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 201:
      return "Created";
    case 204:
      return "No Content";
    case 301:
      return "Moved Permanently";
    case 302:
      return "Found";
    case 304:
      return "Not Modified";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 429:
      return "Too Many Requests";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return "Status";
  }
}

// A header name is a token: no separators, controls or spaces (RFC 9110 5.1).
bool IsToken(absl::string_view s) {
  if (s.empty()) return false;
  for (const char c : s) {
    if (c <= ' ' || c >= 127 ||
        absl::string_view("\"(),/:;<=>?@[\\]{}").find(c) != absl::string_view::npos)
      return false;
  }
  return true;
}

}  // namespace

size_t RequestHeadLength(absl::string_view data, size_t from) {
  // Back up over the end of the earlier search, where a terminator may have begun.
  from = from > 2 ? from - 2 : 0;
  for (size_t i = data.find('\n', from); i != absl::string_view::npos; i = data.find('\n', i + 1)) {
    if (i + 1 < data.size() && data[i + 1] == '\n') return i + 2;
    if (i + 2 < data.size() && data[i + 1] == '\r' && data[i + 2] == '\n') return i + 3;
  }
  return 0;
}

std::string PercentDecode(absl::string_view s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && HexDigit(s[i + 1]) >= 0 && HexDigit(s[i + 2]) >= 0) {
      out.push_back(static_cast<char>(HexDigit(s[i + 1]) * 16 + HexDigit(s[i + 2])));
      i += 2;
    } else if (s[i] == '+' && plus_is_space) {
      out.push_back(' ');
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

int ParseRequestHead(absl::string_view text, RequestHead* head) {
  // RFC 9112 2.2: empty lines before the request line are to be ignored.
  while (absl::ConsumePrefix(&text, "\r\n") || absl::ConsumePrefix(&text, "\n")) {
  }
  std::vector<absl::string_view> lines = absl::StrSplit(text, '\n');
  for (absl::string_view& line : lines) absl::ConsumeSuffix(&line, "\r");
  const std::vector<absl::string_view> request_line = absl::StrSplit(lines[0], ' ');
  if (request_line.size() != 3 || !IsToken(request_line[0]) || request_line[1].empty()) return 400;
  if (!absl::StartsWith(request_line[2], "HTTP/")) return 400;
  if (!absl::StartsWith(request_line[2], "HTTP/1.")) return 505;
  absl::string_view target = request_line[1];
  // The absolute form (a request through a proxy): the path starts after the authority.
  if (absl::ConsumePrefix(&target, "http://") || absl::ConsumePrefix(&target, "https://")) {
    const size_t slash = target.find('/');
    target = slash == absl::string_view::npos ? "/" : target.substr(slash);
  }
  if (target.front() != '/') return 400;
  target = target.substr(0, target.find('#'));
  const size_t question = target.find('?');
  head->method = std::string(request_line[0]);
  head->path = PercentDecode(target.substr(0, question), /*plus_is_space=*/false);
  head->params.clear();
  if (question != absl::string_view::npos) {
    for (absl::string_view pair : absl::StrSplit(target.substr(question + 1), '&')) {
      if (pair.empty()) continue;
      const size_t eq = pair.find('=');
      head->params[PercentDecode(pair.substr(0, eq), true)] =
          eq == absl::string_view::npos ? "" : PercentDecode(pair.substr(eq + 1), true);
    }
  }
  head->authorization.clear();
  bool have_authorization = false;
  for (size_t i = 1; i < lines.size(); ++i) {
    const absl::string_view line = lines[i];
    if (line.empty()) continue;  // The blank line that ends the head.
    const size_t colon = line.find(':');
    // No obsolete line folding (a line that starts with a space): RFC 9112 5.2 lets a server
    // refuse it, and a folded Authorization could otherwise be read two ways.
    if (colon == absl::string_view::npos || !IsToken(line.substr(0, colon))) return 400;
    if (!have_authorization && absl::EqualsIgnoreCase(line.substr(0, colon), "authorization")) {
      head->authorization = std::string(absl::StripAsciiWhitespace(line.substr(colon + 1)));
      have_authorization = true;
    }
  }
  return 0;
}

std::string FormatResponse(int status, absl::string_view content_type, absl::string_view body,
                           absl::string_view extra_headers, bool head_only) {
  std::string out = absl::StrCat("HTTP/1.1 ", status, " ", Reason(status), "\r\n");
  if (!content_type.empty()) absl::StrAppend(&out, "Content-Type: ", content_type, "\r\n");
  absl::StrAppend(&out, "Content-Length: ", body.size(), "\r\nCache-Control: no-store\r\n",
                  extra_headers, "Connection: close\r\n\r\n");
  if (!head_only) out.append(body.data(), body.size());
  return out;
}

}  // namespace rmarl::obs
