// Helpers for replay tests: schemas, small table options, and chunks whose rows are
// self-describing (every value of row r is `value0 + r`, in every column but done and
// time_limit, which must be 0 or 1 and are 0), so that a sampled row proves where it came
// from and that it is not torn.
#ifndef RMARL_TESTS_REPLAY_TEST_UTIL_H_
#define RMARL_TESTS_REPLAY_TEST_UTIL_H_

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "envs/scenario.h"
#include "replay/table.h"
#include "rmarl/v1/transition.pb.h"

namespace rmarl::replay::testing {

// A deadline for calls that must not block: ten seconds from now.
inline absl::Time Soon() { return absl::Now() + absl::Seconds(10); }

inline v1::Schema SchemaFor(const std::string& scenario) {
  return SchemaOf((*envs::CreateScenario(scenario))->info());
}

inline TableOptions SmallTable(int64_t capacity, double samples_per_insert = 1.0,
                               int64_t min_size = 1, double error_buffer = 1e12) {
  TableOptions o;
  o.schema = SchemaFor("simple_spread");
  o.capacity = capacity;
  o.max_chunk_transitions = capacity;
  o.rate_limiter.samples_per_insert = samples_per_insert;
  o.rate_limiter.min_size_to_sample = min_size;
  o.rate_limiter.error_buffer = error_buffer;
  return o;
}

inline v1::TransitionChunk MakeChunk(const v1::Schema& schema, uint64_t actor, uint64_t sequence,
                                     int64_t rows, float value0, uint64_t incarnation = 1) {
  v1::TransitionChunk chunk;
  *chunk.mutable_schema() = schema;
  chunk.set_actor_id(actor);
  chunk.set_incarnation(incarnation);
  chunk.set_sequence(sequence);
  const std::vector<ColumnSpec> specs = ColumnsOf(schema);
  const std::vector<char*> cols = AllocateColumns(schema, rows, chunk.mutable_columns());
  const size_t flags = cols.size() - 2;  // done, time_limit: 0.
  for (size_t c = 0; c < cols.size(); ++c) {
    for (int64_t r = 0; r < rows; ++r) {
      const float v = c >= flags ? 0.0f : value0 + static_cast<float>(r);
      for (int j = 0; j < specs[c].width; ++j) {
        std::memcpy(cols[c] + (r * specs[c].width + j) * sizeof(float), &v, sizeof(float));
      }
    }
  }
  return chunk;
}

inline ColumnsView View(const v1::TransitionChunk& chunk, int64_t max_rows = 1 << 20) {
  return *ViewColumns(chunk.schema(), chunk.columns(), max_rows);
}

// Column buffers for a batch of n rows.
struct Batch {
  Batch(const std::vector<ColumnSpec>& columns, int64_t n) : specs(columns), rows(n) {
    for (const ColumnSpec& s : specs) {
      storage.emplace_back(static_cast<size_t>(n) * s.width);
      ptrs.push_back(reinterpret_cast<char*>(storage.back().data()));
    }
  }
  // The value of row k if every column of it (but done, time_limit) agrees, else NaN (a
  // torn row).
  float RowValue(int64_t k) const {
    const float v = storage[0][k * specs[0].width];
    for (size_t c = 0; c + 2 < specs.size(); ++c) {
      for (int j = 0; j < specs[c].width; ++j) {
        if (storage[c][k * specs[c].width + j] != v) return std::nanf("");
      }
    }
    return v;
  }
  std::vector<ColumnSpec> specs;
  int64_t rows;
  std::vector<std::vector<float>> storage;
  std::vector<char*> ptrs;
};

}  // namespace rmarl::replay::testing

#endif  // RMARL_TESTS_REPLAY_TEST_UTIL_H_
