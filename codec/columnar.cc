#include "codec/columnar.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/client_text.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "rmarl's wire format stores float32 columns as raw little-endian bytes"
#endif

namespace rmarl {
namespace {

// The tensors of `columns` in ColumnsOf() order, with their field names.
std::vector<std::pair<std::string, const v1::Tensor*>> Tensors(
    const v1::TransitionColumns& columns) {
  std::vector<std::pair<std::string, const v1::Tensor*>> out;
  for (int i = 0; i < columns.agents_size(); ++i) {
    const v1::AgentColumns& a = columns.agents(i);
    const std::string p = absl::StrCat("columns.agents[", i, "].");
    out.emplace_back(p + "obs", &a.obs());
    out.emplace_back(p + "action", &a.action());
    out.emplace_back(p + "reward", &a.reward());
    out.emplace_back(p + "next_obs", &a.next_obs());
  }
  out.emplace_back("columns.done", &columns.done());
  out.emplace_back("columns.time_limit", &columns.time_limit());
  return out;
}

std::string ShapeString(const v1::Tensor& t) {
  return absl::StrCat("[", absl::StrJoin(t.shape(), ", "), "]");
}

absl::Status CheckTensor(const std::string& field, const v1::Tensor& t, int64_t rows, int width) {
  const bool vector_ok = width == 1 && t.shape_size() == 1 && t.shape(0) == rows;
  const bool matrix_ok = t.shape_size() == 2 && t.shape(0) == rows && t.shape(1) == width;
  if (!vector_ok && !matrix_ok) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": shape ", ShapeString(t), " does not match [rows=", rows,
                     width == 1 ? "]" : absl::StrCat(", ", width, "]")));
  }
  const uint64_t bytes = static_cast<uint64_t>(rows) * width * sizeof(float);
  if (t.data().size() != bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": data has ", t.data().size(), " bytes, shape ", ShapeString(t), " needs ", bytes));
  }
  const char* p = t.data().data();
  const uint64_t n = bytes / sizeof(float);
  bool all_finite = true;  // First a pass without an early exit, which vectorizes.
  for (uint64_t k = 0; k < n; ++k) {
    float v;
    std::memcpy(&v, p + k * sizeof(float), sizeof(float));
    all_finite &= std::fabs(v) <= std::numeric_limits<float>::max();  // False for NaN, inf.
  }
  for (uint64_t k = 0; !all_finite && k < n; ++k) {
    float v;
    std::memcpy(&v, p + k * sizeof(float), sizeof(float));
    if (!std::isfinite(v)) {
      return absl::InvalidArgumentError(absl::StrCat(field, ": value ", v, " at row ", k / width,
                                                     " index ", k % width, " is not finite"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::vector<ColumnSpec> ColumnsOf(const v1::Schema& schema) {
  std::vector<ColumnSpec> out;
  for (int i = 0; i < schema.agents_size(); ++i) {
    const std::string p = absl::StrCat("agent", i, ".");
    out.push_back({p + "obs", schema.agents(i).obs_dim()});
    out.push_back({p + "action", schema.agents(i).action_dim()});
    out.push_back({p + "reward", 1});
    out.push_back({p + "next_obs", schema.agents(i).obs_dim()});
  }
  out.push_back({"done", 1});
  out.push_back({"time_limit", 1});
  return out;
}

int64_t BytesPerTransition(const v1::Schema& schema) {
  int64_t bytes = 0;
  for (const ColumnSpec& c : ColumnsOf(schema)) bytes += c.width * sizeof(float);
  return bytes;
}

std::vector<const v1::Tensor*> TensorsOf(const v1::TransitionColumns& columns) {
  std::vector<const v1::Tensor*> out;
  for (const auto& named : Tensors(columns)) out.push_back(named.second);
  return out;
}

absl::StatusOr<ColumnLayout> ColumnLayout::OfColumns(size_t num_columns) {
  if (num_columns < 2 + kPerAgent || (num_columns - 2) % kPerAgent != 0) {
    return absl::InvalidArgumentError(absl::StrCat("columns: ", num_columns, " columns is not ",
                                                   kPerAgent, " per agent plus done, time_limit"));
  }
  return ColumnLayout(static_cast<int>((num_columns - 2) / kPerAgent));
}

absl::Status CheckSchema(const v1::Schema& expected, const v1::Schema& got,
                         const std::string& field) {
  if (got.scenario() != expected.scenario()) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".scenario: expected '", ClientText(expected.scenario()), "', got '",
        ClientText(got.scenario()), "'"));
  }
  if (got.agents_size() != expected.agents_size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".agents: expected ", expected.agents_size(), " agents, got ", got.agents_size()));
  }
  for (int i = 0; i < got.agents_size(); ++i) {
    const v1::AgentSchema& e = expected.agents(i);
    const v1::AgentSchema& g = got.agents(i);
    if (g.obs_dim() != e.obs_dim() || g.action_dim() != e.action_dim()) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".agents[", i, "]: expected obs_dim ", e.obs_dim(), " action_dim ", e.action_dim(),
          ", got obs_dim ", g.obs_dim(), " action_dim ", g.action_dim()));
    }
    if (g.action_space() != e.action_space()) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".agents[", i, "].action_space: expected ", v1::ActionSpace_Name(e.action_space()),
          ", got ", v1::ActionSpace_Name(g.action_space())));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<ColumnsView> ViewColumns(const v1::Schema& schema,
                                        const v1::TransitionColumns& columns, int64_t max_rows) {
  if (columns.agents_size() != schema.agents_size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "columns.agents: expected ", schema.agents_size(), " agents, got ", columns.agents_size()));
  }
  const std::vector<ColumnSpec> specs = ColumnsOf(schema);
  const auto tensors = Tensors(columns);
  const v1::Tensor& done = columns.done();
  const int64_t rows = done.shape_size() >= 1 ? done.shape(0) : 0;
  if (rows < 1 || rows > max_rows) {
    return absl::InvalidArgumentError(
        absl::StrCat("columns.done: ", rows, " transitions; a chunk holds 1 to ", max_rows));
  }
  ColumnsView view;
  view.rows = rows;
  for (size_t c = 0; c < specs.size(); ++c) {
    if (absl::Status s = CheckTensor(tensors[c].first, *tensors[c].second, rows, specs[c].width);
        !s.ok()) {
      return s;
    }
    view.columns.push_back(tensors[c].second->data().data());
  }
  return view;
}

