// Internal: what an estimate's covariance leaves out and this adds (a
// consider covariance): the model's calibration tolerances (arm_radius_std,
// arm_offset_std, sensor.theta_bias_std) and the part of taxel quantization
// error that smoothing does not average out.
//
// Calibration tolerances.
//
// The estimators take the model's geometry and the skins' zero angle as
// exact. If the true values differ by
//
//   p = (dr_a, dx_rl, dy_rl, b1, b2, dr_1, dr_2)   (skin i reads theta_i + b_i;
//                                                  arm i's radius r_a + dr_a + dr_i)
//
// the same readings belong to another trajectory: angles theta - b and,
// through eqs. 11 and 17, other lengths and rates. Angles alone cannot tell
// the two apart (eq. 11 has no redundancy), so p's effect is a bias shared
// by every sample, which no amount of data averages out. To first order the
// error of an estimate x^ gains -S p, S = dx_true/dp at x^, and
//
//   Sigma_total = Sigma + S Sigma_p S^T,
//   Sigma_p = diag(s_ra^2, s_x^2, s_y^2, s_b^2 + s_b1^2, s_b^2 + s_b2^2, s_r1^2, s_r2^2)
//
// (a consider covariance: p is carried, not estimated; s_ra and s_b are the
// paper's one radius and both skins' shared tolerance, s_ri and s_bi arm
// i's own, Model::arm_own_radius_std and skin_own_theta_bias_std, which an
// object of N links gives per contact). S per sample, with
// the readings' smoothed angles and rates held:
//
//   theta_true      = theta^ - b                         S = -[0 0 0 I]
//   theta_dot, theta_ddot unchanged                      S = 0
//   l_true          eq. 11 at (theta^ - b, r_a + dr_a, r_rl + dr_rl)
//   l_dot_true      eq. 17 at those, theta_dot^ and the arms' own rate
//   d_true(k)       l(k) - l(0) -/+ ... eq. 12 from the log's first sample:
//                   d1 = dl1 + (r_a + dr_a) dtheta1 (b cancels in dtheta)
//
// and for the state file's derived columns, beyond their state terms,
// d_dot = l_dot -/+ (r_a + dr_a) theta_dot (eq. 18) and
// p3 = (r_a + dr_a)(c1, s1) + l1 (-s1, c1) (eq. 7). The arm offset and its
// rate are those the estimate satisfies (eqs. 11 and 17 solved for them at
// x^), so no log column is needed.
//
// This is the normal equations' sensitivity -H^-1 J^T W dr/dp in the limit
// where eqs. 11 and 17 hold exactly (cradle's soft constraints are 1e-4 m
// stiff) and the motion prior acts on the angles: there the readings fix
// theta^ and the geometry maps it to l. Near the singular configuration the
// estimator leans on the lengths' weak prior instead, and S (which grows as
// 1 / sin(theta2 - theta1)) overstates the effect; at |sin| < min_abs_sin no
// term is added (the row is flagged singular).
//
// Taxel quantization (sensor.taxel_pitch p > 0). A reading is the true
// angle plus noise, rounded to a multiple of p. Its error, given the true
// angle x, has a mean that is a sawtooth in x (period p); with Gaussian noise
// of std s_n before the rounding (a dither) its Fourier series is
//
//   e(x) = sum_k (-1)^k (p / (pi k)) sin(2 pi k x / p) exp(-2 pi^2 k^2 s_n^2 / p^2)
//
// The error about that mean is white and theta_std (>= p / sqrt(12))
// counts it; e(x(t)) is not white: while the angle stays within a taxel it
// is the same at every reading, and the smoother passes it as it passes the
// angle. An angle moving at theta_dot turns harmonic k into the frequency
// w_k = 2 pi k |theta_dot| / p, which the smoother of a white-noise prior of
// order m (m = 2 constant velocity, 3 constant acceleration; PSD q, reading
// variance sigma^2 every dt) passes with the Wiener gain
//
//   H(w) = 1 / (1 + (w / w_c)^(2m)),   w_c = (q / (sigma^2 dt))^(1 / (2m)),
//
// so the estimate keeps a quantization error of variance
//
//   sigma_q^2 = sum_k p^2 / (2 pi^2 k^2) exp(-4 pi^2 k^2 s_n^2 / p^2) H(w_k)^2
//
// (p^2 / 12 at rest without dither). It enters like a skin bias of that
// std at the row. The newest sample's estimate (online) is a filter's, not
// a smoother's: its gain is that of the steady-state Kalman filter, whose
// poles are Butterworth's of order m,
//
//   H(s) = 1 - (s / w_c)^m / B_m(s / w_c),  B_2 = s^2 + sqrt(2) s + 1,
//   B_3 = s^3 + 2 s^2 + 2 s + 1,
//
// which passes more (|H| peaks at 1.22 for m = 2). d (eq. 12) gets the
// one at its origin too, taken as independent (the angle has moved to
// other taxels since; where it has not, this overstates d's std) and as at
// rest: the log's first estimate rests on its first few readings, smoothed
// from one side only. The direct estimate smooths nothing and theta_std
// covers its error already: it gets no quantization term.
// Measured on the accuracy benchmark's 2-degree taxel cell (20 runs): l's
// NEES from 2.31 to 0.65 (batch) and from 1.82 to 0.73 (online), d's from
// 3.28 to 0.89 and from 2.47 to 0.93; the 1-degree cell, whose 0.25-degree
// noise dithers the rounding, barely changes.
#ifndef CRADLE_SRC_CONSIDER_COVARIANCE_H_
#define CRADLE_SRC_CONSIDER_COVARIANCE_H_

