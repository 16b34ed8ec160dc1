// The states a sample starts from (sample_start.h): the first sample's
// angle guess and state, and the prediction of the next.
#include "solver/sample_start.h"

#include <cmath>
#include <limits>

#include "cradle/kinematics.h"
#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kHalfPi = 1.57079632679489661923;

// The substitute geometry of data/ (r_a = 0.1 m, r_rl = (-0.6, 0) m,
// a = 0.8 m).
Model Geometry() {
  Model model;
  model.arm_radius = 0.1;
  model.arm_offset = Eigen::Vector2d(-0.6, 0.0);
  model.link_lengths = Eigen::Vector2d(0.8, 0.8);
  return model;
}

Eigen::Vector2d Eq11Residual(const Model& model, const StateVector& x,
                             const Eigen::Vector2d& arm_offset) {
  return PositionConstraint<double>(x(StateIndex::kTheta), x(StateIndex::kTheta + 1),
                                    x(StateIndex::kL), x(StateIndex::kL + 1), model.arm_radius,
                                    arm_offset);
}

// Each of the four cases: both readings, one (the other angle put at right
// angles to it, the best-conditioned configuration), none.
TEST(FirstAngleGuess, TheFourCases) {
  EXPECT_EQ(FirstAngleGuess({2.3, 0.8}), Eigen::Vector2d(2.3, 0.8));
  EXPECT_EQ(FirstAngleGuess({2.3, kNaN}), Eigen::Vector2d(2.3, 2.3 - kHalfPi));
  EXPECT_EQ(FirstAngleGuess({kNaN, 0.8}), Eigen::Vector2d(0.8 + kHalfPi, 0.8));
  EXPECT_EQ(FirstAngleGuess({kNaN, kNaN}), Eigen::Vector2d(0.75 * M_PI, 0.25 * M_PI));
}

// Angles, rates zero, l solving eq. 11 (a wrong sign or swapped lengths
// leave a residual of the order of the links), slip zero.
TEST(InitialState, SolvesEq11WithRatesAndSlipZero) {
  const Model model = Geometry();
  const Eigen::Vector2d angles(2.356194490192345, 0.7853981633974483);
  const StateVector x = InitialState(model, angles, model.arm_offset);
  EXPECT_EQ(x.segment<2>(StateIndex::kTheta), angles);
  EXPECT_LT(Eq11Residual(model, x, model.arm_offset).norm(), 1e-12);
  EXPECT_GT(x(StateIndex::kL), 0.0);
  EXPECT_LT(x(StateIndex::kL), model.link_lengths(0));
  StateVector rest = x;
  rest.segment<2>(StateIndex::kTheta).setZero();
  rest.segment<2>(StateIndex::kL).setZero();
  EXPECT_EQ(rest, StateVector::Zero());
}

// Where eq. 11's solution lies past a link end it is clamped to [0, a]
// (the bounds the solve keeps); where eq. 11 is singular, l falls back to
// the links' middle.
TEST(InitialState, ClampsLToTheLinks) {
  const Model model = Geometry();
  const Eigen::Vector2d angles(2.356194490192345, 0.7853981633974483);
  // Arms far apart: both contacts beyond the ends.
  const Eigen::Vector2d far_apart(-3.0, 0.0);
  Eigen::Vector2d l;
  ASSERT_TRUE(SolveLinkLengths<double>(angles(0), angles(1), model.arm_radius, far_apart,
                                       model.min_abs_sin, &l));
  ASSERT_GT(l.minCoeff(), model.link_lengths.maxCoeff()) << "the case under test";
  EXPECT_EQ(InitialState(model, angles, far_apart).segment<2>(StateIndex::kL),
            model.link_lengths);
  // The links crossing behind the arms: negative lengths.
  const Eigen::Vector2d crossed(2.356194490192345 - M_PI, 0.7853981633974483 + M_PI);
  ASSERT_TRUE(SolveLinkLengths<double>(crossed(0), crossed(1), model.arm_radius, model.arm_offset,
                                       model.min_abs_sin, &l));
  ASSERT_LT(l.maxCoeff(), 0.0) << "the case under test";
  EXPECT_EQ(InitialState(model, crossed, model.arm_offset).segment<2>(StateIndex::kL),
            Eigen::Vector2d::Zero());
  // Parallel links.
  EXPECT_EQ(InitialState(model, Eigen::Vector2d(1.0, 1.0), model.arm_offset)
                .segment<2>(StateIndex::kL),
            0.5 * model.link_lengths);
}

