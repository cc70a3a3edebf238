// Prometheus text exposition (format 0.0.4) and a lock-free histogram to feed it.
//
// Exposition collects metric families in the order they are first named and prints each
// with its # HELP and # TYPE lines once, every sample of the family under it. Label values
// and help texts are escaped as the format requires; NaN and infinities print as NaN, +Inf,
// -Inf. Histogram counts observations into fixed buckets with relaxed atomics (cheap on a
// hot path, any thread); a scrape reads a snapshot (cumulative _bucket{le=...}, _sum, _count).
#ifndef RMARL_OBS_PROMETHEUS_H_
#define RMARL_OBS_PROMETHEUS_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace rmarl::obs {

using Labels = std::vector<std::pair<std::string, std::string>>;

class Histogram {
 public:
  // `upper_bounds` strictly increasing; a +Inf bucket is implied.
  explicit Histogram(std::vector<double> upper_bounds);
  void Observe(double v);

  struct Snapshot {
    std::vector<double> upper_bounds;
    std::vector<uint64_t> cumulative;  // Per bound, then +Inf (== count).
    double sum = 0;
    uint64_t count = 0;
  };
  Snapshot snapshot() const;

  // Bounds start, start*factor, ... (count of them).
  static std::vector<double> Exponential(double start, double factor, int count);

 private:
  std::vector<double> bounds_;
  std::unique_ptr<std::atomic<uint64_t>[]> counts_;  // bounds_.size() + 1 (the +Inf bucket).
  std::atomic<uint64_t> sum_bits_{0};                // double, updated by CAS.
};

class Exposition {
 public:
  void Counter(const std::string& name, const std::string& help, double value,
               const Labels& labels = {});
  void Gauge(const std::string& name, const std::string& help, double value,
             const Labels& labels = {});
  void Hist(const std::string& name, const std::string& help, const Histogram::Snapshot& h,
            const Labels& labels = {});
  std::string Text() const;

  static constexpr const char* kContentType = "text/plain; version=0.0.4; charset=utf-8";

 private:
  struct Family {
    std::string name, help, type;
    std::vector<std::string> samples;  // Full sample lines.
  };
  Family& FamilyFor(const std::string& name, const std::string& help, const char* type);
  std::vector<Family> families_;
};

// A valid metric or label name ([a-zA-Z_:][a-zA-Z0-9_:]*, no ':' for labels): others are
// rewritten with '_' (scenario metric names come from the engine).
std::string SanitizeName(const std::string& name);
std::string FormatValue(double v);

}  // namespace rmarl::obs

#endif  // RMARL_OBS_PROMETHEUS_H_
