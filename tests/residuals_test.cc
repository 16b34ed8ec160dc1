#include "solver/residuals.h"

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ceres/loss_function.h"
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
    const AngleMeasurementResidual measurement(1, 0.8, 0.01);
    const NumericDiffCostFunction<AngleMeasurementResidual, CENTRAL, 1, kStateSize>
        measurement_numeric(new AngleMeasurementResidual(measurement));
    EXPECT_LT(JacobianMismatch(*measurement.MakeCostFunction(), measurement_numeric, {a.data()}),
              1e-7);

    const ClosureResidual closure(0.1, offset, offset_dot, 1e-4, 1e-3);
    const NumericDiffCostFunction<ClosureResidual, CENTRAL, ClosureResidual::kRows, kStateSize>
        closure_numeric(new ClosureResidual(closure));
    EXPECT_LT(JacobianMismatch(*closure.MakeCostFunction(), closure_numeric, {a.data()}), 1e-7);

    // Both models, and one of each.
    for (const std::array<MotionModel, 2> models :
         {std::array<MotionModel, 2>{MotionModel::kConstantVelocity, MotionModel::kConstantVelocity},
          std::array<MotionModel, 2>{MotionModel::kConstantAcceleration,
                                     MotionModel::kConstantVelocity},
          std::array<MotionModel, 2>{MotionModel::kConstantAcceleration,
                                     MotionModel::kConstantAcceleration}}) {
      const MotionPriorResidual motion(0.01, models, q, 5.0, Eigen::Vector2d(0.01, 0.02));
      const NumericDiffCostFunction<MotionPriorResidual, CENTRAL, MotionPriorResidual::kRows,
                                    kStateSize, kStateSize>
          motion_numeric(new MotionPriorResidual(motion));
      EXPECT_LT(JacobianMismatch(*motion.MakeCostFunction(), motion_numeric, {a.data(), b.data()}),
                1e-7);
    }

    const SlipIncrementResidual slip(0.1, 1e-6);
    const NumericDiffCostFunction<SlipIncrementResidual, CENTRAL, 2, kStateSize, kStateSize>
        slip_numeric(new SlipIncrementResidual(slip));
    EXPECT_LT(JacobianMismatch(*slip.MakeCostFunction(), slip_numeric, {a.data(), b.data()}), 1e-7);

    const AccelerationHoldResidual hold(1);
    const NumericDiffCostFunction<AccelerationHoldResidual, CENTRAL, 1, kStateSize> hold_numeric(
        new AccelerationHoldResidual(hold));
    EXPECT_LT(JacobianMismatch(*hold.MakeCostFunction(), hold_numeric, {a.data()}), 1e-7);

    const Eigen::Vector2d guess(2.3, 0.8), links(0.8, 0.8);
    const InitialPriorResidual initial(1e-6, 3.0, guess, 1.0, links, 30.0);
    const NumericDiffCostFunction<InitialPriorResidual, CENTRAL, InitialPriorResidual::kRows,
                                  kStateSize>
        initial_numeric(new InitialPriorResidual(initial));
    EXPECT_LT(JacobianMismatch(*initial.MakeCostFunction(), initial_numeric, {a.data()}), 1e-7);
  }
}

// A unary residual's Linearize (its Jacobian written out, or its own
// autodiff) against the autodiff of its Ceres cost function at x: the
// residual, and every Jacobian column (zero outside the entries it spans).
template <typename Residual>
void ExpectLinearizationMatchesAutodiff(const Residual& residual, const StateVector& x,
                                        const std::string& what) {
  constexpr int m = Residual::kRows;
  const auto written = residual.Linearize(x);
  static_assert(decltype(written)::kRows == m, "Linearize gives kRows rows");
  Eigen::Matrix<double, m, kStateSize, Eigen::RowMajor> jacobian;
  Eigen::Matrix<double, m, 1> r;
  const double* parameters[] = {x.data()};
  double* jacobians[] = {jacobian.data()};
  ASSERT_TRUE(residual.MakeCostFunction()->Evaluate(parameters, r.data(), jacobians));
  constexpr int span = decltype(written)::kSpan;
  ASSERT_GE(written.first, 0);
  ASSERT_LE(written.first + span, kStateSize);
  for (int i = 0; i < m; ++i) {
    EXPECT_NEAR(written.residual(i), r(i), 1e-12 * std::max(1.0, std::abs(r(i))))
        << what << ", row " << i;
    const double scale = std::max(1.0, jacobian.row(i).cwiseAbs().maxCoeff());
    for (int e = 0; e < kStateSize; ++e) {
      const bool spanned = e >= written.first && e < written.first + span;
      const double entry = spanned ? written.jacobian(i, e - written.first) : 0.0;
      EXPECT_NEAR(entry, jacobian(i, e), 1e-12 * scale)
          << what << ", row " << i << ", state entry " << e;
    }
  }
}

