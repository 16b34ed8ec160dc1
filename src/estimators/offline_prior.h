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
#include "estimators/model_mixture.h"
#include "estimators/motion_prior_tuner.h"

namespace cradle {

// The span of readings the fair likelihood conditions on (s): the
// comparison is of p(z(t > t0 + span) | z(t <= t0 + span)).
// 0.5 s: on the benchmark's prior samples, 1 s made constant-velocity
// samples' rate std too narrow (theta_dot NEES 2.2, 0.5 s: 1.55) for no
// gain on constant-acceleration ones (docs/design.md, "The motion model").
inline constexpr double kModelConditioningSpan = 0.5;

// One angle's two models weighed on its readings, each at its averaged q
// and std (MotionPriorTuner::BestFor).
struct MotionModelWeights {
  // The stacking weight of constant acceleration (StackingWeight over the
  // smoothers' leave-one-out densities): the mean's mixture.
  double acceleration_weight = 0.0;
  // Its posterior probability by the fair likelihood (equal prior odds;
  // MotionPriorTuner::ConditionalLogLikelihood, the whole log's where the
  // readings do not outlast the span): the covariance's.
  double acceleration_probability = 0.0;
  // By model: constant velocity, constant acceleration.
  std::array<double, 2> psd{}, reading_std{};
  std::array<bool, 2> at_edge{};
  // Per log row, the constant-acceleration smoother's (theta, theta_dot)
  // mean and covariance minus the constant-velocity one's (SmoothAngleInto):
  // what the mixture needs of the two, in the space of one.
  std::vector<AngleMoments> difference;
  // By model, the smoother's leave-one-out log densities (SmoothAngleInto);
  // given up to StackingWeight. A caller may reserve them beforehand.
  std::array<std::vector<double>, 2> leave_one_out_log_density;
};
// `tuner`: every reading of `sensor` added (the conditioning span set);
// `times`: the log's rows, `readings` that sensor's at them (NaN: none).
// False where a model cannot be weighed (too few readings, or not
// considered).
bool WeighMotionModels(const MotionPriorTuner& tuner, int sensor, const std::vector<double>& times,
                       const std::vector<double>& readings, MotionModelWeights* weights);

// The motion prior of each contact angle over the whole log, within what
// `options` leaves open (motion_model, motion_psd > 0, estimate_theta_std);
// the starting prior's entries for a sensor with fewer than
// kOfflinePsdMinReadings readings. q and the std by maximum marginal
// likelihood (MotionPriorTuner, q averaged); the model with `motion_model:
// auto` the one of higher stacking weight (WeighMotionModels), and
// `mixture` (optional) then carries the other (ModelMixture: the mean by
// the stacking weights, the covariance the expected squared error about it
// under the fair likelihood's probabilities). `at_limit` (optional): q is at
// the edge of its search grid.
MotionPrior ChooseMotionPrior(const Model& model, const TactileLog& log,
                              const EstimatorOptions& options,
                              std::array<bool, 2>* at_limit = nullptr,
                              internal::ModelMixture* mixture = nullptr);

// The report's warnings for an estimated reading std far from the model's;
// `first_skin`: the number of skins before the prior's two (their names,
// theta<first_skin + 1> and on).
std::vector<std::string> ThetaStdWarnings(const Model& model, const EstimatorOptions& options,
                                          const MotionPrior& prior, int first_skin = 0);

}  // namespace cradle

#endif  // CRADLE_SRC_OFFLINE_PRIOR_H_
