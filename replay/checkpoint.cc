#include "replay/checkpoint.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "codec/columnar.h"
#include "base/file_util.h"
#include "base/status_macros.h"

namespace rmarl::replay {
namespace {

constexpr char kMagic[] = "RMARLRC1";
constexpr char kEndMagic[] = "RMARLEND";
constexpr int kFormatVersion = 1;
constexpr uint64_t kMaxHeaderBytes = 64 << 20;

absl::Status Errno(const std::string& what, const std::string& path) {
  return absl::InternalError(absl::StrCat(what, " ", path, ": ", std::strerror(errno)));
}

// Appends bytes to a file descriptor, keeping a running CRC-32.
class Writer {
 public:
  Writer(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  absl::Status Write(const void* data, size_t n) {
    const char* p = static_cast<const char*>(data);
    crc_ = crc32_z(crc_, reinterpret_cast<const Bytef*>(p), n);
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) return Errno("write", path_);
      p += w;
      n -= static_cast<size_t>(w);
    }
    bytes_ += static_cast<int64_t>(p - static_cast<const char*>(data));
    return absl::OkStatus();
  }
  absl::Status WriteU64(uint64_t v) { return Write(&v, sizeof(v)); }
  absl::Status WriteMessage(const google::protobuf::Message& m) {
    const std::string bytes = m.SerializeAsString();
    RMARL_RETURN_IF_ERROR(WriteU64(bytes.size()));
    return Write(bytes.data(), bytes.size());
  }
  uint32_t crc() const { return static_cast<uint32_t>(crc_); }
  int64_t bytes() const { return bytes_; }

