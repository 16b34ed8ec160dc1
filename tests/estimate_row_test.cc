// A solved sample as a state-file row (estimate_row.h): its std by
// first-order propagation, and its flags.
#include "solver/estimate_row.h"

#include <cmath>
#include <limits>
#include <random>

#include "Eigen/Dense"
#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A random covariance with strong correlations (A A^T plus a little of the
// identity), the entries of very different sizes, as a state's are.
StateMatrix RandomCovariance(std::mt19937* random) {
  std::normal_distribution<double> normal;
  StateMatrix a;
  for (int i = 0; i < kStateSize; ++i) {
    for (int j = 0; j < kStateSize; ++j) a(i, j) = normal(*random);
  }
  StateVector scale;
  scale << 1e-2, 2e-2, 0.3, 0.2, 5e-3, 4e-3, 0.05, 0.04, 1e-4, 2e-4, 3.0, 2.0;
  const StateMatrix spd = a * a.transpose() + 0.1 * StateMatrix::Identity();
  return scale.asDiagonal() * spd * scale.asDiagonal();
}

// The std of each column must be sqrt(diag(J Sigma J^T)), with J the
// derivative of the row's values with respect to the state, taken here by
// central differences of those values: p3 is nonlinear in theta1 and l1,
// d_dot is eq. 18 (a sign of r_a, a missed term, or a row of J on the
// wrong column fails here).
TEST(MakeStateRow, StdIsTheFirstOrderPropagationOfTheCovariance) {
  std::mt19937 random(20240611);
  std::normal_distribution<double> normal;
  const double arm_radius = 0.1;
  for (int trial = 0; trial < 5; ++trial) {
    StateVector x;
    for (int i = 0; i < kStateSize; ++i) x(i) = normal(random);
    x(StateIndex::kL) = 0.3 + 0.05 * normal(random);
    x(StateIndex::kL + 1) = 0.4 + 0.05 * normal(random);
    const StateMatrix covariance = RandomCovariance(&random);
    const StateRow row = MakeStateRow(1.5, x, covariance, arm_radius);
    EXPECT_EQ(row.t, 1.5);

    Eigen::Matrix<double, kNumStateColumns, kStateSize> jacobian;
    for (int e = 0; e < kStateSize; ++e) {
      const double h = 1e-5 * std::max(1.0, std::abs(x(e)));
      StateVector plus = x, minus = x;
      plus(e) += h;
      minus(e) -= h;
      const StateRow up = MakeStateRow(0.0, plus, covariance, arm_radius);
      const StateRow down = MakeStateRow(0.0, minus, covariance, arm_radius);
      for (int c = 0; c < kNumStateColumns; ++c) {
        jacobian(c, e) = (up.value[c] - down.value[c]) / (2.0 * h);
      }
    }
    const Eigen::Matrix<double, kNumStateColumns, kNumStateColumns> propagated =
        jacobian * covariance * jacobian.transpose();
    for (int c = 0; c < kNumStateColumns; ++c) {
      const double expected = std::sqrt(propagated(c, c));
      EXPECT_NEAR(row.std[c], expected, 1e-6 * expected)
          << "trial " << trial << " column " << StateColumnName(c);
    }
  }
}

// The values themselves: the state's entries, eq. 18's slip rate and
// eq. 7's joint.
TEST(MakeStateRow, ValuesAreTheStateEq18AndEq7) {
  StateVector x;
  x << 2.3, 0.8, 0.4, -0.3, 0.35, 0.45, 0.01, -0.02, 1e-3, -2e-3, 2.0, 1.5;
  const double r = 0.1;
  const StateRow row = MakeStateRow(0.0, x, StateMatrix::Identity(), r);
  EXPECT_EQ(row.value[StateColumn::kTheta1], x(StateIndex::kTheta));
  EXPECT_EQ(row.value[StateColumn::kTheta2], x(StateIndex::kTheta + 1));
  EXPECT_EQ(row.value[StateColumn::kL1], x(StateIndex::kL));
  EXPECT_EQ(row.value[StateColumn::kL2], x(StateIndex::kL + 1));
  EXPECT_EQ(row.value[StateColumn::kTheta1Dot], x(StateIndex::kThetaDot));
  EXPECT_EQ(row.value[StateColumn::kTheta2Dot], x(StateIndex::kThetaDot + 1));
  EXPECT_EQ(row.value[StateColumn::kL1Dot], x(StateIndex::kLDot));
  EXPECT_EQ(row.value[StateColumn::kL2Dot], x(StateIndex::kLDot + 1));
  EXPECT_EQ(row.value[StateColumn::kD1], x(StateIndex::kSlip));
  EXPECT_EQ(row.value[StateColumn::kD2], x(StateIndex::kSlip + 1));
  EXPECT_NEAR(row.value[StateColumn::kD1Dot], 0.01 + r * 0.4, 1e-15);
  EXPECT_NEAR(row.value[StateColumn::kD2Dot], -0.02 - r * -0.3, 1e-15);
  EXPECT_NEAR(row.value[StateColumn::kP3x], r * std::cos(2.3) - 0.35 * std::sin(2.3), 1e-15);
  EXPECT_NEAR(row.value[StateColumn::kP3y], r * std::sin(2.3) + 0.35 * std::cos(2.3), 1e-15);
}

