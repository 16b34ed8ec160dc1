// The state file, shared by ground truth and every estimator's output.
//
// CSV columns, in this order:
//   t,theta1,theta2,l1,l2,theta1_dot,theta2_dot,l1_dot,l2_dot,
//   d1,d2,d1_dot,d2_dot,p3x,p3y
// (s, rad, m, rad/s, m/s, m, m/s, m in the base frame). d1, d2 are the slip
// since the first row (eq. 12); p3x, p3y is joint 3 (eq. 7). An estimate adds
// `<column>_std` (1 sigma) for each non-t column, then a `flags` column (see
// StateFlag). One row per log row.
#ifndef CRADLE_STATE_FILE_H_
#define CRADLE_STATE_FILE_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cradle/export.h"

namespace cradle {

// Column indices of StateRow::value and ::std, scoped: StateColumn::kL1.
struct StateColumn {
  enum : int {
    kTheta1 = 0,
    kTheta2,
    kL1,
    kL2,
    kTheta1Dot,
    kTheta2Dot,
    kL1Dot,
    kL2Dot,
    kD1,
    kD2,
    kD1Dot,
    kD2Dot,
    kP3x,
    kP3y,
    kCount
  };
};
inline constexpr int kNumStateColumns = StateColumn::kCount;

// Column name as written in the header ("theta1", ..., "p3y").
CRADLE_EXPORT const char* StateColumnName(int column);

// Bits of the `flags` column. A flagged value is still finite; it says why
// the value carries less information than usual.
struct StateFlag {
  enum : std::uint32_t {
    kTheta1Missing = 1u << 0,  // no theta1 reading at this row
    kTheta2Missing = 1u << 1,  // no theta2 reading at this row
    kSingular = 1u << 2,       // |sin(theta2 - theta1)| < min_abs_sin (direct:
                               // the configuration is held from a solvable row)
    kOutlierTheta1 = 1u << 3,  // window estimators: the theta1 reading here was
    kOutlierTheta2 = 1u << 4,  // down-weighted by the robust loss (an outlier)
    kLinkEnd = 1u << 5,        // a contact is at (window estimators: held at) or
                               // past an end of its link: l_i <= 0 or l_i >= a_i
    kSensorStuck = 1u << 6,    // a sensor has repeated exactly the same reading
                               // for stuck_seconds or more (it may be stuck)
    kMotionPsdAtLimit = 1u << 7,  // window estimators: an angle's motion PSD, chosen
                                  // from the data, is at the edge of its search grid
  };
};

struct StateRow {
  double t = 0.0;
  std::array<double, kNumStateColumns> value{};
  std::array<double, kNumStateColumns> std{};  // used when has_std
  std::uint32_t flags = 0;                     // used when has_flags
};

struct StateTrajectory {
  bool has_std = false;
  bool has_flags = false;
  std::vector<StateRow> rows;
};

// Reads a state file; columns are found by name, extra columns are ignored.
// The `_std` columns must be all present or all absent.
CRADLE_EXPORT bool ReadStateFile(const std::string& path, StateTrajectory* trajectory,
                                 std::string* error);

// Writes atomically (temporary file, then rename). The rows are formatted
// on `threads` threads (0, or without it: one per core; at most 4); the
// text does not depend on it.
CRADLE_EXPORT bool WriteStateFile(const std::string& path, const StateTrajectory& trajectory,
                                  std::string* error);
CRADLE_EXPORT bool WriteStateFile(const std::string& path, const StateTrajectory& trajectory,
                                  int threads, std::string* error);
CRADLE_EXPORT std::string FormatStateFile(const StateTrajectory& trajectory);
CRADLE_EXPORT std::string FormatStateFile(const StateTrajectory& trajectory, int threads);
// Its header line, and one row appended to `out` (what FormatStateFile
// writes, for output written row by row).
CRADLE_EXPORT std::string FormatStateHeader(bool has_std, bool has_flags);
CRADLE_EXPORT void AppendStateRow(const StateRow& row, bool has_std, bool has_flags,
                                  std::string* out);

}  // namespace cradle

#endif  // CRADLE_STATE_FILE_H_
