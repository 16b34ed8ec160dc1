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

#include "cradle/chain_state_file.h"
#include "cradle/estimator_options.h"
#include "cradle/export.h"
#include "cradle/model.h"
#include "cradle/state.h"
#include "cradle/tactile_log.h"
#include "cradle/window_estimator.h"

namespace cradle {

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

 private:
  ChainWindowEstimator();
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cradle

#endif  // CRADLE_CHAIN_WINDOW_ESTIMATOR_H_
