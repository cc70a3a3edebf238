// MetricsLog: the run directory's training curves, one row per log tick, written three ways
// with the same columns: metrics.csv (header + rows), metrics.jsonl (one object per row) and
// a TensorBoard event file (one simple_value scalar per column, at step = the row's step).
// Each row is flushed as it is written. Not thread-safe.
#ifndef RMARL_OBS_METRICS_LOG_H_
#define RMARL_OBS_METRICS_LOG_H_

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "obs/event_file.h"

namespace rmarl::obs {

struct MetricColumn {
  std::string name;
  int decimals = 6;  // In the csv and jsonl; < 0 prints an integer.
};

class MetricsLog {
 public:
  // Opens DIR/metrics.csv and DIR/metrics.jsonl and a new event file in DIR. With `append`,
  // a metrics.csv whose header equals `columns` is continued (a resumed run keeps its curve);
  // a metrics.csv with other columns (the code changed) is renamed to metrics.prev<K>.csv, with
  // its jsonl, and both files start afresh; without `append` they are overwritten.
  static absl::StatusOr<std::unique_ptr<MetricsLog>> Open(const std::string& dir,
                                                          std::vector<MetricColumn> columns,
                                                          bool append = false);
  ~MetricsLog();
  MetricsLog(const MetricsLog&) = delete;
  MetricsLog& operator=(const MetricsLog&) = delete;

  // One row: values.size() must equal the number of columns.
  absl::Status Append(int64_t step, const std::vector<double>& values);

  const std::vector<MetricColumn>& columns() const { return columns_; }

 private:
  MetricsLog() = default;

  std::string dir_;
  std::vector<MetricColumn> columns_;
  FILE* csv_ = nullptr;
  FILE* jsonl_ = nullptr;
  std::unique_ptr<EventFileWriter> events_;
};

}  // namespace rmarl::obs

#endif  // RMARL_OBS_METRICS_LOG_H_
