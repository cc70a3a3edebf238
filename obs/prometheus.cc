#include "obs/prometheus.h"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace rmarl::obs {
namespace {

std::string EscapeLabel(const std::string& v) {
  std::string out;
  for (char c : v) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string EscapeHelp(const std::string& v) {
  std::string out;
  for (char c : v) {
    if (c == '\\') out += "\\\\";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string LabelText(const Labels& labels, const std::string& extra_name = "",
                      const std::string& extra_value = "") {
  if (labels.empty() && extra_name.empty()) return "";
  std::string out = "{";
  bool first = true;
  for (const auto& [k, v] : labels) {
    absl::StrAppend(&out, first ? "" : ",", SanitizeName(k), "=\"", EscapeLabel(v), "\"");
    first = false;
  }
  if (!extra_name.empty())
    absl::StrAppend(&out, first ? "" : ",", extra_name, "=\"", extra_value, "\"");
  return out + "}";
}

double BitsToDouble(uint64_t b) {
  double d;
  std::memcpy(&d, &b, sizeof d);
  return d;
}

uint64_t DoubleToBits(double d) {
  uint64_t b;
  std::memcpy(&b, &d, sizeof b);
  return b;
}

}  // namespace

std::string SanitizeName(const std::string& name) {
  std::string out = name.empty() ? "_" : name;
  for (size_t i = 0; i < out.size(); ++i) {
    const char c = out[i];
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' ||
                    (i > 0 && c >= '0' && c <= '9');
    if (!ok) out[i] = '_';
  }
  return out;
}

std::string FormatValue(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  if (v == std::floor(v) && std::fabs(v) < 1e15) return absl::StrFormat("%.0f", v);
  const std::string shorter = absl::StrFormat("%.15g", v);  // The shortest that round-trips.
  return std::strtod(shorter.c_str(), nullptr) == v ? shorter : absl::StrFormat("%.17g", v);
}

Histogram::Histogram(std::vector<double> upper_bounds)
    : bounds_(std::move(upper_bounds)),
      counts_(new std::atomic<uint64_t>[bounds_.size() + 1]) {
  for (size_t i = 0; i <= bounds_.size(); ++i) counts_[i].store(0, std::memory_order_relaxed);
}

std::vector<double> Histogram::Exponential(double start, double factor, int count) {
  std::vector<double> b;
  double v = start;
  for (int i = 0; i < count; ++i, v *= factor) b.push_back(v);
  return b;
}

void Histogram::Observe(double v) {
  size_t i = 0;
  while (i < bounds_.size() && v > bounds_[i]) ++i;
  counts_[i].fetch_add(1, std::memory_order_relaxed);
  uint64_t old = sum_bits_.load(std::memory_order_relaxed);
  while (!sum_bits_.compare_exchange_weak(old, DoubleToBits(BitsToDouble(old) + v),
                                          std::memory_order_relaxed)) {
  }
}

Histogram::Snapshot Histogram::snapshot() const {
  Snapshot s;
  s.upper_bounds = bounds_;
  uint64_t running = 0;
  for (size_t i = 0; i <= bounds_.size(); ++i) {
    running += counts_[i].load(std::memory_order_relaxed);
    s.cumulative.push_back(running);
  }
  s.count = running;
  s.sum = BitsToDouble(sum_bits_.load(std::memory_order_relaxed));
  return s;
}

Exposition::Family& Exposition::FamilyFor(const std::string& name, const std::string& help,
                                          const char* type) {
  const std::string n = SanitizeName(name);
  for (Family& f : families_) {
    if (f.name == n) return f;
  }
  families_.push_back({n, help, type, {}});
  return families_.back();
}

void Exposition::Counter(const std::string& name, const std::string& help, double value,
                         const Labels& labels) {
  Family& f = FamilyFor(name, help, "counter");
  f.samples.push_back(absl::StrCat(f.name, LabelText(labels), " ", FormatValue(value)));
}

void Exposition::Gauge(const std::string& name, const std::string& help, double value,
                       const Labels& labels) {
  Family& f = FamilyFor(name, help, "gauge");
  f.samples.push_back(absl::StrCat(f.name, LabelText(labels), " ", FormatValue(value)));
}

void Exposition::Hist(const std::string& name, const std::string& help,
                      const Histogram::Snapshot& h, const Labels& labels) {
  Family& f = FamilyFor(name, help, "histogram");
  for (size_t i = 0; i < h.upper_bounds.size(); ++i) {
    f.samples.push_back(absl::StrCat(f.name, "_bucket",
                                     LabelText(labels, "le", FormatValue(h.upper_bounds[i])), " ",
                                     h.cumulative[i]));
  }
  f.samples.push_back(
      absl::StrCat(f.name, "_bucket", LabelText(labels, "le", "+Inf"), " ", h.count));
  f.samples.push_back(absl::StrCat(f.name, "_sum", LabelText(labels), " ", FormatValue(h.sum)));
  f.samples.push_back(absl::StrCat(f.name, "_count", LabelText(labels), " ", h.count));
}

std::string Exposition::Text() const {
  std::string out;
  for (const Family& f : families_) {
    absl::StrAppend(&out, "# HELP ", f.name, " ", EscapeHelp(f.help), "\n# TYPE ", f.name, " ",
                    f.type, "\n");
    for (const std::string& s : f.samples) absl::StrAppend(&out, s, "\n");
  }
  return out;
}

}  // namespace rmarl::obs