#include <array>
#include <cstddef>
#include <vector>

#include "Eigen/Core"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state.h"
#include "cradle/state_file.h"

namespace cradle {
namespace internal {

// dr_a, dx_rl, dy_rl, b1, b2, dr_1, dr_2
inline constexpr int kCalibrationParameterCount = 7;
inline constexpr int kArmOwnRadius1 = 5;  // dr_1's column of a sensitivity
using CalibrationSensitivity = Eigen::Matrix<double, kStateSize, kCalibrationParameterCount>;

class ConsiderCovariance {
 public:
  explicit ConsiderCovariance(const Model& model);

  // Any tolerance > 0, or taxels. When false, nothing below changes anything.
  bool enabled() const { return enabled_; }

  // The prior the estimate was smoothed with and each sensor's mean reading
  // interval dt (s): the quantization term's gain. Until it is set there is
  // no quantization term (as for the direct estimate).
  void SetSmoothing(const MotionPrior& prior, const Eigen::Vector2d& reading_interval_s);

  // sigma_q^2 of `sensor` (0, 1) at angular rate theta_dot (rad/s); 0
  // without taxels or smoothing. `causal`: the estimate of the newest
  // sample (online), with the filter's gain instead of the smoother's.
  double QuantizationVariance(int sensor, double theta_dot, bool causal = false) const;

  // The log's first sample, d's origin (eq. 12). Until it is set, d's
  // entries get no tolerance term.
  void SetOrigin(const StateVector& x0);
  bool has_origin() const { return has_origin_; }

  // The origin from a state-file row's values (the rates do not enter).
  void SetOrigin(const StateRow& row);

  // dx_true/dp at x (d's rows relative to the origin). false at a singular
  // configuration.
  bool Sensitivity(const StateVector& x, CalibrationSensitivity* sensitivity) const;

  // Both terms at the estimate x: covariance += S Sigma_p S^T (plus the
  // quantization term's), and row->std^2 += the diagonal of the same for
  // every state-file column (the derived columns with their own r_a); either
  // may be null. false (nothing added) when singular.
  bool Add(const StateVector& x, bool causal, StateMatrix* covariance, StateRow* row) const;

  // Add for a covariance alone.
  bool AddToState(const StateVector& x, StateMatrix* covariance, bool causal = false) const;

  // Add for a row alone, at the row's own values.
  bool AddToRow(StateRow* row, bool causal = false) const;

  // A whole estimate's rows, d's origin at origin_row (the row where d = 0).
  void AddToRows(std::size_t origin_row, std::vector<StateRow>* rows);

 private:
  static constexpr int kHarmonics = 64;

  // dx_true/dp at x with d's rows left 0: eqs. 11 and 17 evaluated once.
  bool RawSensitivity(const StateVector& x, CalibrationSensitivity* raw) const;
  // d's rows of the sensitivity, relative to the origin (none without it).
  void SlipRowsFromOrigin(const StateVector& x, CalibrationSensitivity* s) const;
  // The quantization term's share of the state covariance and of a row's
  // variances (added to `covariance` / `row_variance` when not null), from
  // the raw sensitivity's bias columns.
  void AddQuantization(const StateVector& x, const CalibrationSensitivity& raw, bool causal,
                       StateMatrix* covariance,
                       Eigen::Matrix<double, kNumStateColumns, 1>* row_variance) const;

  bool enabled_ = false;
  bool has_tolerance_ = false;
  bool has_own_radii_ = false;  // Model::arm_own_radius_std nonzero
  double taxel_pitch_ = 0.0;
  Eigen::Vector2d dither_std_ = Eigen::Vector2d::Zero();  // s_n per skin: its std without
                                                          // the quantization
  bool has_smoothing_ = false;
  Eigen::Vector2i prior_order_ = Eigen::Vector2i::Zero();  // m per sensor
  Eigen::Vector2d cutoff_ = Eigen::Vector2d::Zero();       // w_c per sensor, rad/s
  std::array<std::array<double, kHarmonics>, 2> harmonic_weight_{};  // rad^2 per skin, gain 1
  Eigen::Vector2d rest_variance_ = Eigen::Vector2d::Zero(); // sigma_q^2 at rest
  double arm_radius_ = 0.0;
  double min_abs_sin_ = 0.0;
  Eigen::Matrix<double, kCalibrationParameterCount, 1> variance_;
  bool has_origin_ = false;
  StateVector origin_ = StateVector::Zero();
  Eigen::Matrix<double, 2, kCalibrationParameterCount> origin_l_sensitivity_;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CONSIDER_COVARIANCE_H_