TEST(Residuals, WrittenOutJacobiansMatchAutodiff) {
  // Every unary residual's Linearize, at random states with moving arms
  // (the angles also beyond one turn).
  std::mt19937 engine(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    StateVector x = RandomState(&engine);
    if (trial % 2 == 1) x.head<2>() += Eigen::Vector2d(3.0 * u(engine), 3.0 * u(engine));
    const double arm_radius = 0.1 + 0.05 * u(engine);
    const Eigen::Vector2d arm_offset(-0.6 + 0.1 * u(engine), 0.05 * u(engine));
    const Eigen::Vector2d arm_offset_dot(0.2 * u(engine), 0.2 * u(engine));
    const std::string at = "trial " + std::to_string(trial);
    ExpectLinearizationMatchesAutodiff(
        ClosureResidual(arm_radius, arm_offset, arm_offset_dot, 1e-4, 2e-3), x,
        "eqs. 11 and 17, " + at);
    for (int j = 0; j < 2; ++j) {
      ExpectLinearizationMatchesAutodiff(AngleMeasurementResidual(j, 1.0 + u(engine), 0.01, 3.0),
                                         x, "reading " + std::to_string(j) + ", " + at);
      ExpectLinearizationMatchesAutodiff(AccelerationHoldResidual(j), x,
                                         "hold " + std::to_string(j) + ", " + at);
    }
    ExpectLinearizationMatchesAutodiff(
        InitialPriorResidual(1e-6, 3.0, Eigen::Vector2d(2.3, 0.8), 1.0,
                             Eigen::Vector2d(0.8, 0.7), 30.0),
        x, "initial prior, " + at);
  }
}

TEST(Residuals, HuberIsCeresHuberLossAndFlagsWhereItDownWeights) {
  const double width = 3.0;
  const ceres::HuberLoss ceres_huber(width);
  for (const double norm : {0.0, 1.0, 2.999, 3.001, 4.0, 30.0}) {
    const double s = norm * norm;
    double rho[3];
    ceres_huber.Evaluate(s, rho);
    const RobustLoss loss = Huber(s, width);
    EXPECT_NEAR(loss.rho, rho[0], 1e-12 * std::max(1.0, rho[0])) << norm;
    EXPECT_NEAR(loss.weight, rho[1], 1e-15) << norm;
    EXPECT_EQ(loss.outside, norm > width) << norm;
    EXPECT_EQ(loss.outside, loss.weight < 1.0) << norm;
  }
  const RobustLoss off = Huber(100.0, 0.0);
  EXPECT_EQ(off.weight, 1.0);
  EXPECT_EQ(off.rho, 100.0);
  EXPECT_FALSE(off.outside);
}

TEST(Residuals, NormalEquationsOfAReadingCarryTheHuberWeight) {
  // A reading 5 sigma off: weight 3/5 on its one entry, flagged.
  StateVector x = StateVector::Zero();
  x(StateIndex::kTheta + 1) = 0.85;
  const AngleMeasurementResidual reading(1, 0.8, 0.01, 3.0);
  StateMatrix h = StateMatrix::Zero();
  StateVector g = StateVector::Zero();
  bool outside = false;
  const double cost = AddToNormalEquations(reading.Linearize(x), reading.huber_width(), &h, &g,
                                           &outside);
  EXPECT_TRUE(outside);
  EXPECT_EQ(reading.outlier_flag(), 1);
  const int e = StateIndex::kTheta + 1;
  EXPECT_NEAR(h(e, e), 0.6 * 1e4, 1e-6);
  EXPECT_NEAR(g(e), 0.6 * 100.0 * 5.0, 1e-9);
  EXPECT_NEAR(cost, 0.5 * (2.0 * 3.0 * 5.0 - 9.0), 1e-9);
  h(e, e) = 0.0;
  g(e) = 0.0;
  EXPECT_EQ(h.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(g.cwiseAbs().maxCoeff(), 0.0);
}

// The lists' inputs, as ChainSample has them.
struct ListedSample {
  std::array<double, 2> reading{};
  Eigen::Vector2d arm_offset = Eigen::Vector2d::Zero();
  Eigen::Vector2d arm_offset_dot = Eigen::Vector2d::Zero();
  bool first_of_log = false;
  Eigen::Vector2d angle_guess = Eigen::Vector2d::Zero();
  std::array<MotionModel, 2> motion_model{MotionModel::kConstantVelocity,
                                          MotionModel::kConstantVelocity};
};

TEST(Residuals, TheListsHoldWhatASampleAndAPairHave) {
  Model model;
  model.arm_radius = 0.1;
  model.link_lengths = Eigen::Vector2d(0.8, 0.8);
  const EstimatorOptions options;
  MotionPrior motion;
  motion.model = {MotionModel::kConstantAcceleration, MotionModel::kConstantVelocity};
  const ResidualContext context{model, options, motion};
  ListedSample sample;
  sample.motion_model = motion.model;  // its accelerations held as the prior says
  sample.reading = {std::nan(""), 0.7};
  std::vector<int> rows, flags;
  std::vector<double> widths;
  const auto list = [&](const ListedSample& s) {
    rows.clear();
    flags.clear();
    widths.clear();
    VisitUnaryResiduals(context, s, [&](const auto& residual) {
      rows.push_back(residual.kRows);
      flags.push_back(residual.outlier_flag());
      widths.push_back(residual.huber_width());
    });
  };
  list(sample);
  // Reading 2 (Huber, its flag), the held acceleration of angle 2, eqs. 11 and 17.
  EXPECT_EQ(rows, (std::vector<int>{1, 1, 4}));
  EXPECT_EQ(flags, (std::vector<int>{1, -1, -1}));
  EXPECT_EQ(widths, (std::vector<double>{options.residuals.huber_width, 0.0, 0.0}));
  sample.reading[0] = 2.3;
  sample.first_of_log = true;
  list(sample);
  EXPECT_EQ(rows, (std::vector<int>{1, 1, 1, 4, InitialPriorResidual::kRows}));
  EXPECT_EQ(flags, (std::vector<int>{0, 1, -1, -1, -1}));
  int pair_rows = 0;
  VisitPairResiduals(context, 0.01, [&](const auto& residual) { pair_rows += residual.kRows; });
  EXPECT_EQ(pair_rows, kPairRows);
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
