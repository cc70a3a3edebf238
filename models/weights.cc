#include "models/weights.h"

#include <torch/torch.h>

#include <cmath>
#include <cstring>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace rmarl::models {

void ExportWeights(const torch::nn::Module& module, const std::string& prefix, NamedTensors* out) {
  for (const auto& p : module.named_parameters()) {
    const torch::Tensor t = p.value().detach().to(torch::kFloat32).contiguous();
    v1::NamedTensor* named = out->Add();
    named->set_name(absl::StrCat(prefix, ".", p.key()));
    for (int64_t d : t.sizes()) named->add_shape(d);
    named->set_data(t.data_ptr<float>(), static_cast<size_t>(t.numel()) * sizeof(float));
  }
}

absl::Status ImportWeights(const NamedTensors& tensors, const std::string& prefix,
                           torch::nn::Module& module) {
  absl::flat_hash_map<std::string, const v1::NamedTensor*> by_name;
  for (const v1::NamedTensor& t : tensors) by_name[t.name()] = &t;
  auto params = module.named_parameters();
  std::vector<std::pair<torch::Tensor, const v1::NamedTensor*>> plan;
  for (auto& p : params) {
    const std::string name = absl::StrCat(prefix, ".", p.key());
    auto it = by_name.find(name);
    if (it == by_name.end())
      return absl::InvalidArgumentError(absl::StrCat("weights: tensor ", name, " is missing"));
    const v1::NamedTensor& t = *it->second;
    const std::vector<int64_t> shape(t.shape().begin(), t.shape().end());
    if (shape != p.value().sizes().vec()) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights: tensor ", name, " has shape [", absl::StrJoin(shape, ", "),
                       "], expected [", absl::StrJoin(p.value().sizes().vec(), ", "), "]"));
    }
    if (t.data().size() != static_cast<size_t>(p.value().numel()) * sizeof(float)) {
      return absl::InvalidArgumentError(absl::StrCat("weights: tensor ", name, " has ",
                                                     t.data().size(), " bytes, expected ",
                                                     p.value().numel() * 4));
    }
    for (size_t k = 0; k < t.data().size() / sizeof(float); ++k) {
      float v;
      std::memcpy(&v, t.data().data() + k * sizeof(float), sizeof(float));
      if (!std::isfinite(v)) {
        return absl::InvalidArgumentError(
            absl::StrCat("weights: tensor ", name, " value ", k, " is ", v));
      }
    }
    plan.emplace_back(p.value(), &t);
  }
  torch::NoGradGuard no_grad;
  for (auto& [param, t] : plan) {
    const torch::Tensor src =
        torch::from_blob(const_cast<char*>(t->data().data()), param.sizes(), torch::kFloat32);
    param.copy_(src);
  }
  return absl::OkStatus();
}

bool AllFinite(const NamedTensors& tensors) {
  for (const v1::NamedTensor& t : tensors) {
    const size_t n = t.data().size() / sizeof(float);
    for (size_t k = 0; k < n; ++k) {
      float v;
      std::memcpy(&v, t.data().data() + k * sizeof(float), sizeof(float));
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

}  // namespace rmarl::models
