// Durable file replacement: the one place that writes a file so that a crash leaves either the
// old or the new contents, never a torn file. Thread-compatible.
#ifndef RMARL_BASE_FILE_UTIL_H_
#define RMARL_BASE_FILE_UTIL_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"

namespace rmarl {

// Writes `bytes` to path + ".tmp", fsyncs it, renames it over `path` and fsyncs the
// directory. InternalError naming the step and the file on failure (the temp file is removed).
absl::Status WriteFileAtomically(const std::string& path, std::string_view bytes);

// The second half, for a temp file the caller wrote itself (a streamed checkpoint, a LibTorch
// archive): fsync `tmp`, rename it over `path`, fsync the directory. Removes `tmp` on failure.
absl::Status CommitFileAtomically(const std::string& tmp, const std::string& path);

// True for a name that denotes a file directly inside some directory: not empty, at most 255
// bytes, no '/' or NUL, and not "." or "..". For file names read from files (a learner state
// naming its algorithm file), so that such a name can never reach outside its directory or
// be cut short by the C library.
bool IsPlainFileName(std::string_view name);

// fsync of a directory (what makes a rename in it durable).
absl::Status SyncDirectory(const std::string& dir);

}  // namespace rmarl

#endif  // RMARL_BASE_FILE_UTIL_H_
