#include "models/weights.h"

#include <torch/torch.h>

#include "absl/strings/str_cat.h"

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
  auto params = module.named_parameters();
  std::vector<TensorSpec> specs;
  for (auto& p : params) {
    specs.push_back({absl::StrCat(prefix, ".", p.key()), p.value().sizes().vec()});
  }
  absl::StatusOr<std::vector<const v1::NamedTensor*>> plan = MatchWeights(tensors, specs);
  if (!plan.ok()) return plan.status();
  torch::NoGradGuard no_grad;
  for (size_t k = 0; k < params.size(); ++k) {
    torch::Tensor& param = params[k].value();
    const torch::Tensor src = torch::from_blob(const_cast<char*>((*plan)[k]->data().data()),
                                               param.sizes(), torch::kFloat32);
    param.copy_(src);
  }
  return absl::OkStatus();
}

}  // namespace rmarl::models