namespace {

// True if `out` already has every column at the right shape (a reused batch message).
bool HasLayout(const v1::Schema& schema, int64_t rows, const v1::TransitionColumns& out) {
  if (out.agents_size() != schema.agents_size()) return false;
  auto fits = [rows](const v1::Tensor& t, int width) {
    return t.shape_size() == (width == 1 ? 1 : 2) && t.shape(0) == rows &&
           (width == 1 || t.shape(1) == width) &&
           t.data().size() == static_cast<size_t>(rows) * width * sizeof(float);
  };
  for (int i = 0; i < schema.agents_size(); ++i) {
    const v1::AgentColumns& a = out.agents(i);
    const int obs = schema.agents(i).obs_dim(), act = schema.agents(i).action_dim();
    if (!fits(a.obs(), obs) || !fits(a.action(), act) || !fits(a.reward(), 1) ||
        !fits(a.next_obs(), obs)) {
      return false;
    }
  }
  return fits(out.done(), 1) && fits(out.time_limit(), 1);
}

}  // namespace

std::vector<char*> AllocateColumns(const v1::Schema& schema, int64_t rows,
                                   v1::TransitionColumns* out) {
  std::vector<char*> ptrs;
  if (HasLayout(schema, rows, *out)) {  // Reuse the buffers: no reallocation, no zero fill.
    for (int i = 0; i < out->agents_size(); ++i) {
      v1::AgentColumns* a = out->mutable_agents(i);
      for (v1::Tensor* t :
           {a->mutable_obs(), a->mutable_action(), a->mutable_reward(), a->mutable_next_obs()}) {
        ptrs.push_back(t->mutable_data()->data());
      }
    }
    ptrs.push_back(out->mutable_done()->mutable_data()->data());
    ptrs.push_back(out->mutable_time_limit()->mutable_data()->data());
    return ptrs;
  }
  out->Clear();
  auto fill = [&](v1::Tensor* t, int width) {
    t->add_shape(rows);
    if (width != 1) t->add_shape(width);
    std::string* data = t->mutable_data();
    data->resize(static_cast<size_t>(rows) * width * sizeof(float));
    ptrs.push_back(data->data());
  };
  for (int i = 0; i < schema.agents_size(); ++i) {
    v1::AgentColumns* a = out->add_agents();
    fill(a->mutable_obs(), schema.agents(i).obs_dim());
    fill(a->mutable_action(), schema.agents(i).action_dim());
    fill(a->mutable_reward(), 1);
    fill(a->mutable_next_obs(), schema.agents(i).obs_dim());
  }
  fill(out->mutable_done(), 1);
  fill(out->mutable_time_limit(), 1);
  return ptrs;
}

}  // namespace rmarl
