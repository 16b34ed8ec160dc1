// Internal: the offline choice of the motion prior (batch, fixed-lag) over
// a whole log, and the report's words on it.
#ifndef CRADLE_SRC_OFFLINE_PRIOR_H_
#define CRADLE_SRC_OFFLINE_PRIOR_H_

#include <array>
#include <string>
#include <vector>

#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/tactile_log.h"

namespace cradle {

// The motion prior of each contact angle over the whole log: its model, q
// and the readings' std by maximum marginal likelihood (MotionPriorTuner),
// within what `options` leaves open (motion_model, motion_psd > 0,
// estimate_theta_std); the starting prior's entries for a sensor with fewer
// than kOfflinePsdMinReadings readings. `at_limit` (optional): q is at the
// edge of its search grid.
MotionPrior ChooseMotionPrior(const Model& model, const TactileLog& log,
                              const EstimatorOptions& options,
                              std::array<bool, 2>* at_limit = nullptr);

// The report's warnings for an estimated reading std far from the model's.
std::vector<std::string> ThetaStdWarnings(const Model& model, const EstimatorOptions& options,
                                          const MotionPrior& prior);

}  // namespace cradle

#endif  // CRADLE_SRC_OFFLINE_PRIOR_H_
