#include "solver/sample_start.h"

#include <cmath>

#include "cradle/kinematics.h"

namespace cradle {
namespace internal {
namespace {

// l from eq. 11 when solvable, clamped to the links; `fallback` otherwise.
Eigen::Vector2d LinkLengthsOr(const Model& model, const Eigen::Vector2d& theta,
                              const Eigen::Vector2d& arm_offset, const Eigen::Vector2d& fallback) {
  Eigen::Vector2d l;
  if (!SolveLinkLengths<double>(theta(0), theta(1), model.arm_radius, arm_offset,
                                model.min_abs_sin, &l)) {
    return fallback;
  }
  return l.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(model.link_lengths);
}

}  // namespace

StateVector InitialState(const Model& model, const Eigen::Vector2d& angles,
                         const Eigen::Vector2d& arm_offset) {
  StateVector x = StateVector::Zero();
  x.segment<2>(StateIndex::kTheta) = angles;
  x.segment<2>(StateIndex::kL) = LinkLengthsOr(model, angles, arm_offset, 0.5 * model.link_lengths);
  return x;
}

StateVector PredictState(const Model& model, const StateVector& previous, double dt,
                         const Eigen::Vector2d& arm_offset) {
  StateVector x = previous;
  const Eigen::Vector2d theta_dot = previous.segment<2>(StateIndex::kThetaDot);
  const Eigen::Vector2d theta_ddot = previous.segment<2>(StateIndex::kThetaDdot);
  const Eigen::Vector2d delta_theta = dt * theta_dot + 0.5 * dt * dt * theta_ddot;
  x.segment<2>(StateIndex::kTheta) += delta_theta;
  x.segment<2>(StateIndex::kThetaDot) += dt * theta_ddot;
  const Eigen::Vector2d l_predicted =
      previous.segment<2>(StateIndex::kL) + dt * previous.segment<2>(StateIndex::kLDot);
  x.segment<2>(StateIndex::kL) = LinkLengthsOr(model, x.segment<2>(StateIndex::kTheta), arm_offset,
                                        l_predicted.cwiseMax(Eigen::Vector2d::Zero())
                                            .cwiseMin(model.link_lengths));
  const Eigen::Vector2d delta_l = x.segment<2>(StateIndex::kL) - previous.segment<2>(StateIndex::kL);
  x.segment<2>(StateIndex::kSlip) += Slip<double>(delta_l, delta_theta, model.arm_radius);
  return x;
}

StateVector WithClosedLinkLengths(const Model& model, StateVector x,
                                  const Eigen::Vector2d& arm_offset) {
  x.segment<2>(StateIndex::kL) = LinkLengthsOr(model, x.segment<2>(StateIndex::kTheta), arm_offset,
                                               x.segment<2>(StateIndex::kL));
  return x;
}

Eigen::Vector2d FirstAngleGuess(const std::array<double, 2>& reading) {
  constexpr double kHalfPi = 1.57079632679489661923;
  const bool has1 = !std::isnan(reading[0]), has2 = !std::isnan(reading[1]);
  if (has1 && has2) return Eigen::Vector2d(reading[0], reading[1]);
  if (has1) return Eigen::Vector2d(reading[0], reading[0] - kHalfPi);
  if (has2) return Eigen::Vector2d(reading[1] + kHalfPi, reading[1]);
  return Eigen::Vector2d(1.5 * kHalfPi, 0.5 * kHalfPi);
}

}  // namespace internal
}  // namespace cradle
