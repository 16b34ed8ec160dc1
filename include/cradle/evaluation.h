// Accuracy and consistency of an estimate against ground truth.
#ifndef CRADLE_EVALUATION_H_
#define CRADLE_EVALUATION_H_

#include <string>
#include <vector>

#include "cradle/state_file.h"

namespace cradle {

struct ErrorMetrics {
  std::string name;        // a column ("l1") or a group ("l")
  int count = 0;           // finite (estimate, truth) pairs used
  int non_finite = 0;      // estimate entries that were NaN or inf (failures)
  double rmse = 0.0;       // root mean square error over the pairs
  // Only where the estimate has _std columns, NaN otherwise. Entries whose
  // std is 0 are left out of both (a value known exactly, such as d at the
  // first row).
  double mean_nees = 0.0;  // mean of (error / std)^2 per component; 1 if consistent
  double coverage_2sigma = 0.0;  // share of |error| <= 2 std; 0.954 if consistent
  int consistency_count = 0;     // entries behind mean_nees and coverage
};

struct EvaluationReport {
  std::vector<ErrorMetrics> columns;  // one per state column, file order
  // Groups, both links together: theta_dot, l, l_dot, d, d_dot, p3.
  std::vector<ErrorMetrics> groups;

  // A fixed-width text table of groups, then columns.
  std::string Table() const;
  // {"groups": {"l": {"rmse": ...}, ...}, "columns": {...}}
  std::string Json() const;
};

// Rows are matched in order; the two files must have the same number of rows
// at the same times (within 1e-9 s), else the error names the first mismatch.
bool Evaluate(const StateTrajectory& truth, const StateTrajectory& estimate,
              EvaluationReport* report, std::string* error);

}  // namespace cradle

#endif  // CRADLE_EVALUATION_H_
