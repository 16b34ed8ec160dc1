#include "cradle/state_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "cradle/state.h"
#include "util/atomic_file.h"
#include "util/csv.h"
#include "util/parallel_for.h"

namespace cradle {
namespace {

// The paper's object's columns (StateLayout, cradle/state.h), as StateColumn
// numbers them (state_test.cc holds the two together).
const std::string& ColumnName(int column) { return StateLayout::TwoLink().column_name(column); }

}  // namespace

const char* StateColumnName(int column) {
  return (column >= 0 && column < kNumStateColumns) ? ColumnName(column).c_str() : "?";
}

bool ReadStateFile(const std::string& path, StateTrajectory* trajectory,
                   std::string* error) {
  internal::CsvTable table;
  if (!internal::ReadCsv(path, &table, error)) return false;
  const int t_col = table.ColumnIndex("t");
  if (t_col < 0) {
    *error = path + ": missing required column 't' in the header";
    return false;
  }
  std::array<int, kNumStateColumns> value_col{}, std_col{};
  int std_count = 0;
  for (int c = 0; c < kNumStateColumns; ++c) {
    value_col[c] = table.ColumnIndex(ColumnName(c));
    std_col[c] = table.ColumnIndex(ColumnName(c) + "_std");
    if (value_col[c] < 0) {
      *error = path + ": missing required column '" + ColumnName(c) + "' in the header";
      return false;
    }
    std_count += std_col[c] >= 0 ? 1 : 0;
  }
  if (std_count != 0 && std_count != kNumStateColumns) {
    *error = path + ": the header has " + std::to_string(std_count) + " of the " +
             std::to_string(kNumStateColumns) + " '_std' columns; give all or none";
    return false;
  }
  if (table.rows.empty()) {
    *error = path + ": no data rows after the header";
    return false;
  }
  const int flags_col = table.ColumnIndex("flags");
  StateTrajectory parsed;
  parsed.has_std = std_count == kNumStateColumns;
  parsed.has_flags = flags_col >= 0;
  for (const auto& row : table.rows) {
    // "path:line: ", built only for an error.
    const auto where = [&]() { return path + ":" + std::to_string(row.line) + ": "; };
    auto cell = [&](int col, double* value) {
      bool missing = false;
      std::string problem;
      if (!internal::ParseCell(row.cells[col], value, &missing, &problem)) {
        *error = where() + "column '" + table.header[col] + "' (" +
                 std::to_string(col + 1) + "): " + problem;
        return false;
      }
      return true;  // a missing value reads as NaN and is reported by evaluate
    };
    StateRow state;
    if (!cell(t_col, &state.t)) return false;
    if (std::isnan(state.t)) {
      *error = where() + "column 't': every row needs a time";
      return false;
    }
    if (!parsed.rows.empty() && !(state.t > parsed.rows.back().t)) {
      *error = where() + "t must be strictly increasing";
      return false;
    }
    for (int c = 0; c < kNumStateColumns; ++c) {
      if (!cell(value_col[c], &state.value[c])) return false;
      if (parsed.has_std && !cell(std_col[c], &state.std[c])) return false;
    }
    if (parsed.has_flags) {
      const std::string& text = row.cells[flags_col];
      if (text.empty() || text.size() > 9 ||
          text.find_first_not_of("0123456789") != std::string::npos) {
        *error = where() + "column 'flags': '" + text.substr(0, 40) + "' is not a non-negative integer";
        return false;
      }
      state.flags = static_cast<std::uint32_t>(std::stoul(text));
    }
    parsed.rows.push_back(state);
  }
  *trajectory = std::move(parsed);
  return true;
}

std::string FormatStateHeader(bool has_std, bool has_flags) {
  return StateLayout::TwoLink().Header(has_std, has_flags) + "\n";
}

void AppendStateRow(const StateRow& row, bool has_std, bool has_flags, std::string* out) {
  // Formatted into one stack buffer and appended once: a row is 30 numbers,
  // and per-number strings cost more than the shortest-form conversion.
  char buffer[64 * (2 * kNumStateColumns + 3)];
  char* end = buffer + sizeof(buffer);
  char* at = buffer;
  const auto number = [&](double v) {
    if (std::isnan(v)) {
      std::memcpy(at, "nan", 3);
      at += 3;
    } else {
      at = std::to_chars(at, end, v).ptr;
    }
  };
  number(row.t);
  for (double v : row.value) {
    *at++ = ',';
    number(v);
  }
  if (has_std) {
    for (double v : row.std) {
      *at++ = ',';
      number(v);
    }
  }
  if (has_flags) {
    *at++ = ',';
    at = std::to_chars(at, end, row.flags).ptr;
  }
  *at++ = '\n';
  out->append(buffer, static_cast<std::size_t>(at - buffer));
}

namespace {

// Rows a thread formats at a time: about half a megabyte of text with the
// std columns.
constexpr std::size_t kRowsPerPiece = 1024;
// At most this many threads (a round holds a piece per thread in memory).
constexpr int kMaxFormatThreads = 4;

// The shortest round-trip conversion of 30 numbers a row is most of the time
// of writing an estimate, so long files are formatted on several threads, a
// piece of kRowsPerPiece rows each, and the pieces are joined in row order:
// the text is the same for any number of threads.
class RowFormatter {
 public:
  // threads: 0 for one per core; at most kMaxFormatThreads.
  RowFormatter(const StateTrajectory& trajectory, int threads)
      : trajectory_(trajectory),
        threads_(static_cast<std::size_t>(internal::ThreadCount(threads, kMaxFormatThreads))),
        pieces_(threads_) {}

