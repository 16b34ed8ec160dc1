// A simulation scenario: a model file plus a `simulation` section describing
// the motion, the sensors' timing and the sensor model.
//
//   simulation:
//     duration: 1.0                     # s; samples at 0 <= t <= duration
//     initial_theta: [2.356, 0.785]     # rad, theta1(0), theta2(0)
//     theta1_rate: {constant: -0.5236}  # rad/s, see RateProfile
//     theta2_rate: {constant: 0.0}
//     arm_offset_rate:                  # optional, m/s; the arms then move
//       x: {sines: [{amplitude: 0.02, frequency: 0.5, phase: 0.0}]}
//       y: {constant: 0.0}
//     integration: {method: exact}      # or {method: euler, step: 0.01}
//     sensors:                          # per sensor, all optional
//       theta1: {rate: 100, time_offset: 0.0}   # Hz, s
//       theta2: {rate: 100, time_offset: 0.0}
//     noise:                            # all optional
//       theta_std: 0.0087               # rad, default sensor.theta_std
//       taxel_pitch: 0.0                # rad, quantization step (0: none)
//       outlier_fraction: 0.0           # share of readings hit by an outlier
//       outlier_amplitude: 0.2          # rad, outliers uniform in +-amplitude
//       dropout_fraction: 0.0           # share of readings lost
//     seed: 1                           # overridden by `simulate --seed`
#ifndef CRADLE_SCENARIO_H_
#define CRADLE_SCENARIO_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/model.h"

namespace cradle {

// A rate as a function of time:
//   rate(t) = constant + slope t + sum_k amplitude_k sin(2 pi frequency_k t + phase_k)
// which covers the paper's constant (Figs. 4-6) and linear (Fig. 7) rolling
// rates and smooth realistic motions, plus optionally a random part: a
// random walk of the rate driven by white noise of PSD random_psd (units of
// rate^2 / s), drawn from the simulation's seed. YAML keys: constant, slope,
// sines (a list of {amplitude, frequency, phase}), random_psd; all optional,
// default 0.
struct RateProfile {
  struct Sine {
    double amplitude = 0.0;  // units of the rate
    double frequency = 0.0;  // Hz
    double phase = 0.0;      // rad
  };
  double constant = 0.0;
  double slope = 0.0;  // per second
  std::vector<Sine> sines;
  double random_psd = 0.0;

  // The deterministic part's rate, and its integral from 0 to t in closed form.
  double Rate(double t) const;
  double Integral(double t) const;
};

struct SensorTiming {
  double rate_hz = 100.0;    // samples per second
  double time_offset = 0.0;  // s, time of the first sample
};

struct SensorNoiseModel {
  double theta_std = 0.0;           // rad, Gaussian
  double taxel_pitch = 0.0;         // rad; readings rounded to multiples
  double outlier_fraction = 0.0;    // in [0, 1)
  double outlier_amplitude = 0.2;   // rad
  double dropout_fraction = 0.0;    // in [0, 1)
};

enum class Integration {
  kExact,  // theta(t) = theta(0) + integral of the rate, in closed form
  kEuler,  // theta advanced by forward Euler with a fixed step, as in Fig. 7
};

struct Scenario {
  Model model;
  EstimatorOptions estimator;  // the file's `estimator:` section
  double duration = 1.0;
  Eigen::Vector2d initial_theta = Eigen::Vector2d::Zero();
  RateProfile theta1_rate;
  RateProfile theta2_rate;
  bool arm_offset_moves = false;  // true when arm_offset_rate is given
  RateProfile arm_offset_x_rate;
  RateProfile arm_offset_y_rate;
  Integration integration = Integration::kExact;
  double euler_step = 0.01;  // s
  SensorTiming sensor1;
  SensorTiming sensor2;
  SensorNoiseModel noise;
  unsigned long long seed = 1;

  bool IsValid(std::string* error) const;
};

// Loads and validates a scenario file. Errors name the file, line and key.
bool LoadScenario(const std::string& path, Scenario* scenario,
                  std::string* error);
// The same for a scenario file's text; `name` stands for the path in errors.
bool ParseScenarioText(const std::string& text, const std::string& name, Scenario* scenario,
                       std::string* error);

}  // namespace cradle

#endif  // CRADLE_SCENARIO_H_
