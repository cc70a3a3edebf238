#include "codec/weights_check.h"

#include <cmath>
#include <cstring>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace rmarl {
namespace {

// The index of the first non-finite float32 in `data` (size a multiple of 4), or -1.
int64_t FirstNonFinite(const std::string& data) {
  const size_t n = data.size() / sizeof(float);
  for (size_t k = 0; k < n; ++k) {
    float v;
    std::memcpy(&v, data.data() + k * sizeof(float), sizeof(float));
    if (!std::isfinite(v)) return static_cast<int64_t>(k);
  }
  return -1;
}

absl::Status CheckTensor(const v1::NamedTensor& t, const TensorSpec& spec) {
  const std::vector<int64_t> shape(t.shape().begin(), t.shape().end());
  if (shape != spec.shape) {
    return absl::InvalidArgumentError(absl::StrCat("weights: tensor ", spec.name, " has shape [",
                                                   absl::StrJoin(shape, ", "), "], expected [",
                                                   absl::StrJoin(spec.shape, ", "), "]"));
  }
  // The spec's shape is trusted, so this product cannot overflow on a hostile message.
  int64_t numel = 1;
  for (int64_t d : spec.shape) numel *= d;
  if (t.data().size() != static_cast<size_t>(numel) * sizeof(float)) {
    return absl::InvalidArgumentError(absl::StrCat("weights: tensor ", spec.name, " has ",
                                                   t.data().size(), " bytes, expected ",
                                                   numel * 4));
  }
  if (const int64_t k = FirstNonFinite(t.data()); k >= 0) {
    float v;
    std::memcpy(&v, t.data().data() + k * sizeof(float), sizeof(float));
    return absl::InvalidArgumentError(
        absl::StrCat("weights: tensor ", spec.name, " value ", k, " is ", v));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<const v1::NamedTensor*>> MatchWeights(
    const NamedTensors& tensors, const std::vector<TensorSpec>& specs) {
  absl::flat_hash_map<std::string, const v1::NamedTensor*> by_name;
  for (const TensorSpec& s : specs) by_name[s.name] = nullptr;
  for (const v1::NamedTensor& t : tensors) {
    auto it = by_name.find(t.name());
    if (it == by_name.end()) continue;
    if (it->second != nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights: tensor ", t.name(), " appears twice"));
    }
    it->second = &t;
  }
  std::vector<const v1::NamedTensor*> plan;
  plan.reserve(specs.size());
  for (const TensorSpec& s : specs) {
    const v1::NamedTensor* t = by_name.at(s.name);
    if (t == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("weights: tensor ", s.name, " is missing"));
    }
    if (absl::Status st = CheckTensor(*t, s); !st.ok()) return st;
    plan.push_back(t);
  }
  return plan;
}

bool AllFinite(const NamedTensors& tensors) {
  for (const v1::NamedTensor& t : tensors) {
    if (FirstNonFinite(t.data()) >= 0) return false;
  }
  return true;
}

}  // namespace rmarl
