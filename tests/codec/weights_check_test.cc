#include "codec/weights_check.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace rmarl {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

void Add(v1::Weights* w, const std::string& name, std::vector<int64_t> shape, float value) {
  v1::NamedTensor* t = w->add_tensors();
  t->set_name(name);
  int64_t n = 1;
  for (int64_t d : shape) {
    t->add_shape(d);
    n *= d;
  }
  std::vector<float> data(static_cast<size_t>(n), value);
  t->set_data(data.data(), data.size() * sizeof(float));
}

const std::vector<TensorSpec> kSpecs = {{"a.w", {2, 3}}, {"a.b", {2}}};

TEST(WeightsCheckTest, MatchesBySpecOrderAndIgnoresOtherNames) {
  v1::Weights w;
  Add(&w, "a.b", {2}, 1.0f);
  Add(&w, "other.w", {7}, 0.0f);
  Add(&w, "a.w", {2, 3}, 2.0f);
  absl::StatusOr<std::vector<const v1::NamedTensor*>> plan = MatchWeights(w.tensors(), kSpecs);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_EQ(plan->size(), 2u);
  EXPECT_EQ((*plan)[0]->name(), "a.w");
  EXPECT_EQ((*plan)[1]->name(), "a.b");
}

TEST(WeightsCheckTest, EachDefectIsRefusedNamingTheTensor) {
  auto refused = [](const v1::Weights& w, const std::string& what) {
    EXPECT_THAT(MatchWeights(w.tensors(), kSpecs),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)))
        << what;
  };
  v1::Weights missing;
  Add(&missing, "a.w", {2, 3}, 0.0f);
  refused(missing, "tensor a.b is missing");

  v1::Weights shape;
  Add(&shape, "a.w", {3, 2}, 0.0f);
  Add(&shape, "a.b", {2}, 0.0f);
  refused(shape, "tensor a.w has shape [3, 2], expected [2, 3]");

  v1::Weights bytes = shape;
  bytes.mutable_tensors(0)->clear_shape();
  bytes.mutable_tensors(0)->add_shape(2);
  bytes.mutable_tensors(0)->add_shape(3);
  bytes.mutable_tensors(0)->mutable_data()->append("x");
  refused(bytes, "tensor a.w has 25 bytes, expected 24");

  v1::Weights nan;
  Add(&nan, "a.w", {2, 3}, 0.0f);
  Add(&nan, "a.b", {2}, std::numeric_limits<float>::quiet_NaN());
  refused(nan, "tensor a.b value 0 is nan");
  EXPECT_FALSE(AllFinite(nan.tensors()));
  EXPECT_TRUE(AllFinite(missing.tensors()));

  // Two tensors of one name would make the result depend on their order.
  v1::Weights twice;
  Add(&twice, "a.w", {2, 3}, 0.0f);
  Add(&twice, "a.b", {2}, 0.0f);
  Add(&twice, "a.b", {2}, 1.0f);
  refused(twice, "tensor a.b appears twice");

  // A hostile shape whose element count overflows is a shape mismatch, not a wrap-around.
  v1::Weights huge;
  Add(&huge, "a.w", {2, 3}, 0.0f);
  Add(&huge, "a.b", {2}, 0.0f);
  huge.mutable_tensors(1)->clear_shape();
  huge.mutable_tensors(1)->add_shape(int64_t{1} << 62);
  huge.mutable_tensors(1)->add_shape(8);
  refused(huge, "tensor a.b has shape");
}

}  // namespace
}  // namespace rmarl
