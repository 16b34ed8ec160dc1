// Chooses the motion prior from the data, per contact angle: its model
// (white-noise acceleration or white-noise jerk), its PSD q and the
// readings' noise std, by maximum marginal likelihood of that sensor's
// readings.
//
// Each sensor's angle is an independent linear-Gaussian process observed
// with noise sigma, so its marginal likelihood is that of a Kalman filter
// (two states for constant velocity, three for constant acceleration). The
// tuner runs one filter per model and candidate ratio lambda = q / sigma^2
// (a log-spaced grid), all at once, so it works causally (online: the best
// so far) as well as over a whole log (offline). A filter's gains depend on
// lambda only, and its innovations' variances scale with sigma^2, so each
// filter runs with unit reading variance and sigma is profiled out of its
// likelihood in closed form (sigma^2 = mean normalized squared innovation);
// or, with the std not estimated, the likelihood is evaluated at the
// model's. An estimate within kKeepStatedStdFactor of the model's std
// keeps the model's. The two models have the same free parameters, so the
// higher maximum likelihood picks the model.
//
// Innovations that a uniform outlier density explains better than the
// filter (spurious taxel readings, 1 % prior share) are not used to update
// and count with that density, so outliers inflate neither q nor sigma.
#ifndef CRADLE_SRC_MOTION_PRIOR_TUNER_H_
#define CRADLE_SRC_MOTION_PRIOR_TUNER_H_

#include <array>
#include <vector>

#include "Eigen/Core"
#include "cradle/estimator_options.h"
#include "cradle/motion_prior.h"

namespace cradle {

// Readings a sensor must have given before its motion PSD is chosen from
// the data: offline (batch, fixed-lag) over the whole log, and online over
// the readings so far; until then initial_motion_psd is used.
inline constexpr int kOfflinePsdMinReadings = 20;
inline constexpr int kOnlinePsdMinReadings = 100;

// The instruction sets the tuner's filter bank has a copy of its loops for
// (the AVX ones on x86-64 Linux and macOS only). Each gives the same bits:
// a filter's arithmetic does not depend on how many filters one
// instruction steps (motion_prior_tuner.cc is compiled without FMA
// contraction, and the copies are left out under -ffast-math).
enum class BankInstructionSet { kBaseline, kAvx2, kAvx512 };
// Whether this build has that copy and this processor can run it.
bool BankInstructionSetSupported(BankInstructionSet set);
// The widest supported one: every tuner's default.
BankInstructionSet WidestBankInstructionSet();

namespace internal {

// One filter per candidate lambda, in units of sigma (unit reading
// variance), N = 2 or 3 states, stored by field: a reading steps every
// candidate of a bank in one loop the compiler vectorizes
// (MotionPriorTuner::Step), the arithmetic of each filter as it would be
// alone.
template <int N>
struct FilterBank {
  static constexpr int kCovariances = N * (N + 1) / 2;  // upper triangle, by rows
  std::size_t size = 0;
  // The candidates' lambda = q / unit_std^2. Readings, means and sigma are
  // in units of unit_std (rad: the sensor's stated std); an estimated
  // sigma^2 stays at or above min_variance.
  std::vector<double> lambda;
  double unit_std = 1.0;
  double min_variance = 0.0;
  std::array<std::vector<double>, N> mean;
  std::array<std::vector<double>, kCovariances> covariance;
  std::vector<double> inliers, outliers;  // counts (exact in doubles)
  std::vector<double> sum_normalized_squares;  // sum of innovation^2 / s
  std::vector<double> sum_log_variance;        // sum of log s: this plus log(variance_product)
  std::vector<double> variance_product;
  std::vector<double> log_argument, log_of_argument;  // a cached log for the outlier test
  // One reading's intermediate values, per filter.
  std::vector<double> innovation, innovation_variance, sigma_squared;
  // The sums above over the readings before the conditioning span's end
  // (MotionPriorTuner::set_conditioning_span): what the conditional
  // likelihood subtracts.
  std::vector<double> first_inliers, first_outliers, first_sum_normalized_squares,
      first_sum_log_variance;
  // `lambda`'s candidates, all at the start.
  void Reset(const std::vector<double>& lambda, double unit_std, double min_variance);
  void KeepFirstSums();
};

}  // namespace internal

class MotionPriorTuner {
 public:
  // `theta_std`: per sensor, the model's reading std (the start, and the
  // value used when `estimate_std` is false); `choice`: the models to
  // consider. `min_std`: the estimated std stays at or above it (taxel
  // quantization).
  MotionPriorTuner(const std::array<double, 2>& theta_std,
                   MotionModelChoice choice = MotionModelChoice::kAuto, bool estimate_std = true,
                   double min_std = 0.0, double outlier_share = 0.01);
  // Both sensors at one std.
  explicit MotionPriorTuner(double theta_std, MotionModelChoice choice = MotionModelChoice::kAuto,
                            bool estimate_std = true, double min_std = 0.0,
                            double outlier_share = 0.01)
      : MotionPriorTuner({theta_std, theta_std}, choice, estimate_std, min_std, outlier_share) {}

