// Columnar transition codec: the column layout implied by a schema, validation of incoming
// chunks against it, and in-place allocation of outgoing columns. Columns are raw
// little-endian float32 bytes inside the protos (this project only targets little-endian
// hosts; columnar.cc refuses to build elsewhere), so nothing is converted per transition.
// Pure functions; thread-safe.
#ifndef RMARL_CODEC_COLUMNAR_H_
#define RMARL_CODEC_COLUMNAR_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "rmarl/v1/transition.pb.h"

namespace rmarl {

struct ColumnSpec {
  std::string name;  // "agent0.obs", "agent0.action", "agent0.reward", "agent0.next_obs", ...,
                     // "done", "time_limit".
  int width = 0;     // float32 values per transition.
};

// The columns of a schema, in wire order: per agent obs, action, reward, next_obs; then done,
// time_limit.
std::vector<ColumnSpec> ColumnsOf(const v1::Schema& schema);

// The index of each named column in ColumnsOf() order: the one place that knows the layout.
class ColumnLayout {
 public:
  explicit ColumnLayout(int num_agents) : agents_(num_agents) {}
  explicit ColumnLayout(const v1::Schema& schema) : agents_(schema.agents_size()) {}

  int num_agents() const { return agents_; }
  int num_columns() const { return kPerAgent * agents_ + 2; }
  int obs(int agent) const { return kPerAgent * agent; }
  int action(int agent) const { return kPerAgent * agent + 1; }
  int reward(int agent) const { return kPerAgent * agent + 2; }
  int next_obs(int agent) const { return kPerAgent * agent + 3; }
  int done() const { return kPerAgent * agents_; }
  int time_limit() const { return kPerAgent * agents_ + 1; }
  // The agent count a column list of this layout has (InvalidArgument if none fits).
  static absl::StatusOr<ColumnLayout> OfColumns(size_t num_columns);

 private:
  static constexpr int kPerAgent = 4;
  int agents_;
};

// The tensors of a columns message in ColumnsOf() order (pointers into `columns`).
std::vector<const v1::Tensor*> TensorsOf(const v1::TransitionColumns& columns);

// Bytes of one transition across all columns.
int64_t BytesPerTransition(const v1::Schema& schema);

// InvalidArgument naming the difference if `got` is not `expected`.
absl::Status CheckSchema(const v1::Schema& expected, const v1::Schema& got,
                         const std::string& field = "schema");

// Read-only view of a validated chunk: one pointer per ColumnsOf() column, to rows * width
// float32 values (not necessarily aligned: copy with memcpy). Valid while the proto lives.
struct ColumnsView {
  int64_t rows = 0;
  std::vector<const char*> columns;
};

// Validates `columns` against `schema` (shapes, byte sizes, rows in [1, max_rows], every value
// finite) and returns a view. InvalidArgument naming the field, e.g.
// "columns.agents[1].next_obs: shape [64, 17] does not match [rows, 18]".
absl::StatusOr<ColumnsView> ViewColumns(const v1::Schema& schema,
                                        const v1::TransitionColumns& columns, int64_t max_rows);

// Sets every column of `out` to shape [rows, width] (or [rows]) with data of the right size
// (contents unspecified: a message that already has this layout keeps its buffers) and returns
// one writable pointer per column, in ColumnsOf() order.
std::vector<char*> AllocateColumns(const v1::Schema& schema, int64_t rows,
                                   v1::TransitionColumns* out);

}  // namespace rmarl

#endif  // RMARL_CODEC_COLUMNAR_H_
