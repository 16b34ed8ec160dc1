// Accuracy and consistency of an estimate against ground truth.
#ifndef CRADLE_EVALUATION_H_
#define CRADLE_EVALUATION_H_

#include <string>
#include <vector>

#include "cradle/force_file.h"
#include "cradle/slip_events.h"
#include "cradle/state_file.h"
#include "cradle/tools_export.h"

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

struct CRADLE_TOOLS_EXPORT EvaluationReport {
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
CRADLE_TOOLS_EXPORT bool Evaluate(const StateTrajectory& truth, const StateTrajectory& estimate,
                                  EvaluationReport* report, std::string* error);

// --- Objects of N links on M arms (cradle/chain_state_file.h) ------------------

// Whether a state file's header names the joints of an object of N links
// (`joint1_x`) rather than the paper's p3; false when it cannot be read.
CRADLE_TOOLS_EXPORT bool IsChainStateFile(const std::string& path);
// Every column of the truth's file (but t) scored in the estimate's, by
// name, its `_std` where the estimate has one: `columns` in the truth's
// order, `groups` every contact (or joint, or hanging link) together, in
// the file's order: theta, l, theta_dot, l_dot, d, d_dot, joints (x and y),
// phi. Rows are
// matched as Evaluate's; a truth column the estimate lacks is an error
// naming it, as is a cell that is not a number (file, line, column).
// `duration_s` (optional): the span of time the truth covers. With
// `infinite_allowed` (force files of M arms: an infinite demand), `inf`
// cells read as such and score as not finite; otherwise they are errors.
CRADLE_TOOLS_EXPORT bool EvaluateChainStateFiles(const std::string& truth_path,
                                                 const std::string& estimate_path,
                                                 EvaluationReport* report, std::string* error,
                                                 double* duration_s = nullptr,
                                                 bool infinite_allowed = false);

// --- Contact forces (force files: force_file.h) ------------------------------

struct CRADLE_TOOLS_EXPORT ForceEvaluationReport {
  // N1, N2, F1, F2, mu1_required, mu2_required, with ErrorMetrics'
  // conventions (an estimate std of 0 is left out of NEES and coverage).
  std::vector<ErrorMetrics> columns;
  // Both contacts together: N, F, mu_required; and N and F pooled (forces).
  std::vector<ErrorMetrics> groups;
  int rows = 0;  // rows compared
  // Rows left out of every metric, by the first reason that applies: flagged
  // singular (kSingular) in the truth or the estimate; a contact opening
  // (kContact1Opening, kContact2Opening: mu is infinite) in either; a value
  // or std that is not finite in either.
  int skipped_singular = 0;
  int skipped_opening = 0;
  int skipped_non_finite = 0;

  std::string Table() const;
  // {"rows": ..., "skipped": {...}, "groups": {...}, "columns": {...}}
  std::string Json() const;
};

// Rows are matched in order, as Evaluate's: the same count at the same
// times (within 1e-9 s), else the error names the first mismatch.
CRADLE_TOOLS_EXPORT bool EvaluateForces(const ForceFile& truth, const ForceFile& estimate,
                                        ForceEvaluationReport* report, std::string* error);

// --- Slip episodes (slip-event files: force_file.h) ----------------------------

struct CRADLE_TOOLS_EXPORT SlipEventEvaluationOptions {
  // True episodes longer than this (s) are scored: the hit rate, the onset
  // delay and the distance error are over them. Shorter true episodes
  // still excuse the estimated episodes that overlap them (not false).
  double min_duration_s = 0.2;

  bool IsValid(std::string* error) const;
};

// An estimated episode hits a true one when it is of the same contact and
// overlaps it in time (closed intervals [start, end]).
struct CRADLE_TOOLS_EXPORT SlipEventEvaluationReport {
  double min_duration_s = 0.0;  // the option used
  double log_duration_s = 0.0;  // what the false-episode rate is over
  int true_episodes = 0;        // all of them, both contacts
  int scored_episodes = 0;      // longer than min_duration_s
  int hits = 0;                 // scored episodes hit
  double hit_rate = 0.0;        // hits / scored_episodes (NaN: none scored)
  int estimated_episodes = 0;
  // Estimated episodes overlapping no true episode of their contact, and
  // how many a minute of log that is (NaN when log_duration_s is 0).
  int false_episodes = 0;
  double false_per_minute = 0.0;
  // Per hit: the start of the earliest overlapping estimated episode minus
  // the true start (s; > 0: the estimate is late), and their median and max
  // (NaN: no delay). A hit whose earliest overlapping estimated episode began
  // before it and overlaps an earlier true episode of the contact too (the
  // estimate held on through a brief true hold) has no onset of its own:
  // it is counted in merged_onsets instead.
  std::vector<double> onset_delays_s;
  double onset_delay_median_s = 0.0;
  double onset_delay_max_s = 0.0;
  int merged_onsets = 0;
  // Per hit matched one to one (a single estimated episode overlaps it and
  // overlaps no other true episode): the estimated distance minus the true
  // distance (m), and their RMSE. Other hits have no distance to compare:
  // an estimated episode spanning two true ones slides over both.
  std::vector<double> distance_errors_m;
  double distance_rmse_m = 0.0;
  // NEES of those distances where the estimate's std is > 0 and not a bound
  // (NaN: none).
  int distance_nees_count = 0;
  double distance_mean_nees = 0.0;

  std::string Table() const;
  std::string Json() const;  // one object: the fields above, the lists' sizes
};

// `log_duration_s`: the log's span (last time minus first), >= 0.
CRADLE_TOOLS_EXPORT bool EvaluateSlipEvents(const std::vector<SlipEpisode>& truth,
                                            const std::vector<SlipEpisode>& estimate,
                                            double log_duration_s,
                                            const SlipEventEvaluationOptions& options,
                                            SlipEventEvaluationReport* report, std::string* error);

}  // namespace cradle

#endif  // CRADLE_EVALUATION_H_