  // One reading of `sensor` (0 or 1) at time t (increasing per sensor).
  void Add(int sensor, double t, double reading);

  // The most likely prior per sensor (q refined between grid points);
  // `fallback`'s entries for a sensor with fewer than `min_readings`
  // readings. `at_edge` (optional): whether the best q is an end of its
  // grid, where the likelihood may still rise beyond it.
  MotionPrior Best(const MotionPrior& fallback, int min_readings,
                   std::array<bool, 2>* at_edge = nullptr) const;

  // The most likely q and reading std of `sensor` under `model` alone;
  // false when that model is not considered or the sensor has not started.
  bool BestFor(int sensor, MotionModel model, double* psd, double* reading_std,
               bool* at_edge) const;

  // Best, or with `psd_fixed` `start`'s models and PSDs with the reading std
  // most likely at them (StdAtPsd) for each sensor with `min_readings`.
  MotionPrior Choose(const MotionPrior& start, bool psd_fixed, int min_readings,
                     std::array<bool, 2>* at_edge = nullptr) const;

  // The most likely reading std of `sensor` under `model` with its PSD
  // fixed at `psd` (the stated std where it is within
  // kKeepStatedStdFactor, or when the std is not estimated).
  double StdAtPsd(int sensor, MotionModel model, double psd) const;

  // The highest log-likelihood of `sensor`'s readings under `model` (-inf
  // when that model is not considered), for tests and reports.
  double BestLogLikelihood(int sensor, MotionModel model) const;

  int readings(int sensor) const { return sensors_[sensor].readings; }

  // The models compared on the readings after the first `seconds` of each
  // sensor's readings, given those (a partial Bayes factor): the
  // log-likelihood of z(t > t0 + span) given z(t <= t0 + span), q and the
  // std per model the most likely of that conditional likelihood. Neither
  // model's start then decides the comparison: the whole-log likelihood
  // makes constant acceleration pay for its vague start of theta_ddot
  // (log(start width / posterior width), 7-11 nats at 100 Hz - 1 kHz),
  // which constant velocity never pays. Set before the first Add; 0 (the
  // default): no conditional likelihood is kept.
  void set_conditioning_span(double seconds) { conditioning_span_ = seconds; }
  // The conditional log-likelihood of `sensor`'s readings under `model`
  // (the highest over its q grid, with the bank Best would use: the stated
  // std's near it); -inf when that model is not considered or the readings
  // do not outlast the conditioning span.
  double ConditionalLogLikelihood(int sensor, MotionModel model) const;

