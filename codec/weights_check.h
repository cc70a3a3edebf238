// Weights on the wire, checked without LibTorch: rmarl.v1.NamedTensor is a name, a shape and
// little-endian float32 data. MatchWeights is the whole validation of an incoming Weights
// message against the parameters a receiver expects, so a bad message is refused before any
// tensor is copied, and the check can be tested (and fuzzed) without a network library.
// Pure functions; thread-safe.
#ifndef RMARL_CODEC_WEIGHTS_CHECK_H_
#define RMARL_CODEC_WEIGHTS_CHECK_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "google/protobuf/repeated_ptr_field.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl {

using NamedTensors = google::protobuf::RepeatedPtrField<v1::NamedTensor>;

// A parameter a receiver expects: its full name ("agent0.policy.fc1.weight") and shape.
struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
};

// For each spec, in order, the tensor of that name. InvalidArgument naming the tensor if one
// is missing or appears twice, has another shape or a byte size other than 4 per element, or
// holds a non-finite value. Tensors no spec names are ignored.
absl::StatusOr<std::vector<const v1::NamedTensor*>> MatchWeights(
    const NamedTensors& tensors, const std::vector<TensorSpec>& specs);

// True when every value of every tensor is finite (what may be published).
bool AllFinite(const NamedTensors& tensors);

}  // namespace rmarl

#endif  // RMARL_CODEC_WEIGHTS_CHECK_H_
