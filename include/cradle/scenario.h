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
//       theta_bias: [0.0, 0.0]          # rad, constant offset of each skin
//     seed: 1                           # overridden by `simulate --seed`
#ifndef CRADLE_SCENARIO_H_
#define CRADLE_SCENARIO_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/model.h"
#include "cradle/tools_export.h"

namespace cradle {

// Motion that starts and stops: the angle rests for a duration drawn
// uniformly in rest_duration, then makes a minimum-jerk move,
//   offset(t) = offset_0 + amplitude (10 tau^3 - 15 tau^4 + 6 tau^5),
//   tau = (t - t_0) / move duration,
// of an amplitude drawn uniformly in `amplitude` with a random sign, over a
// duration drawn uniformly in move_duration, rests again, and so on. A move
// that would take the angle more than max_excursion from its initial value
// goes the other way instead (max_excursion >= the largest amplitude keeps
// every move inside the band), so that the object neither reaches the
// singular configuration nor runs off a link. The rate is the polynomial's
// derivative in closed form, 0 at rest. YAML: rest_and_move: {rest_duration:
// [min, max], move_duration: [min, max], amplitude: [min, max],
// max_excursion}, every key optional (`rest_and_move: {}` takes the defaults).
struct RestAndMove {
  bool enabled = false;
  double rest_min = 0.4, rest_max = 1.2;  // s
  double move_min = 0.6, move_max = 1.4;  // s
  double amplitude_min = 0.05235987755982989;  // rad, 3 deg
  double amplitude_max = 0.20943951023931956;  // rad, 12 deg
  double max_excursion = 0.3490658503988659;   // rad, 20 deg
};

// A rate as a function of time:
//   rate(t) = constant + slope t + sum_k amplitude_k sin(2 pi frequency_k t + phase_k)
// which covers the paper's constant (Figs. 4-6) and linear (Fig. 7) rolling
// rates and smooth realistic motions, plus optionally random parts, each
// drawn from the simulation's seed on a stream of its own and started at 0:
//   random_psd: a random walk of the rate driven by white noise of that PSD
//     (units of rate^2 / s; rad^2/s^3 for an angle), a sample of the
//     estimator's constant-velocity prior;
//   random_jerk_psd: a random walk of the rate's derivative driven by white
//     noise of that PSD (units of rate^2 / s^3; rad^2/s^5 for an angle), a
//     sample of the constant-acceleration prior;
//   rest_and_move: see RestAndMove.
// The parts add. YAML keys: constant, slope, sines (a list of {amplitude,
// frequency, phase}), random_psd, random_jerk_psd, rest_and_move; all
// optional, default 0 (none). The random parts and rest_and_move apply to the
// angles' rates only, with integration method exact.
struct CRADLE_TOOLS_EXPORT RateProfile {
  struct Sine {
    double amplitude = 0.0;  // units of the rate
    double frequency = 0.0;  // Hz
    double phase = 0.0;      // rad
  };
  double constant = 0.0;
  double slope = 0.0;  // per second
  std::vector<Sine> sines;
  double random_psd = 0.0;
  double random_jerk_psd = 0.0;
  RestAndMove rest_and_move;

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
  // rad, added to every reading of skin i: a calibration error that does not
  // average out. The truth holds the true angle.
  Eigen::Vector2d theta_bias = Eigen::Vector2d::Zero();
  // rad, skin i's own Gaussian std where nonzero (else theta_std): the
  // model's sensor.arm_theta_std unless the file gives noise.theta_std.
  Eigen::Vector2d arm_theta_std = Eigen::Vector2d::Zero();
  // Skin i's (0 or 1) Gaussian std: its own where nonzero, else theta_std.
  double skin_theta_std(int i) const {
    return arm_theta_std(i) > 0.0 ? arm_theta_std(i) : theta_std;
  }
};

enum class Integration {
  kExact,  // theta(t) = theta(0) + integral of the rate, in closed form
  kEuler,  // theta advanced by forward Euler with a fixed step, as in Fig. 7
};

struct CRADLE_TOOLS_EXPORT Scenario {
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

  // An object of N links on M arms (model.is_chain()), in place of
  // initial_theta, theta1_rate, theta2_rate, sensor1, sensor2 and
  // noise.theta_bias: one entry per contact. The motion drives the angles
  // given a rate (`theta{k}_rate`), as many as the object has degrees of
  // freedom (N_c + 2 - M for N_c contacted links); the other angles, the
  // lengths and their rates follow from closure (eqs. 11, 17). A dependent
  // angle's initial_theta entry is where the solve for it starts.
  //   simulation:
  //     initial_theta: [2.36, 1.57, 0.79]
  //     theta1_rate: {sines: [{amplitude: 0.2, frequency: 0.3}]}
  //     theta3_rate: {constant: 0.0}
  //     sensors: {theta1: {rate: 100}, theta2: {rate: 100}, theta3: {rate: 100}}
  //     noise: {theta_std: 0.01745, theta_bias: [0, 0, 0]}
  // Integration is exact and the arms do not move (no arm_offset_rate).
  struct Chain {
    std::vector<double> initial_theta;  // rad, M
    std::vector<RateProfile> rates;     // M; those of driven angles apply
    std::vector<bool> driven;           // M
    std::vector<SensorTiming> sensors;  // M
    std::vector<double> theta_bias;     // rad, M
    // rad, M (or none): skin k's own Gaussian std where nonzero, else
    // noise.theta_std: the model's contacts' theta_std unless the file gives
    // noise.theta_std.
    std::vector<double> theta_std;
  };
  Chain chain;

  bool IsValid(std::string* error) const;
};

// Loads and validates a scenario file. Errors name the file, line and key.
CRADLE_TOOLS_EXPORT bool LoadScenario(const std::string& path, Scenario* scenario,
                                      std::string* error);
// The same for a scenario file's text; `name` stands for the path in errors.
CRADLE_TOOLS_EXPORT bool ParseScenarioText(const std::string& text, const std::string& name,
                                           Scenario* scenario, std::string* error);

}  // namespace cradle

#endif  // CRADLE_SCENARIO_H_
