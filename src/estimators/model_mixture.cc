#include "estimators/model_mixture.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Cholesky"

namespace cradle {
namespace internal {

void ModelMixture::SetAngle(int j, double weight, double probability,
                            const std::vector<Eigen::Vector2d>& chosen_mean,
                            const std::vector<Eigen::Matrix2d>& chosen_covariance,
                            const std::vector<Eigen::Vector2d>& other_mean,
                            const std::vector<Eigen::Matrix2d>& other_covariance) {
  mean_change[j].clear();
  covariance_change[j].clear();
  mixes[j] = std::max(weight, probability) >= kMinMixtureWeight;
  if (!mixes[j]) return;
  const double w = weight, p = probability;
  const double spread = (1.0 - p) * w * w + p * (1.0 - w) * (1.0 - w);
  const std::size_t n = chosen_mean.size();
  mean_change[j].resize(n);
  covariance_change[j].resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d difference = other_mean[k] - chosen_mean[k];
    mean_change[j][k] = w * difference;
    covariance_change[j][k] = p * (other_covariance[k] - chosen_covariance[k]) +
                              spread * difference * difference.transpose();
  }
}

void ModelMixture::Apply(std::size_t row, StateVector* x, StateMatrix* covariance) const {
  if (!active()) return;
  // The angles' entries: theta_1, theta_2, theta_dot_1, theta_dot_2.
  static_assert(StateIndex::kTheta == 0 && StateIndex::kThetaDot == 2, "a = x.head<4>()");
  Eigen::Vector4d mean_shift = Eigen::Vector4d::Zero();
  Eigen::Matrix4d added = Eigen::Matrix4d::Zero();
  for (int j = 0; j < 2; ++j) {
    if (!mixes[j] || row >= mean_change[j].size()) continue;
    const int index[2] = {StateIndex::kTheta + j, StateIndex::kThetaDot + j};
    for (int r = 0; r < 2; ++r) {
      mean_shift(index[r]) = mean_change[j][row](r);
      for (int c = 0; c < 2; ++c) added(index[r], index[c]) = covariance_change[j][row](r, c);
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

double StackingWeight(const std::vector<double>& log_density_a,
                      const std::vector<double>& log_density_b) {
  // sum_i log((1 - w) a_i + w b_i) is concave in w: its derivative
  // sum_i (b_i - a_i) / ((1 - w) a_i + w b_i) falls with w, so bisect on
  // its sign. Densities relative to the larger of each pair, so no
  // reading's underflows.
  const std::size_t n = std::min(log_density_a.size(), log_density_b.size());
  if (n == 0) return 0.0;
  std::vector<double> a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double top = std::max(log_density_a[i], log_density_b[i]);
    a[i] = std::exp(std::max(log_density_a[i] - top, -700.0));
    b[i] = std::exp(std::max(log_density_b[i] - top, -700.0));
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
