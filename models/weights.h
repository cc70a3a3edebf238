// Weights on the wire: a module's parameters as rmarl.v1.NamedTensor (little-endian float32,
// explicit shape), named "<prefix>.<parameter path>", e.g. "agent0.policy.fc1.weight".
// Export then load is an exact round trip. Loading checks every tensor (present, shape, byte
// size) before copying any, so a bad message never leaves a half-loaded module.
#ifndef RMARL_MODELS_WEIGHTS_H_
#define RMARL_MODELS_WEIGHTS_H_

#include <torch/nn/module.h>

#include <string>

#include "absl/status/status.h"
#include "codec/weights_check.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl::models {

using ::rmarl::AllFinite;
using ::rmarl::NamedTensors;

// Appends every parameter of `module` as "<prefix>.<name>".
void ExportWeights(const torch::nn::Module& module, const std::string& prefix, NamedTensors* out);

// Copies "<prefix>.<name>" tensors into `module`'s parameters, after MatchWeights
// (codec/weights_check.h) has checked them all: on its InvalidArgument nothing is copied.
// Tensors with other prefixes are ignored.
absl::Status ImportWeights(const NamedTensors& tensors, const std::string& prefix,
                           torch::nn::Module& module);

}  // namespace rmarl::models

#endif  // RMARL_MODELS_WEIGHTS_H_
