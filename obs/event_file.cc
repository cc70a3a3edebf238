#include "obs/event_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "obs/crc32c.h"
#include "rmarl/v1/tfevent.pb.h"

namespace rmarl::obs {
namespace {

void PutLe(uint64_t v, int bytes, std::string* out) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

uint64_t GetLe(absl::string_view s) {
  uint64_t v = 0;
  for (size_t i = 0; i < s.size(); ++i) v |= uint64_t{static_cast<unsigned char>(s[i])} << (8 * i);
  return v;
}

}  // namespace

std::string FrameRecord(absl::string_view record) {
  std::string out;
  out.reserve(record.size() + 16);
  PutLe(record.size(), 8, &out);
  PutLe(MaskCrc(Crc32c(absl::string_view(out.data(), 8))), 4, &out);
  out.append(record.data(), record.size());
  PutLe(MaskCrc(Crc32c(record)), 4, &out);
  return out;
}

absl::StatusOr<std::vector<std::string>> ParseRecords(absl::string_view contents) {
  std::vector<std::string> records;
  size_t off = 0;
  while (off < contents.size()) {
    const std::string where = absl::StrCat("record ", records.size(), " at byte ", off);
    if (contents.size() - off < 12) return absl::DataLossError(absl::StrCat(where, ": truncated header"));
    const absl::string_view len_bytes = contents.substr(off, 8);
    const uint64_t len = GetLe(len_bytes);
    if (UnmaskCrc(static_cast<uint32_t>(GetLe(contents.substr(off + 8, 4)))) != Crc32c(len_bytes))
      return absl::DataLossError(absl::StrCat(where, ": length CRC mismatch"));
    if (contents.size() - off - 12 < len + 4)
      return absl::DataLossError(absl::StrCat(where, ": truncated data (length ", len, ")"));
    const absl::string_view data = contents.substr(off + 12, len);
    if (UnmaskCrc(static_cast<uint32_t>(GetLe(contents.substr(off + 12 + len, 4)))) != Crc32c(data))
      return absl::DataLossError(absl::StrCat(where, ": data CRC mismatch"));
    records.emplace_back(data);
    off += 16 + len;
  }
  return records;
}

absl::StatusOr<std::unique_ptr<EventFileWriter>> EventFileWriter::Create(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("event file: ", dir, ": ", ec.message()));
  char host[256] = "localhost";
  (void)gethostname(host, sizeof(host) - 1);
  host[sizeof(host) - 1] = '\0';
  const std::string base = absl::StrCat(dir, "/events.out.tfevents.", absl::ToUnixSeconds(absl::Now()),
                                        ".", host, ".", getpid());
  // Never overwrite: a second writer within the same second and process gets a suffix.
  std::string path = base;
  FILE* f = nullptr;
  for (int k = 1; k <= 1000; ++k) {
    f = std::fopen(path.c_str(), "wbx");
    if (f != nullptr || errno != EEXIST) break;
    path = absl::StrCat(base, ".", k);
  }
  if (f == nullptr)
    return absl::InternalError(absl::StrCat("event file: ", path, ": ", std::strerror(errno)));
  std::unique_ptr<EventFileWriter> w(new EventFileWriter(path, f));
  v1::TfEvent version;
  version.set_wall_time(absl::ToDoubleSeconds(absl::Now() - absl::UnixEpoch()));
  version.set_file_version("brain.Event:2");
  if (absl::Status s = w->Append(version.SerializeAsString()); !s.ok()) return s;
  return w;
}

EventFileWriter::~EventFileWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

absl::Status EventFileWriter::WriteScalars(
    int64_t step, double wall_time, const std::vector<std::pair<std::string, double>>& scalars) {
  v1::TfEvent e;
  e.set_wall_time(wall_time);
  e.set_step(step);
  v1::TfSummary* summary = e.mutable_summary();
  for (const auto& [tag, value] : scalars) {
    v1::TfSummaryValue* v = summary->add_value();
    v->set_tag(tag);
    v->set_simple_value(static_cast<float>(value));
  }
  return Append(e.SerializeAsString());
}

absl::Status EventFileWriter::Append(const std::string& record) {
  const std::string frame = FrameRecord(record);
  if (std::fwrite(frame.data(), 1, frame.size(), file_) != frame.size() || std::fflush(file_) != 0)
    return absl::InternalError(absl::StrCat("event file: ", path_, ": ", std::strerror(errno)));
  return absl::OkStatus();
}

}  // namespace rmarl::obs
