#include "obs/metrics_log.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "base/status_macros.h"

namespace rmarl::obs {
namespace {

std::string Format(double v, int decimals) {
  if (!std::isfinite(v)) return "nan";  // Keeps the csv numeric for every reader.
  if (decimals < 0) return absl::StrFormat("%d", static_cast<int64_t>(std::llround(v)));
  return absl::StrFormat("%.*f", decimals, v);
}

// Renames metrics.csv and metrics.jsonl to metrics.prev<K>.* (the first free K), so that a
// resumed run whose columns changed starts its files afresh without losing the old curve.
absl::Status KeepAside(const std::string& dir) {
  namespace fs = std::filesystem;
  for (int k = 1; k < 10000; ++k) {
    const std::string stem = absl::StrCat(dir, "/metrics.prev", k);
    if (fs::exists(stem + ".csv") || fs::exists(stem + ".jsonl")) continue;
    for (const char* ext : {".csv", ".jsonl"}) {
      std::error_code ec;
      const std::string from = absl::StrCat(dir, "/metrics", ext);
      if (!fs::exists(from)) continue;
      fs::rename(from, stem + ext, ec);
      if (ec) {
        return absl::InternalError(
            absl::StrCat("cannot keep ", from, " aside as ", stem, ext, ": ", ec.message()));
      }
    }
    return absl::OkStatus();
  }
  return absl::ResourceExhaustedError(absl::StrCat(dir, " holds 9999 metrics.prev files"));
}

}  // namespace

absl::StatusOr<std::unique_ptr<MetricsLog>> MetricsLog::Open(const std::string& dir,
                                                             std::vector<MetricColumn> columns,
                                                             bool append) {
  std::unique_ptr<MetricsLog> log(new MetricsLog());
  log->dir_ = dir;
  log->columns_ = std::move(columns);
  {
    auto events = EventFileWriter::Create(dir);
    if (!events.ok()) return events.status();
    log->events_ = std::move(*events);
  }
  std::vector<std::string> names;
  for (const MetricColumn& c : log->columns_) names.push_back(c.name);
  const std::string header = absl::StrJoin(names, ",");
  const std::string csv_path = dir + "/metrics.csv";
  bool keep = false;
  if (append) {
    std::ifstream in(csv_path);
    std::string first;
    const bool exists = in && std::getline(in, first);
    keep = exists && first == header;
    if (exists && !keep) RMARL_RETURN_IF_ERROR(KeepAside(dir));
  }
  log->csv_ = std::fopen(csv_path.c_str(), keep ? "a" : "w");
  log->jsonl_ = std::fopen((dir + "/metrics.jsonl").c_str(), keep ? "a" : "w");
  if (log->csv_ == nullptr || log->jsonl_ == nullptr) {
    return absl::InternalError(
        absl::StrCat("cannot write metrics in ", dir, ": ", std::strerror(errno)));
  }
  if (!keep) {
    std::fprintf(log->csv_, "%s\n", header.c_str());
    std::fflush(log->csv_);
  }
  return log;
}

MetricsLog::~MetricsLog() {
  if (csv_ != nullptr) std::fclose(csv_);
  if (jsonl_ != nullptr) std::fclose(jsonl_);
}

absl::Status MetricsLog::Append(int64_t step, const std::vector<double>& values) {
  if (values.size() != columns_.size()) {
    return absl::InvalidArgumentError(absl::StrCat("metrics row has ", values.size(),
                                                   " values for ", columns_.size(), " columns"));
  }
  std::string row, json = "{";
  std::vector<std::pair<std::string, double>> scalars;
  for (size_t k = 0; k < values.size(); ++k) {
    const std::string v = Format(values[k], columns_[k].decimals);
    absl::StrAppend(&row, k ? "," : "", v);
    absl::StrAppend(&json, k ? "," : "", "\"", columns_[k].name, "\":",
                    v == "nan" ? "null" : v);
    scalars.emplace_back(columns_[k].name, values[k]);
  }
  if (std::fprintf(csv_, "%s\n", row.c_str()) < 0 || std::fprintf(jsonl_, "%s}\n", json.c_str()) < 0 ||
      std::fflush(csv_) != 0 || std::fflush(jsonl_) != 0) {
    return absl::InternalError(absl::StrCat("cannot write metrics in ", dir_, ": ", std::strerror(errno)));
  }
  return events_->WriteScalars(step, absl::ToDoubleSeconds(absl::Now() - absl::UnixEpoch()),
                               scalars);
}

}  // namespace rmarl::obs
