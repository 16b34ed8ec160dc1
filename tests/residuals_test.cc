#include "residuals.h"

#include <memory>
#include <random>

#include "ceres/numeric_diff_cost_function.h"
#include "gtest/gtest.h"

namespace cradle {
namespace {

StateVector RandomState(std::mt19937* engine) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  StateVector x;
  x << 2.3 + 0.2 * u(*engine), 0.8 + 0.2 * u(*engine), u(*engine), u(*engine),
      0.3 + 0.1 * u(*engine), 0.3 + 0.1 * u(*engine), 0.2 * u(*engine), 0.2 * u(*engine),
      0.05 * u(*engine), 0.05 * u(*engine), 3.0 * u(*engine), 3.0 * u(*engine);
  return x;
}

// Largest |autodiff - central difference| over the Jacobian entries,
// relative to the largest entry.
double JacobianMismatch(const ceres::CostFunction& autodiff, const ceres::CostFunction& numeric,
                        const std::vector<const double*>& x) {
  const int m = autodiff.num_residuals();
  const std::size_t blocks = autodiff.parameter_block_sizes().size();
  std::vector<std::vector<double>> ja(blocks, std::vector<double>(m * kStateSize)),
      jn(blocks, std::vector<double>(m * kStateSize));
  std::vector<double*> pa, pn;
  for (std::size_t i = 0; i < blocks; ++i) {
    pa.push_back(ja[i].data());
    pn.push_back(jn[i].data());
  }
  std::vector<double> ra(m), rn(m);
  EXPECT_TRUE(autodiff.Evaluate(x.data(), ra.data(), pa.data()));
  EXPECT_TRUE(numeric.Evaluate(x.data(), rn.data(), pn.data()));
  double worst = 0.0, scale = 1e-12;
  for (std::size_t i = 0; i < blocks; ++i) {
    for (std::size_t j = 0; j < ja[i].size(); ++j) {
      worst = std::max(worst, std::abs(ja[i][j] - jn[i][j]));
      scale = std::max(scale, std::abs(ja[i][j]));
    }
  }
  return worst / scale;
}

TEST(Residuals, AutodiffJacobiansMatchNumericDifferences) {
  std::mt19937 engine(4);
  const Eigen::Vector2d offset(-0.6, 0.02), offset_dot(0.03, -0.01), q(0.3, 0.7);
  for (int trial = 0; trial < 5; ++trial) {
    const StateVector a = RandomState(&engine), b = RandomState(&engine);
    using ceres::CENTRAL;
    using ceres::NumericDiffCostFunction;
    const std::unique_ptr<ceres::CostFunction> measurement(
        AngleMeasurementResidual::Create(1, 0.8, 0.01));
    const NumericDiffCostFunction<AngleMeasurementResidual, CENTRAL, 1, kStateSize>
        measurement_numeric(new AngleMeasurementResidual(1, 0.8, 0.01));
    EXPECT_LT(JacobianMismatch(*measurement, measurement_numeric, {a.data()}), 1e-7);

    const std::unique_ptr<ceres::CostFunction> position(
        PositionConstraintResidual::Create(0.1, offset, 1e-4));
    const NumericDiffCostFunction<PositionConstraintResidual, CENTRAL, 2, kStateSize>
        position_numeric(new PositionConstraintResidual(0.1, offset, 1e-4));
    EXPECT_LT(JacobianMismatch(*position, position_numeric, {a.data()}), 1e-7);

    const std::unique_ptr<ceres::CostFunction> velocity(
        VelocityConstraintResidual::Create(0.1, offset_dot, 1e-3));
    const NumericDiffCostFunction<VelocityConstraintResidual, CENTRAL, 2, kStateSize>
        velocity_numeric(new VelocityConstraintResidual(0.1, offset_dot, 1e-3));
    EXPECT_LT(JacobianMismatch(*velocity, velocity_numeric, {a.data()}), 1e-7);

    // Both models, and one of each.
    for (const std::array<MotionModel, 2> models :
         {std::array<MotionModel, 2>{MotionModel::kConstantVelocity, MotionModel::kConstantVelocity},
          std::array<MotionModel, 2>{MotionModel::kConstantAcceleration,
                                     MotionModel::kConstantVelocity},
          std::array<MotionModel, 2>{MotionModel::kConstantAcceleration,
                                     MotionModel::kConstantAcceleration}}) {
      const std::unique_ptr<ceres::CostFunction> motion(
          MotionPriorResidual::Create(0.01, models, q, 5.0, Eigen::Vector2d(0.01, 0.02)));
      const NumericDiffCostFunction<MotionPriorResidual, CENTRAL, MotionPriorResidual::kRows,
                                    kStateSize, kStateSize>
          motion_numeric(new MotionPriorResidual(0.01, models, q, 5.0, Eigen::Vector2d(0.01, 0.02)));
      EXPECT_LT(JacobianMismatch(*motion, motion_numeric, {a.data(), b.data()}), 1e-7);
    }

    const std::unique_ptr<ceres::CostFunction> slip(SlipIncrementResidual::Create(0.1, 1e-6));
    const NumericDiffCostFunction<SlipIncrementResidual, CENTRAL, 2, kStateSize, kStateSize>
        slip_numeric(new SlipIncrementResidual(0.1, 1e-6));
    EXPECT_LT(JacobianMismatch(*slip, slip_numeric, {a.data(), b.data()}), 1e-7);

    const std::unique_ptr<ceres::CostFunction> hold(AccelerationHoldResidual::Create({true, false}));
    const NumericDiffCostFunction<AccelerationHoldResidual, CENTRAL, 2, kStateSize> hold_numeric(
        new AccelerationHoldResidual({true, false}));
    EXPECT_LT(JacobianMismatch(*hold, hold_numeric, {a.data()}), 1e-7);

    const Eigen::Vector2d guess(2.3, 0.8), links(0.8, 0.8);
    const std::unique_ptr<ceres::CostFunction> initial(
        InitialPriorResidual::Create(1e-6, 3.0, guess, 1.0, links, 30.0));
    const NumericDiffCostFunction<InitialPriorResidual, CENTRAL, InitialPriorResidual::kRows,
                                  kStateSize>
        initial_numeric(new InitialPriorResidual(1e-6, 3.0, guess, 1.0, links, 30.0));
    EXPECT_LT(JacobianMismatch(*initial, initial_numeric, {a.data()}), 1e-7);
  }
}

TEST(Residuals, WrittenOutConstraintJacobiansMatchAutodiff) {
  // LinearizeConstraints against PositionConstraintResidual and
  // VelocityConstraintResidual, at random states with moving arms.
  std::mt19937 engine(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    StateVector x = RandomState(&engine);
    if (trial % 2 == 1) x.head<2>() += Eigen::Vector2d(3.0 * u(engine), 3.0 * u(engine));
    const double arm_radius = 0.1 + 0.05 * u(engine);
    const Eigen::Vector2d arm_offset(-0.6 + 0.1 * u(engine), 0.05 * u(engine));
    const Eigen::Vector2d arm_offset_dot(0.2 * u(engine), 0.2 * u(engine));
    const double position_std = 1e-4, velocity_std = 2e-3;
    ConstraintLinearization c;
    LinearizeConstraints(x, arm_radius, arm_offset, arm_offset_dot, position_std, velocity_std,
                         &c);
    const std::unique_ptr<ceres::CostFunction> position(
        PositionConstraintResidual::Create(arm_radius, arm_offset, position_std));
    const std::unique_ptr<ceres::CostFunction> velocity(
        VelocityConstraintResidual::Create(arm_radius, arm_offset_dot, velocity_std));
    const ceres::CostFunction* functions[] = {position.get(), velocity.get()};
    for (int f = 0; f < 2; ++f) {
      double residual[2];
      Eigen::Matrix<double, 2, kStateSize, Eigen::RowMajor> jacobian;
      const double* parameters[] = {x.data()};
      double* jacobians[] = {jacobian.data()};
      ASSERT_TRUE(functions[f]->Evaluate(parameters, residual, jacobians));
      for (int r = 0; r < 2; ++r) {
        const double scale = std::max(1.0, std::abs(residual[r]));
        EXPECT_NEAR(c.residual(2 * f + r), residual[r], 1e-12 * scale) << trial << " " << f;
        const double jacobian_scale = std::max(1.0, jacobian.row(r).cwiseAbs().maxCoeff());
        for (int e = 0; e < kStateSize; ++e) {
          const double written =
              e < ConstraintLinearization::kStates ? c.jacobian(2 * f + r, e) : 0.0;
          EXPECT_NEAR(written, jacobian(r, e), 1e-12 * jacobian_scale)
              << "trial " << trial << ", eq. " << (f == 0 ? 11 : 17) << ", row " << r
              << ", state entry " << e;
        }
      }
    }
  }
}

TEST(Residuals, MotionPriorIsTheExactDiscreteWhiteNoiseAcceleration) {
  const double dt = 0.013, q = 0.4;
  const Eigen::Matrix2d w = WhiteNoiseAccelerationSqrtInformation(dt, q);
  Eigen::Matrix2d covariance;
  covariance << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  covariance *= q;
  EXPECT_LT(((w.transpose() * w) * covariance - Eigen::Matrix2d::Identity()).norm(), 1e-9);
  // A constant-velocity path costs nothing (the accelerations held at zero).
  StateVector a = StateVector::Zero(), b = StateVector::Zero();
  a << 2.3, 0.8, -0.5, 0.4, 0.3, 0.25, 0.1, -0.2, 0.0, 0.0, 0.0, 0.0;
  b = a;
  b.segment<2>(StateIndex::kTheta) += dt * a.segment<2>(StateIndex::kThetaDot);
  b.segment<2>(StateIndex::kL) += dt * a.segment<2>(StateIndex::kLDot);
  const std::array<MotionModel, 2> velocity = {MotionModel::kConstantVelocity,
                                               MotionModel::kConstantVelocity};
  const MotionPriorResidual motion(dt, velocity, Eigen::Vector2d(q, q), q, Eigen::Vector2d(0.01, 0.01));
  double residual[MotionPriorResidual::kRows];
  ASSERT_TRUE(motion(a.data(), b.data(), residual));
  for (double r : residual) EXPECT_NEAR(r, 0.0, 1e-12);
}

// The white-noise-jerk covariance against its definition, integrated
// numerically: Q = q int_0^dt Phi(s) G G^T Phi(s)^T ds, G = [0 0 1]^T.
TEST(Residuals, MotionPriorIsTheExactDiscreteWhiteNoiseJerk) {
  const double dt = 0.013, q = 40.0;
  Eigen::Matrix3d integral = Eigen::Matrix3d::Zero();
  const int steps = 400;  // Simpson's rule, exact for the quartic integrand up to rounding
  for (int i = 0; i <= steps; ++i) {
    const double s = dt * i / steps;
    const Eigen::Vector3d column(0.5 * s * s, s, 1.0);  // Phi(s) G
    const double weight = (i == 0 || i == steps) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    integral += weight * column * column.transpose();
  }
  integral *= q * dt / (3.0 * steps);
  const Eigen::Matrix3d w = WhiteNoiseJerkSqrtInformation(dt, q);
  EXPECT_LT(((w.transpose() * w) * integral - Eigen::Matrix3d::Identity()).norm(), 1e-8);
  // A constant-acceleration path costs nothing.
  StateVector a = StateVector::Zero();
  a << 2.3, 0.8, -0.5, 0.4, 0.3, 0.25, 0.1, -0.2, 0.0, 0.0, 1.5, -2.5;
  StateVector b = a;
  const Eigen::Vector2d rate = a.segment<2>(StateIndex::kThetaDot),
                        acceleration = a.segment<2>(StateIndex::kThetaDdot);
  b.segment<2>(StateIndex::kTheta) += dt * rate + 0.5 * dt * dt * acceleration;
  b.segment<2>(StateIndex::kThetaDot) += dt * acceleration;
  b.segment<2>(StateIndex::kL) += dt * a.segment<2>(StateIndex::kLDot);
  const std::array<MotionModel, 2> jerk = {MotionModel::kConstantAcceleration,
                                           MotionModel::kConstantAcceleration};
  const MotionPriorResidual motion(dt, jerk, Eigen::Vector2d(q, q), 0.4, Eigen::Vector2d(0.01, 0.01));
  double residual[MotionPriorResidual::kRows];
  ASSERT_TRUE(motion(a.data(), b.data(), residual));
  for (double r : residual) EXPECT_NEAR(r, 0.0, 1e-9);
  // ... and a jerk does (the residual is whitened: one sigma of jerk noise
  // over dt is about one unit).
  b(StateIndex::kThetaDdot) += 0.1;
  ASSERT_TRUE(motion(a.data(), b.data(), residual));
  EXPECT_GT(std::abs(residual[2]), 1e-3);
}

TEST(Residuals, SlipIncrementVanishesOnEquation12) {
  StateVector a = StateVector::Zero(), b = StateVector::Zero();
  a << 2.3, 0.8, 0, 0, 0.3, 0.25, 0, 0, 0.01, -0.02, 0, 0;
  b << 2.25, 0.83, 0, 0, 0.31, 0.22, 0, 0, 0, 0, 0, 0;
  b(StateIndex::kSlip) = a(StateIndex::kSlip) + (0.31 - 0.3) + 0.1 * (2.25 - 2.3);
  b(StateIndex::kSlip + 1) = a(StateIndex::kSlip + 1) + (0.22 - 0.25) - 0.1 * (0.83 - 0.8);
  const SlipIncrementResidual slip(0.1, 1e-6);
  double residual[2];
  ASSERT_TRUE(slip(a.data(), b.data(), residual));
  EXPECT_NEAR(residual[0], 0.0, 1e-9);
  EXPECT_NEAR(residual[1], 0.0, 1e-9);
}

}  // namespace
}  // namespace cradle
