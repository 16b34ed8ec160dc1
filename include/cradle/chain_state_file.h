// The state file of an object of N links on M arms: the columns its
// StateLayout names (cradle/state.h), for ground truth and estimates alike.
//
//   t, theta1..M, l1..M, theta1_dot..M_dot, l1_dot..M_dot, d1..M,
//   d1_dot..M_dot, joint{j}_x, joint{j}_y per joint, phi{j} per hanging link
//
// (s, rad, m, rad/s, m/s, m, m/s, m in the base frame, rad). An estimate
// adds `<column>_std` (1 sigma) for each non-t column, then `flags`
// (StateFlag's bits for contacts 1 and 2, StateLayout::MissingFlag and
// OutlierFlag for the others). For the paper's object (StateLayout::TwoLink)
// the text is that of cradle/state_file.h.
#ifndef CRADLE_CHAIN_STATE_FILE_H_
#define CRADLE_CHAIN_STATE_FILE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/export.h"
#include "cradle/state.h"

namespace cradle {

struct ChainStateTrajectory {
  StateLayout layout;
  bool has_std = false;
  bool has_flags = false;
  std::vector<double> t;                   // s, per row
  std::vector<std::vector<double>> value;  // per row, layout.columns() values
  std::vector<std::vector<double>> std;    // per row, when has_std
  std::vector<std::uint32_t> flags;        // per row, when has_flags
  // Per row, the contact angles' joint covariance (M x M, rad^2, row-major,
  // symmetric; not in the file): estimates of the window modes, empty
  // otherwise (a file read, direct mode). What
  // ComputeChainForceRowOfEstimate (force_file.h) takes.
  std::vector<std::vector<double>> theta_covariance;
};

// One row, for output written row by row (online).
struct ChainStateRow {
  double t = 0.0;
  std::vector<double> value, std;  // layout.columns() each
  std::uint32_t flags = 0;
  std::vector<double> theta_covariance;  // as ChainStateTrajectory's (M x M or empty)
};

CRADLE_EXPORT std::string FormatChainStateFile(const ChainStateTrajectory& trajectory);
// What FormatChainStateFile writes for one row, appended to `out`.
CRADLE_EXPORT void AppendChainStateRow(const ChainStateRow& row, bool has_std, bool has_flags,
                                       std::string* out);
// A row's theta_covariance as a matrix (M x M; 0 x 0 when empty or when its
// size is not a square).
CRADLE_EXPORT Eigen::MatrixXd ThetaCovarianceOf(const std::vector<double>& theta_covariance);
// Reads a state file of `layout`'s object (what FormatChainStateFile
// writes, a truth or an estimate): every column the layout names, by name,
// with all its `_std` columns or none, `flags` optional; t strictly
// increasing; an empty or "nan" cell reads as NaN. False with a message
// naming the file, line and column.
CRADLE_EXPORT bool ReadChainStateFile(const std::string& path, const StateLayout& layout,
                                      ChainStateTrajectory* trajectory, std::string* error);
// Writes atomically (temporary file, then rename): the whole file or none.
CRADLE_EXPORT bool WriteChainStateFile(const std::string& path,
                                       const ChainStateTrajectory& trajectory,
                                       std::string* error);

}  // namespace cradle

#endif  // CRADLE_CHAIN_STATE_FILE_H_
