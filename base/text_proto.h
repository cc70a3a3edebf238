// Protobuf text-format parsing with errors as "source:line:column: message".
#ifndef RMARL_BASE_TEXT_PROTO_H_
#define RMARL_BASE_TEXT_PROTO_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "google/protobuf/message.h"

namespace rmarl {

// Merges `text` into `out`. Unknown fields, syntax errors and deprecation warnings are all
// errors; the message names `source` and every offending line and column.
absl::Status MergeTextProto(const std::string& text, const std::string& source,
                            google::protobuf::Message* out);

// Reads the whole file at `path`; NotFound naming the path when it cannot be opened.
absl::StatusOr<std::string> ReadTextFile(const std::string& path);

}  // namespace rmarl

#endif  // RMARL_BASE_TEXT_PROTO_H_
