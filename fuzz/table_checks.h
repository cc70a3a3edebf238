// Checks shared by the replay harnesses: column buffers for a table's rows, and the property
// that a table holds only rows the service would accept.
#ifndef RMARL_FUZZ_TABLE_CHECKS_H_
#define RMARL_FUZZ_TABLE_CHECKS_H_

#include <cmath>
#include <cstdint>
#include <vector>

#include "codec/columnar.h"
#include "fuzz/fuzz_util.h"
#include "replay/table.h"

namespace rmarl::fuzz {

// One float32 buffer of `rows` rows per column of `columns`, and pointers to them.
struct ColumnBuffers {
  ColumnBuffers(const std::vector<ColumnSpec>& columns, int64_t rows) {
    for (const ColumnSpec& c : columns) {
      storage.emplace_back(static_cast<size_t>(rows) * c.width);
      dest.push_back(reinterpret_cast<char*>(storage.back().data()));
    }
  }
  std::vector<std::vector<float>> storage;
  std::vector<char*> dest;
};

// Every live row of `table` (capacity at most `max_rows`) is finite, within +-max_abs, and
// has done and time_limit 0 or 1; the snapshot's row range matches size().
inline void CheckTableRows(const replay::Table& table, int64_t max_rows, double max_abs) {
  ColumnBuffers rows(table.columns(), max_rows);
  const replay::TableSnapshot snap = table.Snapshot();
  FUZZ_CHECK(snap.end_row - snap.first_row == static_cast<uint64_t>(table.size()));
  const auto [first, n] = table.CopyRows(snap.first_row, snap.end_row, max_rows, rows.dest);
  FUZZ_CHECK(n == table.size());
  const ColumnLayout layout(table.options().schema);
  for (size_t c = 0; c < table.columns().size(); ++c) {
    const bool flag = static_cast<int>(c) == layout.done() ||
                      static_cast<int>(c) == layout.time_limit();
    for (int64_t k = 0; k < n * table.columns()[c].width; ++k) {
      const float v = rows.storage[c][static_cast<size_t>(k)];
      FUZZ_CHECK(std::isfinite(v) && std::fabs(v) <= max_abs);
      if (flag) FUZZ_CHECK(v == 0.0f || v == 1.0f);
    }
  }
}

}  // namespace rmarl::fuzz

#endif  // RMARL_FUZZ_TABLE_CHECKS_H_