// theta by the constant-acceleration step, theta_dot by the acceleration,
// l re-solved from eq. 11 at the new angles, d advanced by eq. 12 with the
// change of l and theta (a slip advanced with the old l, or with the rates
// instead of the changes, fails here).
TEST(PredictState, AdvancesThetaKeepsEq11AndAdvancesTheSlip) {
  const Model model = Geometry();
  StateVector previous = InitialState(model, Eigen::Vector2d(2.3, 0.8), model.arm_offset);
  previous.segment<2>(StateIndex::kThetaDot) = Eigen::Vector2d(0.4, -0.3);
  previous.segment<2>(StateIndex::kThetaDdot) = Eigen::Vector2d(2.0, 1.5);
  previous.segment<2>(StateIndex::kLDot) = Eigen::Vector2d(0.01, -0.02);
  previous.segment<2>(StateIndex::kSlip) = Eigen::Vector2d(1e-3, -2e-3);
  const double dt = 0.005;
  const Eigen::Vector2d offset(-0.601, 0.002);  // the arms moved a little
  const StateVector x = PredictState(model, previous, dt, offset);

  const Eigen::Vector2d theta_dot = previous.segment<2>(StateIndex::kThetaDot);
  const Eigen::Vector2d theta_ddot = previous.segment<2>(StateIndex::kThetaDdot);
  const Eigen::Vector2d delta_theta = dt * theta_dot + 0.5 * dt * dt * theta_ddot;
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(x(StateIndex::kTheta + i), previous(StateIndex::kTheta + i) + delta_theta(i),
                1e-15);
    EXPECT_NEAR(x(StateIndex::kThetaDot + i), theta_dot(i) + dt * theta_ddot(i), 1e-15);
    EXPECT_EQ(x(StateIndex::kThetaDdot + i), theta_ddot(i));
  }
  EXPECT_LT(Eq11Residual(model, x, offset).norm(), 1e-12);
  // Eq. 12: d1 += dl1 + r_a dtheta1, d2 += dl2 - r_a dtheta2.
  const Eigen::Vector2d delta_l =
      x.segment<2>(StateIndex::kL) - previous.segment<2>(StateIndex::kL);
  EXPECT_GT(delta_l.cwiseAbs().minCoeff(), 0.0) << "the case under test: l moved";
  EXPECT_NEAR(x(StateIndex::kSlip),
              previous(StateIndex::kSlip) + delta_l(0) + model.arm_radius * delta_theta(0), 1e-15);
  EXPECT_NEAR(x(StateIndex::kSlip + 1),
              previous(StateIndex::kSlip + 1) + delta_l(1) - model.arm_radius * delta_theta(1),
              1e-15);
}

// Where eq. 11 cannot be solved (parallel links), l is carried on by its
// rate, within the links.
TEST(PredictState, CarriesLOnByItsRateWhereEq11IsSingular) {
  const Model model = Geometry();
  StateVector previous = StateVector::Zero();
  previous.segment<2>(StateIndex::kTheta) = Eigen::Vector2d(1.0, 1.0);
  previous.segment<2>(StateIndex::kL) = Eigen::Vector2d(0.4, 0.79);
  previous.segment<2>(StateIndex::kLDot) = Eigen::Vector2d(1.0, 4.0);
  const StateVector x = PredictState(model, previous, 0.005, model.arm_offset);
  EXPECT_NEAR(x(StateIndex::kL), 0.405, 1e-15);
  EXPECT_EQ(x(StateIndex::kL + 1), model.link_lengths(1));  // 0.81 clamped
}

}  // namespace
}  // namespace internal
}  // namespace cradle
