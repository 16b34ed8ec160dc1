// Internal: the offline estimate as a mixture over each contact angle's two
// motion models (constant velocity, constant acceleration) where the data
// do not settle which one the angle follows.
//
// The estimator solves with one model per angle, the one of higher weight.
// The other model's posterior is carried by each angle's two Kalman
// smoothers (SmoothAngle): with m and P the smoothed (theta, theta_dot) and
// their covariance under the chosen (c) and the other (o) model, w the
// other's weight in the reported mean and p its probability, the mean and
// the expected squared error about it are
//
//   mean = m_c + w (m_o - m_c)
//   cov  = (1 - p) (P_c + w^2 d d^T) + p (P_o + (1 - w)^2 d d^T),  d = m_o - m_c
//        = P_c + [p (P_o - P_c) + ((1 - p) w^2 + p (1 - w)^2) d d^T];
//
// with w = p, the law of total variance (the bracket's last factor is then
// w (1 - w)). The two angles' indicators are independent, so the bracket is
// per angle.
// The rest of the state (l, their rates, d) follows the angles through the
// solve's own posterior: a change of the angles' mean by D and of their
// covariance by A moves the state by G D and its covariance by G A G^T,
// G = Sigma_(x,a) Sigma_(a,a)^-1 (a: theta and theta_dot; exact where the
// rest is a linear function of the angles plus independent error, as eqs.
// 11 and 17 linearized make it).
#ifndef CRADLE_SRC_MODEL_MIXTURE_H_
#define CRADLE_SRC_MODEL_MIXTURE_H_

#include <array>
#include <vector>

#include "Eigen/Core"
#include "cradle/state.h"
#include "motion_prior_tuner.h"

namespace cradle {
namespace internal {

// Below it the other model's weight counts as 0: the estimate is the chosen
// model's alone, bit for bit.
inline constexpr double kMinMixtureWeight = 1e-3;

struct ModelMixture {
  // Per angle, whether the other model counts (its weight or probability
  // at least kMinMixtureWeight).
  std::array<bool, 2> mixes{};
  // Per angle and log row: the mixture's change of (theta, theta_dot)'s
  // mean and covariance (the bracket above); empty where the angle does not
  // mix.
  std::array<std::vector<AngleMoments>, 2> change;

  bool active() const { return mixes[0] || mixes[1]; }
  // Sets angle `j`'s changes from its two smoothers' difference at each
  // row, (theta, theta_dot)'s mean and covariance under the other model
  // minus the chosen one's (`negated`: the chosen minus the other's), the
  // other's weight w and probability p (both < kMinMixtureWeight: none).
  // The changes take the differences' place.
  void SetAngle(int j, double weight, double probability, bool negated,
                std::vector<AngleMoments> difference);
  // Row `row`'s state and covariance from the chosen model's to the
  // mixture's; unchanged where no angle mixes or the angles' covariance is
  // not positive definite.
  void Apply(std::size_t row, StateVector* x, StateMatrix* covariance) const;
};

// The stacking weight of model b against model a (Yao, Vehtari, Simpson and
// Gelman 2018): the w in [0, 1] maximizing sum_i log((1 - w) p_a,i + w p_b,i)
// over the readings' leave-one-out predictive densities (logs given, one per
// reading, the same readings for both; taken by value, as the densities are
// worked out in their place).
double StackingWeight(std::vector<double> log_density_a, std::vector<double> log_density_b);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MODEL_MIXTURE_H_
