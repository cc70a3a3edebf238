#include "models/checkpoint.h"

#include <torch/torch.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace rmarl::models {

std::string AgentKey(int agent, std::string_view name) {
  return absl::StrCat("agent", agent, ".", absl::string_view(name.data(), name.size()));
}

absl::Status ReadNetwork(torch::serialize::InputArchive& archive, const std::string& key,
                         const std::string& path, MlpImpl& net) {
  Mlp scratch(net.options());
  torch::serialize::InputArchive sub;
  archive.read(key, sub);
  scratch->load(sub);
  const auto loaded = scratch->named_parameters();
  const auto mine = net.named_parameters();
  for (size_t k = 0; k < loaded.size(); ++k) {
    if (!loaded[k].value().sizes().equals(mine[k].value().sizes())) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": tensor ", key, ".", loaded[k].key(), " has shape [",
          absl::StrJoin(loaded[k].value().sizes().vec(), ", "), "], this run needs [",
          absl::StrJoin(mine[k].value().sizes().vec(), ", "), "]"));
    }
  }
  CopyParameters(*scratch, net);
  return absl::OkStatus();
}

int64_t ReadInt64(torch::serialize::InputArchive& archive, const std::string& key) {
  torch::Tensor t;
  archive.read(key, t);
  return t.item<int64_t>();
}

}  // namespace rmarl::models
