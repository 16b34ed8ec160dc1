// The online estimator: a sliding window of the newest samples solved as a
// nonlinear least-squares problem (angle readings with a robust loss, a
// constant-velocity or constant-acceleration motion prior chosen from the data, eqs. 11, 12 and 17 as near-hard
// constraints, 0 <= l_i <= a_i), with the samples that leave the window
// marginalized into a Gaussian prior on the ones that remain. Memory and time
// per update are bounded by the window size, however long the stream.
//
//   cradle::Model model;
//   cradle::EstimatorOptions options;
//   cradle::LoadModel("model.yaml", &model, &options, &error);
//   cradle::WindowEstimator estimator(model, options);
//   for (const cradle::TactileSample& sample : stream) {
//     if (!estimator.Update(sample, &error)) { /* rejected: error says why */ }
//     cradle::SampleEstimate newest;
//     if (estimator.CalculateEstimate(&newest)) use(newest.row);  // value + std
//   }
#ifndef CRADLE_WINDOW_ESTIMATOR_H_
#define CRADLE_WINDOW_ESTIMATOR_H_

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "cradle/estimator_options.h"
#include "cradle/export.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"

namespace cradle {

struct SampleEstimate {
  double t = 0.0;
  StateVector state = StateVector::Zero();           // see state.h
  StateMatrix covariance = StateMatrix::Zero();      // marginal, of `state`
  StateRow row;  // the state-file columns, their std and the flags
};

// What the last Update's solve did (its SolveResult), and the window's
// state after it.
struct CRADLE_EXPORT SolveSummary : SolveResult {
  double solve_time_us = 0.0;  // the whole Update, wall clock
  int window_samples = 0;
  // The motion prior in use: each angle's model and q, and the readings' std
  // (estimated from the readings so far unless fixed).
  MotionPrior motion_prior;
  // The running maximum-likelihood q of that angle is at the edge of its
  // search grid: the data ask for a smoother or rougher prior than the grid
  // allows (rows get StateFlag::kMotionPsdAtLimit).
  std::array<bool, 2> motion_psd_at_limit{};
  std::array<int, 2> readings{};  // readings accepted so far, per sensor (0: silent)
  // The angle restarted from this update's reading: its sensor read again
  // after a gap over which the motion prior alone lets the angle wander
  // beyond huber_width reading stds, or for the first time once the window
  // has left the log's first sample (docs/design.md, "A sensor's return").
  std::array<bool, 2> restarted{};

  std::string BriefReport() const;
};

// The window a fixed-lag smoother with this prior needs to match the full
// smoother (EstimatorOptions::Window::size's rule for 0): its memory,
// kMemoryTimeConstants time constants of the slower angle, for samples dt
// apart, within [kOnlineSamples, kMaxDerivedSamples].
CRADLE_EXPORT int WindowForPrior(const MotionPrior& prior, double dt);

// Thread safety: one estimator per thread. The const queries
// (CalculateEstimate) fill a covariance cache inside the estimator, so they
// must not run concurrently with each other or with Update on one object;
// distinct estimators share nothing.
class CRADLE_EXPORT WindowEstimator {
 public:
  // The options must be valid (EstimatorOptions::IsValid); an invalid set
  // makes every Update fail with the reason.
  WindowEstimator(const Model& model, const EstimatorOptions& options);
  ~WindowEstimator();
  WindowEstimator(WindowEstimator&&) noexcept;
  WindowEstimator& operator=(WindowEstimator&&) noexcept;

  // Adds one log row: its time, the readings that exist (NaN: none) and the
  // arm offset if known (NaN: keep the last, the model's at first), and
  // re-solves the window. Returns false and leaves the estimator exactly as
  // it was (every internal change undone) on a time that does not increase
  // (out of order or duplicate), a non-finite or implausible value, or a
  // failed solve or marginalization. A sensor that has not read yet is
  // carried by a weak prior, its angle's std says so, and summary().readings
  // counts each sensor's readings.
  // `error` may be null.
  bool Update(const TactileSample& sample, std::string* error);

  // True once a sample has been accepted.
  bool initialized() const;

  // The newest sample's estimate (causal), with its marginal covariance.
  bool CalculateEstimate(SampleEstimate* estimate) const;
  // The estimate of the window sample nearest to time t (s), smoothed by
  // every sample in the window, if its time is within tolerance_s of t: a
  // time computed as k * dt finds its sample though the double differs from
  // the one Update was given. False when no window sample is that close
  // (it has left the window, or no Update gave such a time), or when t or
  // tolerance_s is not finite or tolerance_s is negative.
  static constexpr double kDefaultTimeTolerance = 1e-6;  // s, far below any sample period
  bool CalculateEstimateAt(double t, SampleEstimate* estimate,
                           double tolerance_s = kDefaultTimeTolerance) const;
  // The same by position: window sample i (0: the oldest). Positions shift
  // by one whenever a sample leaves; the time above does not.
  bool CalculateEstimate(std::size_t i, SampleEstimate* estimate) const;
  std::size_t window_samples() const;

  // When `report_leaving` is set, each Update that pushes a sample out of the
  // window first records that sample's smoothed estimate (fixed-lag output):
  // TakeLeavingEstimates returns and clears them, oldest first. Costs an
  // O(window) covariance pass per update.
  void set_report_leaving(bool report_leaving);
  std::vector<SampleEstimate> TakeLeavingEstimates();

  // Fixes the motion prior (models, PSDs and reading std per angle),
  // overriding the options and the running maximum-likelihood choice.
  // Before the first Update it holds for every sample; later, as the
  // running choice's changes do, it reaches the samples appended from then
  // on (the window's own keep theirs), unless its reading std differs.
  void FixMotionPrior(const MotionPrior& prior);

  // A change of every estimate's state and covariance (at the sample's
  // time t) before its row is made and the model's tolerances are added:
  // how fixed-lag applies the offline modes' mixture over the motion models.
  // Empty (the default): none.
  using EstimateAdjustment =
      std::function<void(double t, StateVector* state, StateMatrix* covariance)>;
  void SetEstimateAdjustment(EstimateAdjustment adjustment);

  // Forgets everything, as if newly constructed.
  void Reset();

  const SolveSummary& summary() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cradle

#endif  // CRADLE_WINDOW_ESTIMATOR_H_
