// Internal: the online and fixed-lag estimates of an object of N links on M
// arms whose contacted part is not the paper's object (three arms, two
// contacts on one link, arms of different radii): the M-contact problem of
// the batch smoother (chain_terms.h, each term defined once there) over a
// sliding window of samples.
//
// A sample that leaves the window is eliminated from the window's
// linearized problem at the current estimate. Its only neighbour is the
// next sample (the motion prior and eq. 12 link consecutive samples only),
// so its marginal is a Gaussian on that sample alone (a Schur complement):
//
//   H' = H_11 - H_10 H_00^-1 H_01,    g' = g_1 - H_10 H_00^-1 g_0,
//
// H, g the Gauss-Newton information and gradient of the leaving sample's
// terms (its prior, readings, held accelerations, closures; the motion and
// slip terms to the next), kept as the linear residual
//
//   r = R (x_1 - x1_lin) + e,    R^T R = H',  R^T e = g'
//
// on the new oldest sample. On a linear problem this is exact: the newest
// estimate equals the batch estimate of the samples so far, at every step
// (GTSAM's fixed-lag test, tests/chain_window_smoother_test.cc).
//
// Each update appends the sample (its start predicted from the newest
// estimate at constant velocity, the lengths closed), solves the window by
// Gauss-Newton on its block-tridiagonal system from the previous solution
// and, when the window holds more than `window_samples`, eliminates the
// oldest and reports its smoothed row (fixed-lag). The marginal covariances come
// from the window's block-tridiagonal information as the batch's do.
//
// The motion prior: fixed (fixed-lag: the whole log's choice,
// ChooseChainMotionPrior) or chosen causally (online) by a bank of filters
// per skin (MotionPriorTuner, two skins at a time, as the paper's online
// estimator's: q at the upper end of its likelihood interval, revisited
// every kPriorCheckInterval samples); a new prior reaches the samples
// appended from then on.
#ifndef CRADLE_SRC_ESTIMATORS_CHAIN_WINDOW_SMOOTHER_H_
#define CRADLE_SRC_ESTIMATORS_CHAIN_WINDOW_SMOOTHER_H_

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "cradle/chain_state_file.h"
#include "cradle/estimation_report.h"
#include "cradle/estimator_options.h"
#include "cradle/log_estimator.h"
#include "cradle/model.h"
#include "cradle/tactile_log.h"
#include "estimators/chain_batch_estimator.h"

namespace cradle {
namespace internal {

// Gauss-Newton steps of one window update at most (from the previous
// solution: 2-4 on the bundled logs).
inline constexpr int kMaxChainWindowIterations = 10;

struct ChainWindowSmootherParts;

class ChainWindowSmoother {
 public:
  // Which rows the smoother gives: the newest sample's after each update
  // (online), or each sample's when it leaves the window and, at the end,
  // those still in it (fixed-lag).
  enum class Output { kNewest, kLeaving };

  // A smoother of `model` (Model::is_chain(), valid) keeping
  // `window_samples` (>= 2) samples. `fixed_prior`: the motion prior of
  // every sample (null: chosen causally from the readings).
  // `first_angle_guess` (M values, may be null): the first sample's angle
  // prior's means (the batch's: each skin's first reading in the log); by
  // default the first sample's readings (a skin without one: the nearest
  // skin's that reads, or pi/2). False with why: calibration tolerances
  // (not taken for these layouts yet), invalid settings.
  static bool Create(const Model& model, const EstimatorOptions& options, int window_samples,
                     Output output, const ChainMotionPrior* fixed_prior,
                     const std::vector<double>* first_angle_guess,
                     std::unique_ptr<ChainWindowSmoother>* smoother, std::string* error);
  ~ChainWindowSmoother();

  // One sample (the readings of the M arms, NaN: none; t after the last
  // accepted sample's). False with why, nothing changed: a time that is
  // not finite or does not increase, or a time unit that is not seconds
  // (judged at the step that completes kTimeUnitSteps, as the paper's
  // online estimator judges it), a reading that is not finite or beyond
  // kMaxAbsTheta, a reading of an arm beyond M, an arm offset, a solve or
  // an elimination that fails.
  bool Update(const TactileSample& sample, std::string* error);

  // Output::kNewest: the newest sample's row (false before an Update).
  // Output::kLeaving: the rows that left the window since the last call.
  // False with why where the hanging links' statics cannot be solved on the
  // first row.
  bool TakeRows(std::vector<ChainStateRow>* rows, std::string* error);
  // Output::kLeaving, at the end: the rows of the samples still in the
  // window, oldest first (once: a second call gives none).
  bool TakeRemainingRows(std::vector<ChainStateRow>* rows, std::string* error);

  // The motion prior in use now (for the report), and the Gauss-Newton
  // steps of the last update and whether it stopped at
  // kMaxChainWindowIterations.
  const ChainMotionPrior& motion_prior() const;
  // The prior in use now with each skin's reading-std warning
  // (ThetaStdWarnings; a fixed prior's own).
  ChainMotionPrior ReportedMotionPrior() const;
  int last_iterations() const;
  // Samples in the window now.
  std::size_t window_samples() const;
  // Where fewer samples than the time unit is judged on have been accepted
  // (a stream that ends early): the time-unit problem of their steps, as
  // Update would have refused it; empty otherwise.
  std::string ShortTimeUnitError() const;
  bool last_hit_iteration_limit() const;
  // Whether it stopped because no step lowered the cost.
  bool last_without_descent() const;

  // The solver of M contacts (chain_window_smoother.cc).
  class Impl;

 private:
  ChainWindowSmoother();
  std::shared_ptr<const ChainWindowSmootherParts> parts_;  // what impl_ refers to
  std::unique_ptr<Impl> impl_;
};

// Fixed-lag mode for these layouts (EstimateChainLog): the prior chosen
// from the whole log (ChooseChainMotionPrior), the window options.window.size
// or derived (WindowForPrior of each skin's prior at the log's mean sample
// interval, the largest), each row its sample's estimate when it leaves the
// window. Refuses what CheckChainSmootherInput refuses, and a log whose
// direct estimate fails (its readings, time unit, no solvable row).
bool EstimateChainFixedLag(const Model& model, const TactileLog& log,
                           const EstimatorOptions& options, ChainStateTrajectory* estimate,
                           LogEstimationReport* report, std::string* error);

// Online mode for these layouts (EstimateChainOnlineStream): the newest
// estimate after each sample, the prior chosen causally, the window
// options.window.size or kOnlineSamples.
bool EstimateChainOnline(const Model& model, const EstimatorOptions& options,
                         const SampleSource& next, const ChainRowSink& sink,
                         LogEstimationReport* report, std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ESTIMATORS_CHAIN_WINDOW_SMOOTHER_H_
