// Chooses the motion prior's strength from the data: the acceleration PSD q
// of each contact angle's white-noise-acceleration model, by maximum
// marginal likelihood of that sensor's readings.
//
// Each sensor's angle is an independent constant-velocity process observed
// with noise theta_std, so its marginal likelihood is that of a two-state
// Kalman filter. The tuner runs one filter per candidate q (a log-spaced grid)
// and per sensor, all at once, so it works causally (online: the best q so
// far) as well as over a whole log (offline). Innovations beyond `gate`
// sigma (spurious taxel readings) are not used to update and count with a
// linear instead of quadratic penalty, so outliers do not inflate q.
#ifndef CRADLE_SRC_MOTION_PRIOR_TUNER_H_
#define CRADLE_SRC_MOTION_PRIOR_TUNER_H_

#include <array>
#include <vector>

#include "Eigen/Core"

namespace cradle {

class MotionPriorTuner {
 public:
  // Candidates q = 10^e rad^2/s^3 for e in [min_log10_psd, max_log10_psd].
  explicit MotionPriorTuner(double theta_std, double min_log10_psd = -6.0,
                            double max_log10_psd = 6.0, double log10_step = 0.25,
                            double outlier_share = 0.01);

  // One reading of `sensor` (0 or 1) at time t (increasing per sensor).
  void Add(int sensor, double t, double reading);

  // The maximum-likelihood PSD of each sensor (refined between grid points);
  // `fallback` for a sensor with fewer than `min_readings` readings.
  // `at_edge` (optional): whether the best is an end of the grid, where the
  // likelihood may still rise beyond it.
  Eigen::Vector2d BestPsd(double fallback, int min_readings,
                          std::array<bool, 2>* at_edge = nullptr) const;

  int readings(int sensor) const { return sensors_[sensor].readings; }

 private:
  struct Filter {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
    double log_likelihood = 0.0;
  };
  struct Sensor {
    std::vector<Filter> filters;  // one per candidate
    std::vector<std::pair<double, double>> first;  // (t, reading) until started
    double last_t = 0.0;
    int readings = 0;
  };
  void Step(Sensor* sensor, double t, double reading);
  double theta_std_;
  double log_inlier_weight_;
  double log_outlier_density_;
  std::vector<double> log10_psd_;
  std::vector<double> psd_;  // 10^log10_psd_
  std::array<Sensor, 2> sensors_;
};

}  // namespace cradle

#endif  // CRADLE_SRC_MOTION_PRIOR_TUNER_H_