  // With a margin m > 0, where the readings cannot rule out the grid's
  // smallest q (its log-likelihood within m of the maximum), Best (and
  // Choose) take per model not the most likely q but the largest q within
  // m of the maximum: the upper end of the likelihood-ratio interval. The
  // model is still the more likely one. What a causal choice needs: on the
  // first second or so of slow motion the readings cannot tell q from 0,
  // the most likely q falls towards the grid's bottom, and the rates' std
  // with it, far below their error. Once the data bound q from below, the
  // choice is the most likely q again.
  void set_psd_upper_margin(double nats) { psd_upper_margin_ = nats; }
  // With averaging on, Best (and Choose, BestFor) take per model not the
  // most likely q but the q whose smoothed-rate variance is the mean of the
  // rate variance over q's posterior (a uniform prior on log q over the
  // grid, the likelihood at each grid point): in the interior of a log the
  // smoother's rate variance grows as q^alpha, alpha = 3/4 (constant
  // velocity) or 1/2 (constant acceleration), so
  //
  //   q_avg = (sum_i w_i q_i^alpha)^(1/alpha),  w_i ~ L(q_i).
  //
  // On a log that pins q down this is the most likely q; on one that does
  // not (short, or slow motion) the rate std then covers the q's the data
  // leave open instead of claiming the most likely one's.
  void set_rate_variance_averaging(bool on) { rate_variance_averaging_ = on; }
  // The copy of the bank's loops to run (tests compare them); false, and
  // no change, when it is not supported.
  bool set_instruction_set(BankInstructionSet set);
  BankInstructionSet instruction_set() const { return instruction_set_; }
  // The 95 % likelihood-ratio interval of one parameter: chi^2_1(0.95) / 2.
  static constexpr double kCausalPsdMarginNats = 1.92;

  // Candidate PSDs, log10 of q in rad^2/s^3 (constant velocity) and
  // rad^2/s^5 (constant acceleration) at each sensor's stated std.
  static constexpr double kMinLog10PsdVelocity = -6.0, kMaxLog10PsdVelocity = 6.0;
  static constexpr double kMinLog10PsdAcceleration = -4.0, kMaxLog10PsdAcceleration = 10.0;
  static constexpr double kLog10PsdStep = 0.25;
  // An estimated reading std within this factor of the stated one keeps
  // the stated one: quantized readings (taxels) have errors correlated in
  // time, which the white-noise likelihood reads as less noise and more
  // motion; the model file's std is trusted unless the data clearly
  // disagree.
  static constexpr double kKeepStatedStdFactor = 1.5;

 private:
  template <int N>
  using Bank = internal::FilterBank<N>;
  struct Candidates {
    bool enabled = false;
    std::vector<double> log10_psd;  // at the sensor's stated std
  };
  struct Sensor {
    double theta_std = 1.0;  // rad, stated (every bank's unit_std)
    Bank<2> velocity;
    Bank<3> acceleration;
    // With the std estimated: the same filters with the stated std (their
    // outlier test too), used when the estimate is near the stated std.
    Bank<2> stated_velocity;
    Bank<3> stated_acceleration;
    std::vector<std::pair<double, double>> first;  // (t, reading) until started
    double first_t = 0.0;
    bool conditioned = false;  // the first sums are kept
    double last_t = 0.0;
    int readings = 0;
  };
  // Every filter of the bank over one reading: prediction, outlier test,
  // update.
  template <int N>
  void Step(Bank<N>* bank, const Eigen::Matrix<double, N, N>& transition,
            const Eigen::Matrix<double, N, N>& unit_noise, double reading, bool own_sigma) const;
  template <int N>
  double LogLikelihood(const Bank<N>& bank, std::size_t i, bool profile_std,
                       double* variance) const;
  // At sigma^2 (in units of the bank's unit_std^2).
  template <int N>
  double LogLikelihoodAt(const Bank<N>& bank, std::size_t i, double sigma_squared,
                         double* variance) const;
  template <int N>
  double ConditionalLogLikelihoodOf(const Bank<N>& bank, bool profile_std) const;
  template <int N>
  double StdAtPsdOf(const Bank<N>& bank, const Candidates& candidates, double psd) const;
  template <int N>
  void Start(Bank<N>* bank, double intercept, double slope, double span) const;
  // The best of one model's candidates: log-likelihood, q, reading std.
  struct Choice {
    double log_likelihood;
    double psd;
    double reading_std;
    bool at_edge;
  };
  template <int N>
  Choice BestOf(const Bank<N>& bank, const Candidates& candidates, bool profile_std) const;
  Choice BestModel(const Sensor& sensor, bool stated, MotionModel* model) const;
  bool KeepsStatedStd(const Sensor& sensor, double reading_std) const;

