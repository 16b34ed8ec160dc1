#include "estimators/model_mixture.h"

#include <cmath>
#include <random>
#include <vector>

#include "Eigen/Cholesky"
#include "cradle/state.h"
#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

Eigen::Matrix2d RandomCovariance(std::mt19937* engine) {
  std::normal_distribution<double> normal;
  Eigen::Matrix2d a;
  a << normal(*engine), normal(*engine), normal(*engine), normal(*engine);
  return a * a.transpose() + 0.1 * Eigen::Matrix2d::Identity();
}

// The full state's Gaussian when the angles a = (theta_1, theta_2,
// theta_dot_1, theta_dot_2) have mean m and a covariance made of the two
// angles' (theta, theta_dot) blocks, and the rest is B a + e.
struct Component {
  StateVector mean;
  StateMatrix covariance;
};
Component StateOf(const std::array<Eigen::Vector2d, 2>& angle_mean,
                  const std::array<Eigen::Matrix2d, 2>& angle_covariance,
                  const Eigen::Matrix<double, kStateSize - 4, 4>& b,
                  const Eigen::Matrix<double, kStateSize - 4, kStateSize - 4>& e) {
  Eigen::Vector4d m;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  for (int j = 0; j < 2; ++j) {
    const int index[2] = {StateIndex::kTheta + j, StateIndex::kThetaDot + j};
    for (int r = 0; r < 2; ++r) {
      m(index[r]) = angle_mean[j](r);
      for (int c = 0; c < 2; ++c) p(index[r], index[c]) = angle_covariance[j](r, c);
    }
  }
  Component out;
  out.mean << m, b * m;
  out.covariance.topLeftCorner<4, 4>() = p;
  out.covariance.topRightCorner<4, kStateSize - 4>() = p * b.transpose();
  out.covariance.bottomLeftCorner<kStateSize - 4, 4>() = b * p;
  out.covariance.bottomRightCorner<kStateSize - 4, kStateSize - 4>() = b * p * b.transpose() + e;
  return out;
}

// Against the mixture's moments by definition, over its four components
// (each angle's model chosen independently): the reported mean is the mean
// under the mean's weights, its covariance the expected squared error about
// it under the variance's weights; with the two weights equal, the law of
// total variance.
void ExpectMixtureMoments(double weight, double variance_weight, unsigned seed) {
  std::mt19937 engine(seed);
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, kStateSize - 4, 4> b;
  for (int r = 0; r < b.rows(); ++r) {
    for (int c = 0; c < 4; ++c) b(r, c) = normal(engine);
  }
  Eigen::Matrix<double, kStateSize - 4, kStateSize - 4> e_root;
  for (int r = 0; r < e_root.rows(); ++r) {
    for (int c = 0; c < e_root.cols(); ++c) e_root(r, c) = normal(engine);
  }
  const Eigen::Matrix<double, kStateSize - 4, kStateSize - 4> e = e_root * e_root.transpose();
  // Per angle and model (0: chosen, 1: other), row 0 only.
  std::array<std::array<Eigen::Vector2d, 2>, 2> mean;
  std::array<std::array<Eigen::Matrix2d, 2>, 2> covariance;
  for (int j = 0; j < 2; ++j) {
    for (int model = 0; model < 2; ++model) {
      mean[j][model] = Eigen::Vector2d(normal(engine), normal(engine));
      covariance[j][model] = RandomCovariance(&engine);
    }
  }
  // Angle 0 mixes with `weight`; angle 1 with 0.3 (both weights).
  const double mean_weight[2] = {weight, 0.3}, loss_weight[2] = {variance_weight, 0.3};
  ModelMixture mixture;
  for (int j = 0; j < 2; ++j) {
    mixture.SetAngle(j, mean_weight[j], loss_weight[j], false,
                     {{mean[j][1] - mean[j][0], covariance[j][1] - covariance[j][0]}});
  }
  const Component chosen = StateOf({mean[0][0], mean[1][0]}, {covariance[0][0], covariance[1][0]},
                                   b, e);
  StateVector x = chosen.mean;
  StateMatrix p = chosen.covariance;
  mixture.Apply(0, &x, &p);

  StateVector expected_mean = StateVector::Zero();
  std::vector<std::pair<double, Component>> by_loss;
  for (int m0 = 0; m0 < 2; ++m0) {
    for (int m1 = 0; m1 < 2; ++m1) {
      const Component c = StateOf({mean[0][m0], mean[1][m1]},
                                  {covariance[0][m0], covariance[1][m1]}, b, e);
      const double mean_share = (m0 ? mean_weight[0] : 1.0 - mean_weight[0]) *
                                (m1 ? mean_weight[1] : 1.0 - mean_weight[1]);
      expected_mean += mean_share * c.mean;
      by_loss.emplace_back((m0 ? loss_weight[0] : 1.0 - loss_weight[0]) *
                               (m1 ? loss_weight[1] : 1.0 - loss_weight[1]),
                           c);
    }
  }
  StateMatrix expected_covariance = StateMatrix::Zero();
  for (const auto& [share, c] : by_loss) {
    const StateVector error = c.mean - expected_mean;
    expected_covariance += share * (c.covariance + error * error.transpose());
  }
  const double scale = expected_covariance.cwiseAbs().maxCoeff();
  EXPECT_LT((x - expected_mean).cwiseAbs().maxCoeff(), 1e-10 * scale);
  EXPECT_LT((p - expected_covariance).cwiseAbs().maxCoeff(), 1e-10 * scale);
}

