// Slip events: the probability that a contact is sliding, row by row, and
// the episodes of sliding found from it with hysteresis. Eigen only.
//
// The slip rate at contact i (eq. 18):
//
//   d1' = l1' + r_a theta1',   d2' = l2' - r_a theta2'
//
// An estimate gives d_i' with a 1-sigma std s_i (columns d1_dot, d2_dot and
// their _std in the state file). Under the Gaussian d_i' ~ N(m, s^2), the
// probability of sliding faster than v (the slip speed threshold):
//
//   P(|d_i'| > v) = Phi((-v - m) / s) + Phi((m - v) / s)            (s > 0)
//                 = [|m| > v]                                        (s = 0)
//
// An episode opens at the row where P >= open_probability and closes at the
// first row where P < close_probability (close <= open): a brief dip of P
// between the two levels does not split the episode. The same logic runs
// online (SlipEventDetector, one row at a time) and offline
// (DetectSlipEpisodes over a whole trajectory: the detector over all rows).
#ifndef CRADLE_SLIP_EVENTS_H_
#define CRADLE_SLIP_EVENTS_H_

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/export.h"
#include "cradle/state_file.h"

namespace cradle {

struct CRADLE_EXPORT SlipEventOptions {
  // v: a contact slides when |d_i'| > v (m/s).
  double slip_speed_threshold_mps = 0.01;
  // An episode opens when P(|d_i'| > v) >= open_probability ...
  double open_probability = 0.9;
  // ... and closes at the first row with P < close_probability
  // Requires 0 < close_probability <= open_probability <= 1.
  double close_probability = 0.5;

  bool IsValid(std::string* error) const;
};

// One row of an estimate, both contacts.
struct SlipSample {
  double t_s = 0.0;
  Eigen::Vector2d slip_rate_mps = Eigen::Vector2d::Zero();      // d1', d2'
  Eigen::Vector2d slip_rate_std_mps = Eigen::Vector2d::Zero();  // 1 sigma
  // Cumulative slip d1, d2 (eq. 12) and std; NaN: not given (the distance
  // of an episode is then integrated from the rate).
  Eigen::Vector2d slip_m =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector2d slip_std_m =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
};

// The rows of a state file as slip samples (columns d1_dot, d2_dot, d1, d2;
// the stds when has_std, zero otherwise).
CRADLE_EXPORT std::vector<SlipSample> SlipSamplesFromStateRows(const std::vector<StateRow>& rows,
                                                               bool has_std);

// P(|rate| > threshold) for rate ~ N(rate_mps, rate_std_mps^2). NaN when the
// rate or its std is not finite or the std is negative (a missing row).
CRADLE_EXPORT double SlipProbability(double rate_mps, double rate_std_mps, double threshold_mps);

// Cov(d_i(start_row), d_i(end_row)) for contact i (0 or 1), when the caller
// has it (a batch smoother's cross-covariance). Returns false when it cannot
// give it (the bound below is used instead).
using SlipCrossCovariance = std::function<bool(
    int contact, std::size_t start_row, std::size_t end_row, double* covariance)>;

struct SlipEpisode {
  int contact = 0;  // 0: contact 1 (right arm), 1: contact 2 (left arm)
  // Rows of the episode, both inclusive: start_row opened it (P >= open),
  // end_row is the last row before the one that closed it (P < close).
  std::size_t start_row = 0;
  std::size_t end_row = 0;
  double start_time_s = 0.0;
  double end_time_s = 0.0;
  double duration_s = 0.0;  // end_time_s - start_time_s
  // The row of largest |d_i'|: the signed rate and its std.
  double peak_slip_rate_mps = 0.0;
  double peak_slip_rate_std_mps = 0.0;
  double peak_probability = 0.0;
  // Distance slid, d_i(end_row) - d_i(start_row), and its std:
  //   Var = Var(d_end) + Var(d_start) - 2 Cov(d_start, d_end)
  // with the caller's Cov when given. Without it, the upper bound over all
  // correlations (Cauchy-Schwarz, |Cov| <= s_start s_end):
  //   std <= s_start + s_end
  // (Cov = 0 would understate the std when the two ends are negatively
  // correlated, and d being cumulative usually makes them strongly positively
  // correlated, when the true std is far below the bound.)
  // Without d in the rows: the trapezoidal integral of d_i' over the rows,
  // with std bounded by the integral of s_i (rate errors fully correlated).
  double distance_m = 0.0;
  double distance_std_m = 0.0;
  bool distance_std_is_bound = false;  // true: the std above is an upper bound
  bool distance_from_rate = false;     // true: integrated from d_i'
  bool open_at_end = false;  // the rows ended inside the episode (Finish)
};

// The row that opened an episode, reported as soon as it arrives.
struct SlipOnset {
  int contact = 0;
  std::size_t row = 0;
  double t_s = 0.0;
  double probability = 0.0;
};

// What one row changed.
struct SlipDetectorUpdate {
  Eigen::Vector2d probability =  // P(|d_i'| > v) at this row (NaN: missing)
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::vector<SlipOnset> onsets;     // episodes this row opened
  std::vector<SlipEpisode> closed;   // episodes this row closed
};

// Causal detector, fed row by row. A row whose rate or std at a contact is
// not finite (or std < 0) leaves that contact's state as it is (neither opens
// nor closes; it is not an episode row either).
class CRADLE_EXPORT SlipEventDetector {
 public:
  explicit SlipEventDetector(const SlipEventOptions& options = SlipEventOptions());

  // Optional: the cross-covariance for the episodes' distances.
  void SetCrossCovariance(SlipCrossCovariance cross_covariance);

  // false with a message (and nothing changed) when the options are invalid,
  // or t_s is not finite or not after the previous row's.
  bool Add(const SlipSample& sample, SlipDetectorUpdate* update,
           std::string* error);

  // Closes the episodes still open (open_at_end) and appends them.
  void Finish(std::vector<SlipEpisode>* closed);

  std::size_t rows() const { return rows_; }
  bool in_episode(int contact) const { return open_[contact].active; }

 private:
  struct OpenEpisode {
    bool active = false;
    SlipEpisode episode;
    double start_slip = 0.0, start_slip_std = 0.0;
    double last_slip = 0.0, last_slip_std = 0.0;
    bool have_slip = true;
    double rate_integral = 0.0, rate_std_integral = 0.0;
    double last_t = 0.0, last_rate = 0.0, last_rate_std = 0.0;
  };
  SlipEpisode Close(int contact);

  SlipEventOptions options_;
  bool options_valid_ = false;
  std::string options_error_;
  SlipCrossCovariance cross_covariance_;
  std::size_t rows_ = 0;
  double last_t_ = 0.0;
  OpenEpisode open_[2];
};

// All episodes of a trajectory, in the order they close (the detector over
// every row, then Finish). cross_covariance may be empty.
CRADLE_EXPORT bool DetectSlipEpisodes(const std::vector<SlipSample>& samples,
                                      const SlipEventOptions& options,
                                      const SlipCrossCovariance& cross_covariance,
                                      std::vector<SlipEpisode>* episodes, std::string* error);

}  // namespace cradle

#endif  // CRADLE_SLIP_EVENTS_H_
