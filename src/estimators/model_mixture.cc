#include "estimators/model_mixture.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "Eigen/Cholesky"

namespace cradle {
namespace internal {

void ModelMixture::SetAngle(int j, double weight, double probability, bool negated,
                            std::vector<AngleMoments> difference) {
  mixes[j] = std::max(weight, probability) >= kMinMixtureWeight;
  if (!mixes[j]) {
    // Not kept: the estimate is the chosen model's.
    change[j] = {};
    return;
  }
  const double w = weight, p = probability;
  const double spread = (1.0 - p) * w * w + p * (1.0 - w) * (1.0 - w);
  for (AngleMoments& row : difference) {
    // 0 - (a - b) is b - a to the bit (0 too, which -(a - b) is not).
    const Eigen::Vector2d mean =
        negated ? (Eigen::Vector2d::Zero() - row.mean).eval() : row.mean;
    const Eigen::Matrix2d covariance =
        negated ? (Eigen::Matrix2d::Zero() - row.covariance).eval() : row.covariance;
    row.mean = w * mean;
    row.covariance = p * covariance + spread * mean * mean.transpose();
  }
  change[j] = std::move(difference);
}

void ModelMixture::Apply(std::size_t row, StateVector* x, StateMatrix* covariance) const {
  if (!active()) return;
  // The angles' entries: theta_1, theta_2, theta_dot_1, theta_dot_2.
  static_assert(StateIndex::kTheta == 0 && StateIndex::kThetaDot == 2, "a = x.head<4>()");
  Eigen::Vector4d mean_shift = Eigen::Vector4d::Zero();
  Eigen::Matrix4d added = Eigen::Matrix4d::Zero();
  for (int j = 0; j < 2; ++j) {
    if (!mixes[j] || row >= change[j].size()) continue;
    const AngleMoments& angle = change[j][row];
    const int index[2] = {StateIndex::kTheta + j, StateIndex::kThetaDot + j};
    for (int r = 0; r < 2; ++r) {
      mean_shift(index[r]) = angle.mean(r);
      for (int c = 0; c < 2; ++c) added(index[r], index[c]) = angle.covariance(r, c);
    }
  }
  const Eigen::LDLT<Eigen::Matrix4d> angles(covariance->topLeftCorner<4, 4>());
  if (angles.info() != Eigen::Success || !angles.isPositive() ||
      angles.vectorD().minCoeff() <= 0.0) {
    return;
  }
  // G^T = Sigma_aa^-1 Sigma_(a,x).
  const Eigen::Matrix<double, 4, kStateSize> gain_transpose =
      angles.solve(covariance->topRows<4>());
  const Eigen::Matrix<double, kStateSize, 4> gain = gain_transpose.transpose();
  *x += gain * mean_shift;
  StateMatrix changed = *covariance + gain * added * gain_transpose;
  *covariance = 0.5 * (changed + changed.transpose());
}

double StackingWeight(std::vector<double> log_density_a, std::vector<double> log_density_b) {
  // sum_i log((1 - w) a_i + w b_i) is concave in w: its derivative
  // sum_i (b_i - a_i) / ((1 - w) a_i + w b_i) falls with w, so bisect on
  // its sign. Densities relative to the larger of each pair, so no
  // reading's underflows.
  const std::size_t n = std::min(log_density_a.size(), log_density_b.size());
  if (n == 0) return 0.0;
  std::vector<double>& a = log_density_a;
  std::vector<double>& b = log_density_b;
  for (std::size_t i = 0; i < n; ++i) {
    const double top = std::max(a[i], b[i]);
    a[i] = std::exp(std::max(a[i] - top, -700.0));
    b[i] = std::exp(std::max(b[i] - top, -700.0));
  }
  const auto slope = [&](double w) {
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) sum += (b[i] - a[i]) / ((1.0 - w) * a[i] + w * b[i]);
    return sum;
  };
  if (slope(0.0) <= 0.0) return 0.0;
  if (slope(1.0) >= 0.0) return 1.0;
  double low = 0.0, high = 1.0;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double middle = 0.5 * (low + high);
    (slope(middle) > 0.0 ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

}  // namespace internal
}  // namespace cradle
