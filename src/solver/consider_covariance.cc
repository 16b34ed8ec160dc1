#include "solver/consider_covariance.h"

#include <algorithm>
#include <cmath>
#include <complex>

#include "ceres/jet.h"
#include "cradle/kinematics.h"
#include "solver/estimate_row.h"

namespace cradle {
namespace internal {
namespace {

using Jet = ceres::Jet<double, kCalibrationParameterCount>;
enum Parameter {
  kArmRadius = 0,  // both arms' radius (the paper's one r_a)
  kOffsetX = 1,
  kOffsetY = 2,
  kBias1 = 3,
  kBias2 = 4,
  kRadius1 = kArmOwnRadius1,  // arm 1's radius alone (Model::arm_own_radius_std)
  kRadius2 = 6,
};

// The lengths and their rates that the readings behind x imply when the
// geometry and the skins' zero are off by p (the jets' parameters):
//   theta = theta^ - b, r_a = r_a^ + dr_a, r_rl = r_rl^ + (dx, dy),
// with r_rl^ and its rate those x^ satisfies (eqs. 11 and 17 at x^), so
// that p = 0 gives x^'s own l and l_dot. With `own_radii` each arm's radius
// is also off by its own dr_i: arm i's terms r_a (eqs. 11, 17) gain dr_i.
bool ImpliedLengthsAndRates(const StateVector& x, double arm_radius, double min_abs_sin,
                            bool own_radii, Vector2<Jet>* l, Vector2<Jet>* l_dot) {
  const double theta1_hat = x(StateIndex::kTheta), theta2_hat = x(StateIndex::kTheta + 1);
  if (!(std::abs(ConstraintDeterminant(theta1_hat, theta2_hat)) >= min_abs_sin)) return false;
  const Eigen::Vector2d l_hat = x.segment<2>(StateIndex::kL);
  const Eigen::Vector2d theta_dot = x.segment<2>(StateIndex::kThetaDot);
  const Eigen::Vector2d l_dot_hat = x.segment<2>(StateIndex::kLDot);
  // Eq. 11 is A l + b(r_rl) = 0 with b linear in r_rl: r_rl^ = -(A l^ + b(0)).
  const Eigen::Vector2d arm_offset_hat = -PositionConstraint(
      theta1_hat, theta2_hat, l_hat(0), l_hat(1), arm_radius, Eigen::Vector2d::Zero().eval());
  // Eq. 17 likewise for the arms' rate.
  const Eigen::Vector2d arm_offset_dot_hat =
      -VelocityConstraint(theta1_hat, theta2_hat, l_hat(0), l_hat(1), theta_dot(0),
                          theta_dot(1), l_dot_hat(0), l_dot_hat(1), arm_radius,
                          Eigen::Vector2d::Zero().eval());

  const Jet r_a(arm_radius, kArmRadius);
  const Jet theta1 = theta1_hat - Jet(0.0, kBias1);
  const Jet theta2 = theta2_hat - Jet(0.0, kBias2);
  const Vector2<Jet> arm_offset(arm_offset_hat(0) + Jet(0.0, kOffsetX),
                                arm_offset_hat(1) + Jet(0.0, kOffsetY));
  using std::cos;
  using std::sin;
  const Jet s1 = sin(theta1), c1 = cos(theta1), s2 = sin(theta2), c2 = cos(theta2);
  const Jet det = ConstraintDeterminant(theta1, theta2);
  // Eq. 11: A l = -b, A = [s1 s2; -c1 -c2], A^-1 = [-c2 -s2; c1 s1] / det.
  Jet b0 = arm_offset(0) - r_a * (c1 - c2);
  Jet b1 = arm_offset(1) - r_a * (s1 - s2);
  const Jet dr1(0.0, kRadius1), dr2(0.0, kRadius2);
  if (own_radii) {
    // b = r_rl - (r_1 c1 - r_2 c2, r_1 s1 - r_2 s2), r_i = r_a + dr_i.
    b0 += dr2 * c2 - dr1 * c1;
    b1 += dr2 * s2 - dr1 * s1;
  }
  (*l)(0) = (c2 * b0 + s2 * b1) / det;
  (*l)(1) = -(c1 * b0 + s1 * b1) / det;
  // Eq. 17: A l_dot = -(B theta_dot + r_rl'), B as in VelocityConstraint.
  Jet v0 = (r_a * s1 + (*l)(0) * c1) * theta_dot(0) +
           (-r_a * s2 + (*l)(1) * c2) * theta_dot(1) + arm_offset_dot_hat(0);
  Jet v1 = (-r_a * c1 + (*l)(0) * s1) * theta_dot(0) +
           (r_a * c2 + (*l)(1) * s2) * theta_dot(1) + arm_offset_dot_hat(1);
  if (own_radii) {
    v0 += dr1 * s1 * theta_dot(0) - dr2 * s2 * theta_dot(1);
    v1 += dr2 * c2 * theta_dot(1) - dr1 * c1 * theta_dot(0);
  }
  (*l_dot)(0) = (c2 * v0 + s2 * v1) / det;
  (*l_dot)(1) = -(c1 * v0 + s1 * v1) / det;
  return true;
}

}  // namespace

ConsiderCovariance::ConsiderCovariance(const Model& model)
    : has_tolerance_(model.has_calibration_tolerance()),
      has_own_radii_(model.arm_own_radius_std.maxCoeff() > 0.0),
      taxel_pitch_(model.taxel_pitch),
      arm_radius_(model.arm_radius),
      min_abs_sin_(model.min_abs_sin) {
  const double bias1 = model.skin_theta_bias_std(0), bias2 = model.skin_theta_bias_std(1);
  variance_ << model.arm_radius_std * model.arm_radius_std,
      model.arm_offset_std(0) * model.arm_offset_std(0),
      model.arm_offset_std(1) * model.arm_offset_std(1), bias1 * bias1, bias2 * bias2,
      model.arm_own_radius_std(0) * model.arm_own_radius_std(0),
      model.arm_own_radius_std(1) * model.arm_own_radius_std(1);
  origin_l_sensitivity_.setZero();
  enabled_ = has_tolerance_ || taxel_pitch_ > 0.0;
  // The sawtooth's harmonics with their dither damping, at gain 1: they
  // fall off as 1 / k^2 (and faster with dither), and kHarmonics of them
  // leave under 2 % of p^2 / 12 at rest without dither.
  for (int j = 0; j < 2; ++j) {
    const double theta_std = model.skin_theta_std(j);
    dither_std_(j) = std::sqrt(
        std::max(0.0, theta_std * theta_std - model.taxel_pitch * model.taxel_pitch / 12.0));
    harmonic_weight_[j].fill(0.0);
    if (!(taxel_pitch_ > 0.0)) continue;
    constexpr double kPi = 3.14159265358979323846;
    const double p = taxel_pitch_;
    const double dither = dither_std_(j) / p;
    for (int k = 1; k <= kHarmonics; ++k) {
      harmonic_weight_[j][k - 1] = p * p / (2.0 * kPi * kPi * k * k) *
                                   std::exp(-4.0 * kPi * kPi * k * k * dither * dither);
    }
  }
}

void ConsiderCovariance::SetSmoothing(const MotionPrior& prior,
                                      const Eigen::Vector2d& reading_interval_s) {
  has_smoothing_ = taxel_pitch_ > 0.0;
  for (int j = 0; j < 2; ++j) {
    const int m = prior.model[j] == MotionModel::kConstantAcceleration ? 3 : 2;
    const double noise_density =
        prior.reading_std(j) * prior.reading_std(j) * reading_interval_s(j);
    prior_order_(j) = m;
    cutoff_(j) = std::pow(prior.psd(j) / noise_density, 1.0 / (2.0 * m));
    has_smoothing_ = has_smoothing_ && std::isfinite(cutoff_(j)) && cutoff_(j) > 0.0;
  }
  for (int j = 0; j < 2; ++j) rest_variance_(j) = QuantizationVariance(j, 0.0);
}

namespace {

// |H(jw)|^2 of the steady-state Kalman filter (causal) of an m-fold
// integrator in white noise, w in units of its cutoff: H = 1 - s^m / B(s),
// B the Butterworth polynomial of order m (the filter's poles).
double CausalGainSquared(int m, double w) {
  const std::complex<double> s(0.0, w);
  const std::complex<double> b = m == 2 ? s * s + std::sqrt(2.0) * s + 1.0
                                        : s * s * s + 2.0 * s * s + 2.0 * s + 1.0;
  return std::norm((b - std::pow(s, m)) / b);
}

}  // namespace

double ConsiderCovariance::QuantizationVariance(int sensor, double theta_dot, bool causal) const {
  if (!has_smoothing_ || !std::isfinite(theta_dot)) return 0.0;
  constexpr double kPi = 3.14159265358979323846;
  double variance = 0.0;
  for (int k = 1; k <= kHarmonics; ++k) {
    const double w = 2.0 * kPi * k * std::abs(theta_dot) / taxel_pitch_;
    const double ratio = w / cutoff_(sensor);
    const double smoother_gain = 1.0 / (1.0 + std::pow(ratio, 2 * prior_order_(sensor)));
    const double gain_squared = causal ? CausalGainSquared(prior_order_(sensor), ratio)
                                       : smoother_gain * smoother_gain;
    variance += harmonic_weight_[sensor][k - 1] * gain_squared;
  }
  return variance;
}

void ConsiderCovariance::AddQuantization(
    const StateVector& x, const CalibrationSensitivity& raw, bool causal, StateMatrix* covariance,
    Eigen::Matrix<double, kNumStateColumns, 1>* row_variance) const {
  const Eigen::Vector2d variance(QuantizationVariance(0, x(StateIndex::kThetaDot), causal),
                                 QuantizationVariance(1, x(StateIndex::kThetaDot + 1), causal));
  // The row's own error, like a skin bias (columns b1, b2).
  Eigen::Matrix<double, kStateSize, 2> s = raw.middleCols<2>(kBias1);
  // Eq. 12 at the row: d1 = l1 + r_a theta1, d2 = l2 - r_a theta2 (plus the
  // origin's, below).
  s.row(StateIndex::kSlip) = s.row(StateIndex::kL) + arm_radius_ * s.row(StateIndex::kTheta);
  s.row(StateIndex::kSlip + 1) =
      s.row(StateIndex::kL + 1) - arm_radius_ * s.row(StateIndex::kTheta + 1);
  // The origin's own error, independent: d = ... - (l(0) -/+ r_a theta(0)).
  Eigen::Matrix2d origin = Eigen::Matrix2d::Zero();
  Eigen::Vector2d origin_variance = Eigen::Vector2d::Zero();
  if (has_origin_) {
    origin.row(0) = origin_l_sensitivity_.row(0).segment<2>(kBias1);
    origin.row(1) = origin_l_sensitivity_.row(1).segment<2>(kBias1);
    origin(0, 0) -= arm_radius_;  // r_a * (-1), theta1's entry
    origin(1, 1) += arm_radius_;
    origin_variance = rest_variance_;
  }
  if (covariance != nullptr) {
    *covariance += s * variance.asDiagonal() * s.transpose();
    covariance->block<2, 2>(StateIndex::kSlip, StateIndex::kSlip) +=
        origin * origin_variance.asDiagonal() * origin.transpose();
  }
  if (row_variance != nullptr) {
    const Eigen::Matrix<double, kNumStateColumns, 2> s_row = StateRowJacobianAt(x, arm_radius_) * s;
    *row_variance += s_row.cwiseAbs2() * variance;
    for (int i = 0; i < 2; ++i) {
      (*row_variance)(StateColumn::kD1 + i) += origin.row(i).cwiseAbs2().dot(origin_variance);
    }
  }
}

void ConsiderCovariance::SetOrigin(const StateVector& x0) {
  Vector2<Jet> l, l_dot;
  origin_ = x0;
  has_origin_ = ImpliedLengthsAndRates(x0, arm_radius_, min_abs_sin_, has_own_radii_, &l, &l_dot);
  if (!has_origin_) return;
  origin_l_sensitivity_.row(0) = l(0).v.transpose();
  origin_l_sensitivity_.row(1) = l(1).v.transpose();
}

void ConsiderCovariance::SetOrigin(const StateRow& row) { SetOrigin(StateOfRow(row)); }

void ConsiderCovariance::AddToRows(std::size_t origin_row, std::vector<StateRow>* rows) {
  if (!enabled_ || origin_row >= rows->size()) return;
  SetOrigin((*rows)[origin_row]);
  for (StateRow& row : *rows) AddToRow(&row);
}

bool ConsiderCovariance::RawSensitivity(const StateVector& x,
                                        CalibrationSensitivity* raw) const {
  Vector2<Jet> l, l_dot;
  if (!ImpliedLengthsAndRates(x, arm_radius_, min_abs_sin_, has_own_radii_, &l, &l_dot)) {
    return false;
  }
  CalibrationSensitivity& s = *raw;
  s.setZero();
  s(StateIndex::kTheta, kBias1) = -1.0;
  s(StateIndex::kTheta + 1, kBias2) = -1.0;
  for (int i = 0; i < 2; ++i) {
    s.row(StateIndex::kL + i) = l(i).v.transpose();
    s.row(StateIndex::kLDot + i) = l_dot(i).v.transpose();
  }
  return true;
}

void ConsiderCovariance::SlipRowsFromOrigin(const StateVector& x,
                                            CalibrationSensitivity* s) const {
  if (!has_origin_) return;
  // Eq. 12: d1 = dl1 + r_a dtheta1, d2 = dl2 - r_a dtheta2; the bias
  // cancels in dtheta, r_a's tolerance does not.
  for (int i = 0; i < 2; ++i) {
    const double sign = i == 0 ? 1.0 : -1.0;
    s->row(StateIndex::kSlip + i) = s->row(StateIndex::kL + i) - origin_l_sensitivity_.row(i);
    const double dtheta = x(StateIndex::kTheta + i) - origin_(StateIndex::kTheta + i);
    (*s)(StateIndex::kSlip + i, kArmRadius) += sign * dtheta;
    if (has_own_radii_) (*s)(StateIndex::kSlip + i, kRadius1 + i) += sign * dtheta;
  }
}

bool ConsiderCovariance::Sensitivity(const StateVector& x,
                                     CalibrationSensitivity* sensitivity) const {
  if (!RawSensitivity(x, sensitivity)) return false;
  SlipRowsFromOrigin(x, sensitivity);
  return true;
}

bool ConsiderCovariance::Add(const StateVector& x, bool causal, StateMatrix* covariance,
                             StateRow* row) const {
  if (!has_tolerance_ && !has_smoothing_) return true;
  // One evaluation of eqs. 11 and 17 for both terms.
  CalibrationSensitivity raw;
  if (!RawSensitivity(x, &raw)) return false;
  CalibrationSensitivity s;
  if (has_tolerance_) {
    s = raw;
    SlipRowsFromOrigin(x, &s);
    if (covariance != nullptr) *covariance += s * variance_.asDiagonal() * s.transpose();
  }
  if (has_smoothing_ && covariance != nullptr) AddQuantization(x, raw, causal, covariance, nullptr);
  if (row == nullptr) return true;
  Eigen::Matrix<double, kNumStateColumns, 1> added = Eigen::Matrix<double, kNumStateColumns, 1>::Zero();
  if (has_tolerance_) {
    Eigen::Matrix<double, kNumStateColumns, kCalibrationParameterCount> s_row =
        StateRowJacobianAt(x, arm_radius_) * s;
    // The derived columns' own r_a: eq. 18's r_a theta_dot, eq. 7's r_a (c1, s1).
    const double theta1 = x(StateIndex::kTheta);
    s_row(StateColumn::kD1Dot, kArmRadius) += x(StateIndex::kThetaDot);
    s_row(StateColumn::kD2Dot, kArmRadius) -= x(StateIndex::kThetaDot + 1);
    s_row(StateColumn::kP3x, kArmRadius) += std::cos(theta1);
    s_row(StateColumn::kP3y, kArmRadius) += std::sin(theta1);
    if (has_own_radii_) {
      s_row(StateColumn::kD1Dot, kRadius1) += x(StateIndex::kThetaDot);
      s_row(StateColumn::kD2Dot, kRadius2) -= x(StateIndex::kThetaDot + 1);
      s_row(StateColumn::kP3x, kRadius1) += std::cos(theta1);
      s_row(StateColumn::kP3y, kRadius1) += std::sin(theta1);
    }
    added += s_row.cwiseAbs2() * variance_;
  }
  if (has_smoothing_) AddQuantization(x, raw, causal, nullptr, &added);
  for (int c = 0; c < kNumStateColumns; ++c) {
    row->std[c] = std::sqrt(row->std[c] * row->std[c] + added(c));
  }
  return true;
}

bool ConsiderCovariance::AddToState(const StateVector& x, StateMatrix* covariance,
                                    bool causal) const {
  return Add(x, causal, covariance, nullptr);
}

bool ConsiderCovariance::AddToRow(StateRow* row, bool causal) const {
  return Add(StateOfRow(*row), causal, nullptr, row);
}

}  // namespace internal
}  // namespace cradle