TEST(ModelMixture, IsTheLawOfTotalVariance) {
  for (unsigned seed = 1; seed <= 5; ++seed) ExpectMixtureMoments(0.4, 0.4, seed);
}

TEST(ModelMixture, IsTheExpectedSquaredErrorAboutTheMeanOfOtherWeights) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    ExpectMixtureMoments(1.0, 0.2, seed);
    ExpectMixtureMoments(0.7, 0.05, seed);
  }
}

TEST(ModelMixture, NegligibleWeightsLeaveTheEstimate) {
  ModelMixture mixture;
  mixture.SetAngle(0, 0.5 * kMinMixtureWeight, 0.5 * kMinMixtureWeight, false,
                   {{Eigen::Vector2d(2.0, 2.0), 3.0 * Eigen::Matrix2d::Identity()}});
  EXPECT_FALSE(mixture.active());
  StateVector x = StateVector::Constant(0.5);
  StateMatrix covariance = StateMatrix::Identity();
  mixture.Apply(0, &x, &covariance);
  EXPECT_EQ(x, StateVector::Constant(0.5));
  EXPECT_EQ(covariance, StateMatrix::Identity());
}

// Given the chosen model's minus the other's (negated), the changes are
// those of the other minus the chosen, to the bit: a zero difference stays
// +0 (as b - a is for b == a), not -0.
TEST(ModelMixture, NegatedDifferencesAreTheOtherMinusTheChosen) {
  const Eigen::Vector2d d(0.25, 0.0);
  Eigen::Matrix2d e;
  e << 0.5, 0.0, -0.125, 2.0;
  ModelMixture given, negated;
  given.SetAngle(0, 0.3, 0.2, false, {{-d + Eigen::Vector2d::Zero(), Eigen::Matrix2d::Zero() - e}});
  negated.SetAngle(0, 0.3, 0.2, true, {{d, e}});
  ASSERT_TRUE(negated.mixes[0]);
  EXPECT_EQ(negated.change[0][0].mean, given.change[0][0].mean);
  EXPECT_EQ(negated.change[0][0].covariance, given.change[0][0].covariance);
  EXPECT_FALSE(std::signbit(negated.change[0][0].mean(1)));
  EXPECT_FALSE(std::signbit(negated.change[0][0].covariance(0, 1)));
}

// The stacking weight against a fine grid's maximum of the objective.
TEST(StackingWeight, MaximizesTheStackedLogScore) {
  std::mt19937 engine(4);
  std::normal_distribution<double> normal;
  for (const double shift : {-0.3, 0.0, 0.2}) {
    std::vector<double> a, b;
    for (int i = 0; i < 200; ++i) {
      a.push_back(normal(engine));
      b.push_back(normal(engine) + shift);
    }
    double best_w = 0.0, best = -1e300;
    for (int k = 0; k <= 20000; ++k) {
      const double w = k / 20000.0;
      double sum = 0.0;
      for (std::size_t i = 0; i < a.size(); ++i) {
        sum += std::log((1.0 - w) * std::exp(a[i]) + w * std::exp(b[i]));
      }
      if (sum > best) {
        best = sum;
        best_w = w;
      }
    }
    EXPECT_NEAR(StackingWeight(a, b), best_w, 1e-4) << shift;
  }
  // One model better at every reading takes all the weight.
  EXPECT_EQ(StackingWeight({0.0, -1.0, -2.0}, {-1.0, -2.0, -3.0}), 0.0);
  EXPECT_EQ(StackingWeight({-1.0, -2.0, -3.0}, {0.0, -1.0, -2.0}), 1.0);
  EXPECT_EQ(StackingWeight({}, {}), 0.0);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
