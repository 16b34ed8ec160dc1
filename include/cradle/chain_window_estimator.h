// The online API for an object of N links whose contacted part is the
// paper's object (the bundled person): WindowEstimator on that part, and
// per estimate the object's own columns (joints, hanging links) with their
// std, as EstimateChainOnlineStream writes them.
#ifndef CRADLE_CHAIN_WINDOW_ESTIMATOR_H_
#define CRADLE_CHAIN_WINDOW_ESTIMATOR_H_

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
  // An estimator of `model` (Model::is_chain(), a layout whose contacted
  // part is the paper's object); false with the model's line and why not
  // (as EstimateChainLog refuses it) otherwise.
  static bool Create(const Model& model, const EstimatorOptions& options,
                     std::unique_ptr<ChainWindowEstimator>* estimator, std::string* error);
  ~ChainWindowEstimator();

  // WindowEstimator::Update: theta1, theta2 the readings of the two arms
  // (NaN: none), arm_offset arm 2's (NaN: keep the last, the model's at
  // first). False, nothing changed, as WindowEstimator's.
  bool Update(const TactileSample& sample, std::string* error);

  // The newest sample's row in the object's layout: the contacted part's
  // twelve columns and flags, the joints and hanging links from its theta
  // and l with their std from its covariance. Called once after every
  // Update, the rows are EstimateChainOnlineStream's, bit for bit (each
  // row's hanging links solved from the previous row's). False with why
  // when the hanging links' statics cannot be solved, or before an Update.
  bool CalculateEstimate(ChainStateRow* row, std::string* error);

  const StateLayout& layout() const;
  // The contacted part's estimator: its SampleEstimate (state and
  // covariance, what ComputeChainForceRow takes) and summary().
  const WindowEstimator& contacted_part() const;

 private:
  ChainWindowEstimator();
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cradle

#endif  // CRADLE_CHAIN_WINDOW_ESTIMATOR_H_