class SampleFlagsTest : public ::testing::Test {
 protected:
  SampleFlagsTest() {
    model_.arm_radius = 0.1;
    model_.link_lengths = Eigen::Vector2d(0.8, 0.6);
    model_.min_abs_sin = 0.01;
    sample_.reading = {2.3, 0.8};
    sample_.x(StateIndex::kTheta) = 2.3;
    sample_.x(StateIndex::kTheta + 1) = 0.8;
    sample_.x.segment<2>(StateIndex::kL) = Eigen::Vector2d(0.4, 0.3);
  }
  std::uint32_t Flags() const { return SampleFlags(sample_, model_); }

  Model model_;
  ChainSample sample_;
};

TEST_F(SampleFlagsTest, NoneForAPlainSample) { EXPECT_EQ(Flags(), 0u); }

TEST_F(SampleFlagsTest, MissingReadings) {
  sample_.reading[0] = kNaN;
  EXPECT_EQ(Flags(), StateFlag::kTheta1Missing);
  sample_.reading = {2.3, kNaN};
  EXPECT_EQ(Flags(), StateFlag::kTheta2Missing);
}

// |sin(theta2 - theta1)| < min_abs_sin, on either side of parallel links;
// at min_abs_sin exactly it is not.
TEST_F(SampleFlagsTest, Singular) {
  for (const double sign : {1.0, -1.0}) {
    sample_.x(StateIndex::kTheta + 1) = 2.3 + std::asin(sign * 0.0099);
    EXPECT_EQ(Flags(), StateFlag::kSingular) << sign;
    sample_.x(StateIndex::kTheta + 1) = 2.3 + std::asin(sign * 0.0101);
    EXPECT_EQ(Flags(), 0u) << sign;
  }
}

// l_i <= 0 or l_i >= a_i, either contact, at or past the end.
TEST_F(SampleFlagsTest, LinkEnd) {
  for (int i = 0; i < 2; ++i) {
    const double a = model_.link_lengths(i), l = sample_.x(StateIndex::kL + i);
    for (const double end : {0.0, -0.01, a, a + 0.01}) {
      sample_.x(StateIndex::kL + i) = end;
      EXPECT_EQ(Flags(), StateFlag::kLinkEnd) << "l" << i + 1 << " = " << end;
    }
    for (const double inside : {1e-9, a - 1e-9}) {
      sample_.x(StateIndex::kL + i) = inside;
      EXPECT_EQ(Flags(), 0u) << "l" << i + 1 << " = " << inside;
    }
    sample_.x(StateIndex::kL + i) = l;
  }
}

TEST_F(SampleFlagsTest, StuckSensorAndOutliers) {
  sample_.stuck = true;
  EXPECT_EQ(Flags(), StateFlag::kSensorStuck);
  sample_.stuck = false;
  sample_.outlier = {true, false};
  EXPECT_EQ(Flags(), StateFlag::kOutlierTheta1);
  sample_.outlier = {false, true};
  EXPECT_EQ(Flags(), StateFlag::kOutlierTheta2);
}

// The flags of an estimate with a pending step are those of the estimate,
// not of the linearization point (sample.x): the configuration flags
// follow x, the reading flags the sample.
TEST_F(SampleFlagsTest, OfAnEstimateFollowTheEstimate) {
  StateVector estimate = sample_.x;
  estimate(StateIndex::kL) = model_.link_lengths(0);
  sample_.reading[1] = kNaN;
  EXPECT_EQ(SampleFlags(sample_, estimate, model_),
            StateFlag::kLinkEnd | StateFlag::kTheta2Missing);
  EXPECT_EQ(Flags(), StateFlag::kTheta2Missing);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
