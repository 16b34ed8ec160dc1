// What estimating a log reports besides its rows (log_estimator.h), apart
// from the estimators so that each mode's driver can fill it.
#ifndef CRADLE_ESTIMATION_REPORT_H_
#define CRADLE_ESTIMATION_REPORT_H_

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "cradle/export.h"
#include "cradle/motion_prior.h"

namespace cradle {

struct CRADLE_EXPORT LogEstimationReport {
  // The motion prior used (online: at the end): models, q and reading std.
  MotionPrior motion_prior;
  // Batch of an object on three or four arms: the prior of skins 3 and 4,
  // worded as DescribeMotionPrior words motion_prior's (empty otherwise).
  std::string further_skins_prior;
  // Where the estimated reading std disagrees with the model's theta_std by
  // more than options.prior.theta_std_warning_factor: one sentence per sensor.
  std::vector<std::string> theta_std_warnings;
  // q of that angle at the edge of its search grid (rows flagged
  // StateFlag::kMotionPsdAtLimit).
  std::array<bool, 2> motion_psd_at_limit{};
  int solves = 0;
  int iterations = 0;        // Gauss-Newton steps, all solves together
  int max_iterations = 0;    // most Gauss-Newton steps of any solve
  int iteration_limit = 0;   // solves that stopped at their iteration limit (online and
                             // fixed-lag updates often do: see max_iterations_per_update)
  int no_descent = 0;        // solves that stopped because no step lowered the cost
  int bounds_active = 0;     // most link lengths held at a link end in any solve
  int incremental = 0;       // online / fixed-lag updates solved incrementally
  long relinearized = 0;     // samples they relinearized, all together
  int depth_limited = 0;     // of them, updates that reached max_relinearized_depth
  // Other conditions a user should see (one sentence each): batch
  // segments whose joins stayed further apart than 0.01 of their std.
  std::vector<std::string> warnings;
  // Batch: the segments solved (1: the whole log at once), their kept
  // samples, the overlap on each side, and how far apart neighbouring
  // segments' estimates of a join row were (in their std; 0.01 or less
  // unless `warnings` says otherwise).
  int batch_segments = 0;
  std::size_t batch_segment_samples = 0;
  std::size_t batch_overlap = 0;
  double batch_join_sigmas = 0.0;
  std::array<int, 2> readings{};  // readings of theta1, theta2 in the log
  // Online and fixed-lag: the window's samples, and whether they were
  // derived from the prior (fixed-lag, estimator.window_size 0) or online's
  // default (online, window_size 0: kOnlineSamples) rather than given.
  int window_samples = 0;
  bool window_derived = false;
  bool window_default = false;
  double solve_seconds = 0.0;

  std::string BriefReport() const;
};

// Called now and then with the rows done so far, always on the thread that
// called EstimateLog.
using ProgressCallback = std::function<void(std::size_t done, std::size_t total)>;

}  // namespace cradle

#endif  // CRADLE_ESTIMATION_REPORT_H_
