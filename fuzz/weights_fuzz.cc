// Harness: a wire Weights message (what WatchWeights delivers to every actor) checked
// against simple_spread's three policies by MatchWeights, the whole validation the actor
// runs before it copies any tensor, then copied as the actor does. Properties: nothing
// crashes; accepted tensors have exactly the expected names, shapes and byte sizes, and only
// finite values.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "base/rng.h"
#include "codec/weights_check.h"
#include "envs/scenario.h"
#include "fuzz/fuzz_util.h"

namespace rmarl::fuzz {
namespace {

// The actor's parameters for simple_spread: per agent a 64-unit MLP, obs -> 5 logits.
const std::vector<TensorSpec>& Specs() {
  static const auto* specs = [] {
    auto* out = new std::vector<TensorSpec>;
    const envs::ScenarioInfo info = (*envs::CreateScenario("simple_spread"))->info();
    for (int i = 0; i < info.num_agents(); ++i) {
      const std::string p = "agent" + std::to_string(i) + ".policy.";
      const int64_t obs = info.agents[i].obs_dim;
      out->push_back({p + "fc1.weight", {64, obs}});
      out->push_back({p + "fc1.bias", {64}});
      out->push_back({p + "fc2.weight", {64, 64}});
      out->push_back({p + "fc2.bias", {64}});
      out->push_back({p + "out.weight", {5, 64}});
      out->push_back({p + "out.bias", {5}});
    }
    return out;
  }();
  return *specs;
}

// A message as the learner publishes it (same names, order and layout; values drawn as
// LibTorch's default Linear init would, uniform in +-1/sqrt(fan_in)), with and without the
// tensors the actor ignores.
Seeds MakeSeeds() {
  Seeds seeds;
  Rng rng(5);
  v1::Weights w;
  w.set_version(3);
  w.set_created_unix_ms(1'781'000'000'000);
  for (const TensorSpec& s : Specs()) {
    v1::NamedTensor* t = w.add_tensors();
    t->set_name(s.name);
    int64_t n = 1;
    for (int64_t d : s.shape) {
      t->add_shape(d);
      n *= d;
    }
    const double bound = 1.0 / std::sqrt(static_cast<double>(s.shape.back()));
    std::vector<float> v(static_cast<size_t>(n));
    for (float& x : v) x = static_cast<float>(rng.Uniform(-bound, bound));
    t->set_data(v.data(), v.size() * sizeof(float));
  }
  seeds.emplace_back("spread_policies", w.SerializeAsString());
  v1::Weights extra = w;
  v1::NamedTensor* critic = extra.add_tensors();
  critic->set_name("agent0.critic.fc1.weight");
  critic->add_shape(1);
  critic->set_data(std::string(4, '\0'));
  seeds.emplace_back("spread_with_extra", extra.SerializeAsString());
  return seeds;
}

int TestOne(const uint8_t* data, size_t size) {
  v1::Weights weights;
  if (!weights.ParseFromArray(data, static_cast<int>(size))) return 0;
  const std::vector<TensorSpec>& specs = Specs();
  absl::StatusOr<std::vector<const v1::NamedTensor*>> plan = MatchWeights(weights.tensors(), specs);
  if (!plan.ok()) {
    FUZZ_CHECK(plan.status().code() == absl::StatusCode::kInvalidArgument);
    FUZZ_CHECK(!plan.status().message().empty());
    return 0;
  }
  FUZZ_CHECK(plan->size() == specs.size());
  for (size_t k = 0; k < specs.size(); ++k) {
    const v1::NamedTensor& t = *(*plan)[k];
    FUZZ_CHECK(t.name() == specs[k].name);
    FUZZ_CHECK(std::vector<int64_t>(t.shape().begin(), t.shape().end()) == specs[k].shape);
    int64_t n = 1;
    for (int64_t d : specs[k].shape) n *= d;
    FUZZ_CHECK(t.data().size() == static_cast<size_t>(n) * sizeof(float));
    std::vector<float> param(static_cast<size_t>(n));
    std::memcpy(param.data(), t.data().data(), t.data().size());
    for (float v : param) FUZZ_CHECK(std::isfinite(v));
  }
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