  // Rows formatted per call of AppendRound: one piece per thread.
  std::size_t rows_per_round() const { return threads_ * kRowsPerPiece; }

  // Appends rows [first, min(first + rows_per_round(), end)) to *out. An
  // exception in any piece (out of memory) reaches the caller, after every
  // thread of the round has finished.
  void AppendRound(std::size_t first, std::string* out) {
    const std::size_t n = trajectory_.rows.size();
    const std::size_t last = std::min(n, first + rows_per_round());
    const std::size_t pieces =
        last > first ? (last - first + kRowsPerPiece - 1) / kRowsPerPiece : 0;
    // Piece 0 is formatted straight into *out, the others into pieces_ to
    // be appended after it in order.
    internal::ParallelFor(pieces, static_cast<int>(threads_), [&](std::size_t p) {
      const std::size_t begin = first + p * kRowsPerPiece;
      const std::size_t end = std::min(last, begin + kRowsPerPiece);
      if (p == 0) {
        Append(begin, end, out);
      } else {
        pieces_[p].clear();
        Append(begin, end, &pieces_[p]);
      }
    });
    for (std::size_t p = 1; p < pieces; ++p) out->append(pieces_[p]);
  }

 private:
  void Append(std::size_t begin, std::size_t end, std::string* out) const {
    for (std::size_t k = begin; k < end; ++k) {
      AppendStateRow(trajectory_.rows[k], trajectory_.has_std, trajectory_.has_flags, out);
    }
  }

  const StateTrajectory& trajectory_;
  const std::size_t threads_;
  std::vector<std::string> pieces_;  // kept between rounds, with their capacity
};

}  // namespace

std::string FormatStateFile(const StateTrajectory& trajectory, int threads) {
  std::string out = FormatStateHeader(trajectory.has_std, trajectory.has_flags);
  RowFormatter formatter(trajectory, threads);
  for (std::size_t k = 0; k < trajectory.rows.size(); k += formatter.rows_per_round()) {
    formatter.AppendRound(k, &out);
  }
  return out;
}

std::string FormatStateFile(const StateTrajectory& trajectory) {
  return FormatStateFile(trajectory, 0);
}

bool WriteStateFile(const std::string& path, const StateTrajectory& trajectory, int threads,
                    std::string* error) {
  // Formatted a round at a time into one reused buffer: the text of a long
  // estimate is never held whole (FormatStateFile's bytes, written so).
  RowFormatter formatter(trajectory, threads);
  std::size_t next = 0;
  bool header = true;
  const internal::ContentSource source = [&](std::string* chunk) {
    if (header) {
      chunk->append(FormatStateHeader(trajectory.has_std, trajectory.has_flags));
      header = false;
    }
    if (next < trajectory.rows.size()) {
      formatter.AppendRound(next, chunk);
      next += formatter.rows_per_round();
    }
    return next < trajectory.rows.size();
  };
  return internal::WriteFileAtomically(path, source, error);
}

bool WriteStateFile(const std::string& path, const StateTrajectory& trajectory,
                    std::string* error) {
  return WriteStateFile(path, trajectory, 0, error);
}

}  // namespace cradle