  bool estimate_std_;
  double psd_upper_margin_ = 0.0;
  double conditioning_span_ = 0.0;
  bool rate_variance_averaging_ = false;
  BankInstructionSet instruction_set_ = WidestBankInstructionSet();
  double max_variance_;  // of the estimated std, in units of the stated std^2
  double log_inlier_weight_;
  double log_outlier_density_;
  Candidates velocity_, acceleration_;
  std::array<Sensor, 2> sensors_;

  friend struct MotionPriorTunerTestPeer;  // reads every bank's fields
};

// The leave-one-out error of a Kalman filter + RTS smoother of one
// sensor's readings (t, reading) under `model` with PSD q and reading std
// sigma: the mean over readings of (e_i / (1 - h_i))^2 / s^2, e_i the
// smoothed residual and h_i = P_smoothed(theta_i) / sigma^2 (the exact
// leave-one-out residual of a linear smoother), each term capped at 9 (3 s)
// so that outliers count like any large error. s = `score_std` is the same
// for every model compared (each model's own sigma would favour the one
// that fits worse). Readings the filter
// takes for outliers (as the tuner does) are not updated with. At most
// `max_readings` readings from the start are used. What the offline modes
// choose the model by: the error of the smoothed angle, not of the
// one-step prediction the likelihood measures.
double LeaveOneOutError(const std::vector<std::pair<double, double>>& readings, MotionModel model,
                        double psd, double reading_std, double score_std,
                        std::size_t max_readings = 50000);

// One sensor's angle smoothed (Kalman filter + RTS, started on the tuner's
// robust line through the first readings, the outlier test as
// LeaveOneOutError's) under `model` with PSD q and reading
// std sigma: at each of `times` (NaN readings: none at that time) the
// smoothed theta and theta_dot and their covariance (before the first
// reading, the first reading's), and per reading, in order, the log of
// its leave-one-out predictive density (with the 1 % outlier density).
struct AngleSmoothing {
  std::vector<Eigen::Vector2d> mean;
  std::vector<Eigen::Matrix2d> covariance;
  std::vector<double> leave_one_out_log_density;
};
// False (and `smoothing` not usable) with fewer than 7 readings, or when
// the filter took most readings for outliers (it lost the angle).
bool SmoothAngle(const std::vector<double>& times, const std::vector<double>& readings,
                 MotionModel model, double psd, double reading_std, AngleSmoothing* smoothing);

// (theta, theta_dot)'s mean and covariance at one row, or a difference or
// change of them (48 bytes a row, in one block per array).
struct AngleMoments {
  // Left unset (as Eigen's own), not zeroed: every row is set.
  AngleMoments() {}
  AngleMoments(const Eigen::Vector2d& mean_of, const Eigen::Matrix2d& covariance_of)
      : mean(mean_of), covariance(covariance_of) {}
  Eigen::Vector2d mean;
  Eigen::Matrix2d covariance;
};
// SmoothAngle's rows into `rows` (resized to the rows of `times`), or with
// `subtract` each row's mean and covariance minus what `rows` holds there:
// a difference of two models' smoothers in the space of one, with no
// second array. False as SmoothAngle (`rows` then not usable).
bool SmoothAngleInto(const std::vector<double>& times, const std::vector<double>& readings,
                     MotionModel model, double psd, double reading_std, bool subtract,
                     std::vector<AngleMoments>* rows,
                     std::vector<double>* leave_one_out_log_density);

}  // namespace cradle

#endif  // CRADLE_SRC_MOTION_PRIOR_TUNER_H_
