// The online API for an object of N links on M arms, one sample at a time,
// its rows as EstimateChainOnlineStream writes them. Where the contacted
// part is the paper's object (the bundled person): WindowEstimator on that
// part, and per estimate the object's own columns (joints, hanging links)
// with their std. Any other layout (three arms, two contacts on one link,
// arms of different radii): the M-contact window smoother, the batch's
// problem over a sliding window whose leaving samples are eliminated into a
// prior on the next (docs/design.md, "Other layouts of N links").
#ifndef CRADLE_CHAIN_WINDOW_ESTIMATOR_H_
#define CRADLE_CHAIN_WINDOW_ESTIMATOR_H_

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "cradle/chain_state_file.h"
#include "cradle/estimator_options.h"
#include "cradle/export.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state.h"
#include "cradle/tactile_log.h"
#include "cradle/window_estimator.h"

namespace cradle {

// What the M-contact window smoother's last update did (a layout without
// a contacted part; on the person's layout contacted_part().summary()).
struct CRADLE_EXPORT ChainWindowSummary {
  int iterations = 0;  // Gauss-Newton steps of the last update
  SolveTermination termination = SolveTermination::kConverged;
  double solve_time_us = 0.0;  // the last Update's wall time
  int window_samples = 0;
  // Each skin's motion prior in use now (M each): the model, its q
  // (rad^2/s^3 constant velocity, rad^2/s^5 constant acceleration), the
  // reading std (rad), and whether q is at the edge of its search grid.
  std::vector<MotionModel> motion_model;
  std::vector<double> motion_psd, reading_std;
  std::vector<bool> motion_psd_at_limit;

  // "window 50 samples, 3 iterations, converged, 4012.3 us, theta1
  // constant-velocity q = ..., reading std ... rad; theta2 ...": one line
  // (every per-skin vector of motion_model's size).
  std::string BriefReport() const;
};

// Thread safety as WindowEstimator's: one estimator per thread.
class CRADLE_EXPORT ChainWindowEstimator {
 public:
  // An estimator of `model` (Model::is_chain()); false with the model's
  // line and why not (as EstimateChainLog refuses it) otherwise.
  static bool Create(const Model& model, const EstimatorOptions& options,
                     std::unique_ptr<ChainWindowEstimator>* estimator, std::string* error);
  ~ChainWindowEstimator();

  // WindowEstimator::Update: theta1 .. theta(M) the readings of the M arms
  // (NaN: none); on two arms whose pair is the paper's object arm_offset is
  // arm 2's (NaN: keep the last, the model's at first), on other layouts
  // the arms are the model's. False, nothing changed, as WindowEstimator's.
  bool Update(const TactileSample& sample, std::string* error);

  // The newest sample's row in the object's layout: each contact's columns
  // and the flags, the joints and hanging links from its theta and l with
  // their std from its covariance. Called once after every
  // Update, the rows are EstimateChainOnlineStream's, bit for bit (each
  // row's hanging links solved from the previous row's). False with why
  // when the hanging links' statics cannot be solved, or before an Update.
  bool CalculateEstimate(ChainStateRow* row, std::string* error);

  const StateLayout& layout() const;
  // Samples in the window, and whether a sample has been accepted.
  std::size_t window_samples() const;
  bool initialized() const;
  // Whether the contacted part is the paper's object (two adjacent links
  // on two arms of one radius, as the person's).
  bool has_contacted_part() const;
  // The contacted part's estimator: its SampleEstimate (state and
  // covariance, what ComputeChainForceRow takes) and summary(). On a
  // layout without one (has_contacted_part() false) an estimator that
  // holds no sample.
  const WindowEstimator& contacted_part() const;
  // On a layout without one: the last update's summary (false with why
  // before an update, or on the person's layout).
  bool summary(ChainWindowSummary* summary, std::string* error) const;

 private:
  ChainWindowEstimator();
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cradle

#endif  // CRADLE_CHAIN_WINDOW_ESTIMATOR_H_
