// TensorBoard event files (events.out.tfevents.*): TFRecord framing (little-endian uint64
// length, masked CRC-32C of the length, the record, masked CRC-32C of the record) around
// serialized TfEvent messages. The first record carries file_version "brain.Event:2"; every
// later one a Summary of simple_value scalars at a step. TensorBoard reads the directory.
// Not thread-safe.
#ifndef RMARL_OBS_EVENT_FILE_H_
#define RMARL_OBS_EVENT_FILE_H_

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace rmarl::obs {

// One TFRecord frame around `record`.
std::string FrameRecord(absl::string_view record);

// Reads the frames of `contents` back, checking both CRCs of each; an error names the
// record's index and byte offset. For tests and tools (rmarlctl has no TensorBoard).
absl::StatusOr<std::vector<std::string>> ParseRecords(absl::string_view contents);

class EventFileWriter {
 public:
  // Creates `dir` if needed and DIR/events.out.tfevents.<unix seconds>.<host>.<pid> (with a
  // ".<k>" suffix if that exists: never overwrites), and writes the file-version record.
  static absl::StatusOr<std::unique_ptr<EventFileWriter>> Create(const std::string& dir);
  ~EventFileWriter();
  EventFileWriter(const EventFileWriter&) = delete;
  EventFileWriter& operator=(const EventFileWriter&) = delete;

  // One event at `step` (wall_time: seconds since the epoch) with one scalar per entry,
  // written through to the file (flushed: TensorBoard sees it while the run goes).
  absl::Status WriteScalars(int64_t step, double wall_time,
                            const std::vector<std::pair<std::string, double>>& scalars);

  const std::string& path() const { return path_; }

 private:
  EventFileWriter(std::string path, FILE* f) : path_(std::move(path)), file_(f) {}
  absl::Status Append(const std::string& record);

  std::string path_;
  FILE* file_;
};

}  // namespace rmarl::obs

#endif  // RMARL_OBS_EVENT_FILE_H_
