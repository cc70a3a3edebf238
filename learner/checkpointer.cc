#include "learner/checkpointer.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "base/file_util.h"
#include "base/status_macros.h"
#include "rpc/security.h"
#include "zlib.h"

namespace rmarl::learner {

Checkpointer::Checkpointer(std::string run_dir, SaveAlgorithmFn save, LoadAlgorithmFn load)
    : run_dir_(std::move(run_dir)), save_(std::move(save)), load_(std::move(load)) {}

namespace {

constexpr char kMagic[] = "RMLSTAT1";  // 8 bytes, the version in the last.
constexpr size_t kHeader = 8 + 4 + 8;

void PutLittleEndian(uint64_t v, int bytes, std::string* out) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

uint64_t GetLittleEndian(std::string_view in, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(in[i]);
  return v;
}

// SHA-256 of a whole file (the algorithm checkpoint: a few MB).
absl::StatusOr<std::string> FileDigest(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::DataLossError(absl::StrCat(path, ": cannot be read"));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read failed"));
  std::string digest = Sha256Hex(bytes);
  if (digest.empty()) return absl::InternalError(absl::StrCat(path, ": SHA-256 failed"));
  return digest;
}

uint32_t Crc32(std::string_view bytes) {
  return static_cast<uint32_t>(crc32(crc32(0L, Z_NULL, 0),
                                     reinterpret_cast<const Bytef*>(bytes.data()),
                                     static_cast<uInt>(bytes.size())));
}

}  // namespace

std::string FrameLearnerState(const v1::LearnerState& state) {
  const std::string payload = state.SerializeAsString();
  std::string out(kMagic, 8);
  PutLittleEndian(Crc32(payload), 4, &out);
  PutLittleEndian(payload.size(), 8, &out);
  return out + payload;
}

absl::StatusOr<v1::LearnerState> ParseLearnerState(std::string_view bytes,
                                                   const std::string& path) {
  auto loss = [&](const std::string& what) {
    return absl::DataLossError(absl::StrCat(path, ": ", what, "; move it and ", kAlgorithmFile,
                                            " aside to start fresh"));
  };
  if (bytes.empty()) return loss("empty (an interrupted write?)");
  if (bytes.size() < kHeader || bytes.substr(0, 8) != std::string_view(kMagic, 8)) {
    return loss("not a learner state file (no RMLSTAT1 header)");
  }
  const uint64_t length = GetLittleEndian(bytes.substr(12, 8), 8);
  if (length != bytes.size() - kHeader) {
    return loss(absl::StrCat("truncated or padded: the header says ", length,
                             " payload bytes, the file has ", bytes.size() - kHeader));
  }
  const std::string_view payload = bytes.substr(kHeader);
  if (GetLittleEndian(bytes.substr(8, 4), 4) != Crc32(payload)) {
    return loss("CRC mismatch (corrupt)");
  }
  v1::LearnerState state;
  if (!state.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    return loss("does not parse (corrupt)");
  }
  return state;
}

absl::Status Checkpointer::Save(const LearnerCounters& c) {
  absl::Status s = Write(c);
  absl::MutexLock lock(&mu_);
  if (s.ok()) {
    last_error_.clear();
  } else {
    ++failures_;
    last_error_ = std::string(s.message());
  }
  return s;
}

uint64_t Checkpointer::failures() const {
  absl::MutexLock lock(&mu_);
  return failures_;
}

std::string Checkpointer::last_error() const {
  absl::MutexLock lock(&mu_);
  return last_error_;
}

// The pair is committed by the state file: the algorithm goes to algorithm.ckpt.pending, the
// state (naming algorithm.ckpt, with the pending file's digest) replaces the old state, and
// only then does the pending file replace algorithm.ckpt. A crash before the state leaves the
// old pair (and a stray pending file); a crash after it leaves the new state and its pending
// file, which Resume renames into place. No crash leaves a state with the wrong network.
absl::Status Checkpointer::Write(const LearnerCounters& c) {
  const std::string algo_path = absl::StrCat(run_dir_, "/", kAlgorithmFile);
  const std::string pending = algo_path + kPendingSuffix;
  RMARL_RETURN_IF_ERROR(save_(pending));
  RMARL_ASSIGN_OR_RETURN(const std::string digest, FileDigest(pending));
  v1::LearnerState state;
  state.set_run_id(c.run_id);
  state.set_weights_version(c.weights_version);
  state.set_updates(c.updates);
  state.set_env_steps(c.env_steps);
  state.set_unix_time_ms(absl::ToUnixMillis(absl::Now()));
  state.set_algorithm_checkpoint(kAlgorithmFile);
  state.set_algorithm_sha256(digest);
  RMARL_RETURN_IF_ERROR(WriteFileAtomically(absl::StrCat(run_dir_, "/", kLearnerStateFile),
                                            FrameLearnerState(state)));
  RMARL_RETURN_IF_ERROR(CommitFileAtomically(pending, algo_path));
  absl::MutexLock lock(&mu_);
  last_ = absl::StrCat(algo_path, " at ", c.updates, " updates (",
                       absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", absl::Now(), absl::UTCTimeZone()),
                       ")");
  return absl::OkStatus();
}

absl::StatusOr<std::optional<v1::LearnerState>> Checkpointer::Resume() {
  const std::string path = absl::StrCat(run_dir_, "/", kLearnerStateFile);
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (ec) {  // EIO, EACCES: starting fresh would later overwrite a good checkpoint.
    return absl::InternalError(absl::StrCat(path, ": cannot stat (", ec.message(), ")"));
  }
  if (!exists) return std::optional<v1::LearnerState>();
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::DataLossError(absl::StrCat(path, ": cannot be read"));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  RMARL_ASSIGN_OR_RETURN(v1::LearnerState state, ParseLearnerState(bytes, path));
  if (!IsPlainFileName(state.algorithm_checkpoint())) {
    return absl::DataLossError(absl::StrCat(path, ": algorithm_checkpoint '",
                                            absl::CHexEscape(state.algorithm_checkpoint()),
                                            "' is not a file name inside the run directory"));
  }
  const std::string algo_path = absl::StrCat(run_dir_, "/", state.algorithm_checkpoint());
  RMARL_RETURN_IF_ERROR(MatchPair(state, path, algo_path));
  RMARL_ASSIGN_OR_RETURN(const uint64_t updates, load_(algo_path));
  state.set_updates(updates);
  absl::MutexLock lock(&mu_);
  last_ = absl::StrCat(run_dir_, "/", state.algorithm_checkpoint(), " (resumed at ",
                       state.updates(), " updates)");
  return std::optional<v1::LearnerState>(std::move(state));
}

absl::Status Checkpointer::MatchPair(const v1::LearnerState& state, const std::string& state_path,
                                     const std::string& algo_path) {
  const std::string pending = algo_path + kPendingSuffix;
  std::error_code ec;
  const bool has_pending = std::filesystem::exists(pending, ec);
  if (state.algorithm_sha256().empty()) {  // A state file from before the digest: as before.
    if (has_pending) std::filesystem::remove(pending, ec);
    return absl::OkStatus();
  }
  absl::StatusOr<std::string> digest = FileDigest(algo_path);
  if (digest.ok() && SameTokenDigest(*digest, state.algorithm_sha256())) {
    if (has_pending) std::filesystem::remove(pending, ec);  // A write that never committed.
    return absl::OkStatus();
  }
  if (has_pending) {  // The state committed, the rename did not happen: finish it.
    RMARL_ASSIGN_OR_RETURN(const std::string pending_digest, FileDigest(pending));
    if (SameTokenDigest(pending_digest, state.algorithm_sha256())) {
      return CommitFileAtomically(pending, algo_path);
    }
  }
  return absl::DataLossError(absl::StrCat(
      state_path, " and ", algo_path, " are not a pair: the state was written with an algorithm "
      "file of SHA-256 ", absl::CHexEscape(state.algorithm_sha256().substr(0, 64)), ", the file ",
      digest.ok() ? absl::StrCat("has ", *digest) : std::string(digest.status().message()),
      " (replaced by hand, or from another run?). Restore the pair, or move both aside to start "
      "fresh"));
}

std::string Checkpointer::last_checkpoint() const {
  absl::MutexLock lock(&mu_);
  return last_;
}

uint64_t FirstVersionAfterResume(uint64_t checkpointed_version, int64_t checkpoint_every_updates,
                                 int64_t publish_every_updates) {
  const uint64_t publish = static_cast<uint64_t>(std::max<int64_t>(publish_every_updates, 1));
  const uint64_t every = static_cast<uint64_t>(std::max<int64_t>(checkpoint_every_updates, 1));
  const uint64_t per_checkpoint = (every + publish - 1) / publish;
  return checkpointed_version + 2 * per_checkpoint;
}

}  // namespace rmarl::learner