 private:
  int fd_;
  std::string path_;
  uLong crc_ = crc32(0L, Z_NULL, 0);
  int64_t bytes_ = 0;
};

// Reads a checkpoint file front to back with a running CRC-32; every short read is DataLoss.
class Reader {
 public:
  Reader(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  absl::Status Read(void* data, size_t n, const char* what) {
    char* p = static_cast<char*>(data);
    size_t left = n;
    while (left > 0) {
      const ssize_t r = ::read(fd_, p, left);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return Errno("read", path_);
      if (r == 0) {
        return absl::DataLossError(absl::StrCat(path_, ": truncated while reading ", what));
      }
      p += r;
      left -= static_cast<size_t>(r);
    }
    crc_ = crc32_z(crc_, static_cast<const Bytef*>(data), n);
    offset_ += static_cast<int64_t>(n);
    return absl::OkStatus();
  }
  int64_t offset() const { return offset_; }
  absl::Status ReadMessage(google::protobuf::Message* m, const char* what, uint64_t limit) {
    uint64_t len = 0;
    RMARL_RETURN_IF_ERROR(Read(&len, sizeof(len), what));
    if (len > limit) {
      return absl::DataLossError(absl::StrCat(path_, ": ", what, " length ", len, " is corrupt"));
    }
    std::string bytes(len, '\0');
    RMARL_RETURN_IF_ERROR(Read(bytes.data(), len, what));
    if (!m->ParseFromString(bytes)) {
      return absl::DataLossError(absl::StrCat(path_, ": ", what, " does not parse (corrupt)"));
    }
    return absl::OkStatus();
  }
  uint32_t crc() const { return static_cast<uint32_t>(crc_); }

 private:
  int fd_;
  std::string path_;
  uLong crc_ = crc32(0L, Z_NULL, 0);
  int64_t offset_ = 0;
};

absl::Status WriteBlocks(const Table& table, const TableSnapshot& snap, int64_t rows_per_block,
                         const CheckpointProgress& progress, Writer* w,
                         v1::ReplayCheckpointTrailer* trailer, int64_t* max_hold_us) {
  const std::vector<ColumnSpec>& cols = table.columns();
  std::vector<std::vector<char>> buffers;
  std::vector<char*> dest;
  for (const ColumnSpec& c : cols) {
    buffers.emplace_back(static_cast<size_t>(rows_per_block) * c.width * sizeof(float));
    dest.push_back(buffers.back().data());
  }
  uint64_t next = snap.first_row;
  int64_t rows = 0, blocks = 0;
  while (next < snap.end_row) {
    const absl::Time start = absl::Now();
    const auto [first, n] = table.CopyRows(next, snap.end_row, rows_per_block, dest);
    *max_hold_us = std::max(*max_hold_us, absl::ToInt64Microseconds(absl::Now() - start));
    if (n == 0) break;  // Everything left was evicted while we wrote.
    RMARL_RETURN_IF_ERROR(w->WriteU64(static_cast<uint64_t>(n)));
    RMARL_RETURN_IF_ERROR(w->WriteU64(first));
    for (size_t c = 0; c < cols.size(); ++c) {
      RMARL_RETURN_IF_ERROR(
          w->Write(dest[c], static_cast<size_t>(n) * cols[c].width * sizeof(float)));
    }
    next = first + static_cast<uint64_t>(n);
    rows += n;
    ++blocks;
    if (progress) progress(rows, static_cast<int64_t>(snap.end_row - snap.first_row));
  }
  trailer->set_rows(rows);
  trailer->set_blocks(blocks);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<v1::CheckpointInfo> WriteCheckpoint(const Table& table, const std::string& dir,
                                                   int64_t rows_per_block,
                                                   const CheckpointProgress& progress) {
  const absl::Time start = absl::Now();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("create_directories ", dir, ": ", ec.message()));
  const std::string path = absl::StrCat(dir, "/", kCheckpointFile);
  const std::string tmp = absl::StrCat(path, ".tmp");
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("open", tmp);
  const absl::Time snap_start = absl::Now();
  TableSnapshot snap = table.Snapshot();
  int64_t max_hold_us = absl::ToInt64Microseconds(absl::Now() - snap_start);
  snap.header.set_format_version(kFormatVersion);
  snap.header.set_unix_time_ms(absl::ToUnixMillis(absl::Now()));
  snap.header.set_rows_per_block(static_cast<int32_t>(rows_per_block));
  Writer w(fd, tmp);
  v1::ReplayCheckpointTrailer trailer;
  absl::Status s = w.Write(kMagic, 8);
  if (s.ok()) s = w.WriteMessage(snap.header);
  if (s.ok()) s = WriteBlocks(table, snap, rows_per_block, progress, &w, &trailer, &max_hold_us);
  if (s.ok()) {
    trailer.set_crc32(w.crc());
    const std::string bytes = trailer.SerializeAsString();
    s = w.Write(bytes.data(), bytes.size());
    if (s.ok()) s = w.WriteU64(bytes.size());
  }
  if (s.ok()) s = w.Write(kEndMagic, 8);
  if (::close(fd) != 0 && s.ok()) s = Errno("close", tmp);
  if (s.ok()) {
    s = CommitFileAtomically(tmp, path);  // fsync, rename, fsync the directory.
  } else {
    ::unlink(tmp.c_str());
  }
  if (!s.ok()) return s;
  v1::CheckpointInfo info;
  info.set_path(path);
  info.set_transitions(trailer.rows());
  info.set_bytes(w.bytes());
  info.set_duration_ms(absl::ToInt64Milliseconds(absl::Now() - start));
  info.set_max_lock_hold_us(max_hold_us);
  info.set_unix_time_ms(snap.header.unix_time_ms());
  info.set_crc32(trailer.crc32());
  return info;
}

namespace {

absl::Status CheckCompatible(const v1::ReplayCheckpointHeader& h, const Table& table,
                             const std::string& path) {
  if (h.format_version() != kFormatVersion) {
    return absl::FailedPreconditionError(
        absl::StrCat(path, ": format_version ", h.format_version(), " is not ", kFormatVersion));
  }
  if (absl::Status s = CheckSchema(table.options().schema, h.schema(), "checkpoint.schema");
      !s.ok()) {
    return absl::FailedPreconditionError(absl::StrCat(path, ": ", s.message()));
  }
  if (h.capacity() != table.options().capacity) {
    return absl::FailedPreconditionError(absl::StrCat(path, ": checkpoint.capacity ", h.capacity(),
                                                      " differs from replay.capacity ",
                                                      table.options().capacity));
  }
  const std::vector<ColumnSpec>& cols = table.columns();
  if (h.columns_size() != static_cast<int>(cols.size())) {
    return absl::FailedPreconditionError(absl::StrCat(
        path, ": checkpoint.columns has ", h.columns_size(), " columns, expected ", cols.size()));
  }
  for (size_t c = 0; c < cols.size(); ++c) {
    if (h.columns(c).name() != cols[c].name || h.columns(c).width() != cols[c].width) {
      return absl::FailedPreconditionError(
          absl::StrCat(path, ": checkpoint.columns[", c, "] is ", h.columns(c).name(), "/",
                       h.columns(c).width(), ", expected ", cols[c].name, "/", cols[c].width));
    }
  }
  return absl::OkStatus();
}

// Reads the trailer (which gives the row count) from the end of the file and where it starts.
absl::StatusOr<std::pair<v1::ReplayCheckpointTrailer, int64_t>> ReadTrailer(
    int fd, const std::string& path) {
  struct stat st;
  if (::fstat(fd, &st) != 0) return Errno("stat", path);
  const int64_t size = st.st_size;
  char tail[16];
  if (size < 32 || ::pread(fd, tail, 16, size - 16) != 16 ||
      std::memcmp(tail + 8, kEndMagic, 8) != 0) {
    return absl::DataLossError(
        absl::StrCat(path, ": truncated or not a replay checkpoint (no end marker; corrupt)"));
  }
  uint64_t len;
  std::memcpy(&len, tail, 8);
  if (len > 1024 || static_cast<int64_t>(len) > size - 32) {
    return absl::DataLossError(absl::StrCat(path, ": trailer length ", len, " is corrupt"));
  }
  std::string bytes(len, '\0');
  v1::ReplayCheckpointTrailer trailer;
  if (::pread(fd, bytes.data(), len, size - 16 - static_cast<int64_t>(len)) !=
          static_cast<ssize_t>(len) ||
      !trailer.ParseFromString(bytes)) {
    return absl::DataLossError(absl::StrCat(path, ": trailer does not parse (corrupt)"));
  }
  return std::make_pair(trailer, size - 16 - static_cast<int64_t>(len));
}

// A checkpoint holds only what Insert accepted: finite values, done and time_limit 0 or 1. A
// file whose CRC matches but whose rows do not (written by a broken or hostile program) is
// refused like a corrupt one, rather than fed to the learner.
absl::Status CheckRestoredColumn(const std::vector<char>& bytes, const ColumnSpec& col,
                                 const std::pair<size_t, size_t>& flags, size_t c,
                                 int64_t rows_before, const std::string& path) {
  const bool flag = c == flags.first || c == flags.second;
  const size_t n = bytes.size() / sizeof(float);
  for (size_t k = 0; k < n; ++k) {
    float v;
    std::memcpy(&v, bytes.data() + k * sizeof(float), sizeof(float));
    if (std::isfinite(v) && (!flag || v == 0.0f || v == 1.0f)) continue;
    return absl::DataLossError(absl::StrCat(
        path, ": row ", rows_before + static_cast<int64_t>(k) / col.width, " column ", col.name,
        " holds ", v, flag ? " (must be 0 or 1)" : " (not finite)", "; the checkpoint is corrupt"));
  }
  return absl::OkStatus();
}

// Rows evicted while the checkpoint was written leave a gap between two blocks; the rows on
// both sides are kept, renumbered so that they end where the header's total_inserts says (the
// order, which is all the FIFO needs, is preserved).
absl::Status ReadBlocks(Reader& r, const v1::ReplayCheckpointHeader& header,
                        const v1::ReplayCheckpointTrailer& trailer, Table* table,
                        const std::string& path) {
  if (trailer.rows() < 0 || trailer.rows() > table->options().capacity ||
      static_cast<uint64_t>(trailer.rows()) > header.total_inserts()) {
    return absl::DataLossError(absl::StrCat(path, ": trailer rows ", trailer.rows(),
                                            " exceed the capacity or total_inserts (corrupt)"));
  }
  table->BeginRestore(header.total_inserts() - static_cast<uint64_t>(trailer.rows()));
  const std::vector<ColumnSpec>& cols = table->columns();
  const ColumnLayout layout(table->options().schema);
  const std::pair<size_t, size_t> flags{static_cast<size_t>(layout.done()),
                                        static_cast<size_t>(layout.time_limit())};
  std::vector<std::vector<char>> buffers(cols.size());
  std::vector<const char*> src(cols.size());
  int64_t rows = 0;
  uint64_t expected_first = 0;
  for (int64_t b = 0; b < trailer.blocks(); ++b) {
    uint64_t n = 0, first = 0;
    RMARL_RETURN_IF_ERROR(r.Read(&n, 8, "block header"));
    RMARL_RETURN_IF_ERROR(r.Read(&first, 8, "block header"));
    // Unsigned comparisons: a count of 2^63 or more must not pass as a negative one.
    if (n == 0 || n > static_cast<uint64_t>(trailer.rows() - rows) ||
        n > static_cast<uint64_t>(table->options().capacity) ||
        (b > 0 && first < expected_first)) {
      return absl::DataLossError(absl::StrCat(path, ": block ", b, " header is corrupt"));
    }
    for (size_t c = 0; c < cols.size(); ++c) {
      buffers[c].resize(n * cols[c].width * sizeof(float));
      RMARL_RETURN_IF_ERROR(r.Read(buffers[c].data(), buffers[c].size(), "rows"));
      RMARL_RETURN_IF_ERROR(CheckRestoredColumn(buffers[c], cols[c], flags, c, rows, path));
      src[c] = buffers[c].data();
    }
    table->AppendRows(src, static_cast<int64_t>(n));
    rows += static_cast<int64_t>(n);
    expected_first = first + n;
  }
  if (rows != trailer.rows()) {
    return absl::DataLossError(
        absl::StrCat(path, ": ", rows, " rows, trailer says ", trailer.rows()));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status RestoreCheckpoint(const std::string& path, Table* table) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return absl::NotFoundError(absl::StrCat(path, ": ", std::strerror(errno)));
  absl::Status s = [&]() -> absl::Status {
    RMARL_ASSIGN_OR_RETURN(auto trailer_at, ReadTrailer(fd, path));
    const v1::ReplayCheckpointTrailer& trailer = trailer_at.first;
    Reader r(fd, path);
    char magic[8];
    RMARL_RETURN_IF_ERROR(r.Read(magic, 8, "magic"));
    if (std::memcmp(magic, kMagic, 8) != 0) {
      return absl::DataLossError(
          absl::StrCat(path, ": not a replay checkpoint (bad magic; corrupt)"));
    }
    v1::ReplayCheckpointHeader header;
    RMARL_RETURN_IF_ERROR(r.ReadMessage(&header, "header", kMaxHeaderBytes));
    RMARL_RETURN_IF_ERROR(CheckCompatible(header, *table, path));
    RMARL_RETURN_IF_ERROR(ReadBlocks(r, header, trailer, table, path));
    if (r.offset() != trailer_at.second) {
      return absl::DataLossError(absl::StrCat(path, ": rows end at byte ", r.offset(),
                                              ", the trailer starts at ", trailer_at.second,
                                              " (corrupt)"));
    }
    if (r.crc() != trailer.crc32()) {
      return absl::DataLossError(absl::StrCat(path, ": CRC-32 mismatch (file ", trailer.crc32(),
                                              ", computed ", r.crc(),
                                              "): the checkpoint is corrupt"));
    }
    return table->RestoreCounters(header);
  }();
  ::close(fd);
  return s;
}

}  // namespace rmarl::replay
