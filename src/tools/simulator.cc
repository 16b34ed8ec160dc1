#include "cradle/simulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "Eigen/Cholesky"

#include "cradle/kinematics.h"
#include "solver/white_noise.h"
#include "tools/simulated_motion.h"
#include "util/atomic_file.h"
#include "util/random.h"

namespace cradle {
namespace {

// Forward Euler on a fixed grid, theta_{n+1} = theta_n + h rate(t_n), read at
// any t as the piecewise-linear path the integration defines.
class EulerPath {
 public:
  EulerPath(const RateProfile& rate, double theta0, double step, double duration)
      : rate_(rate), step_(step) {
    const auto steps = static_cast<std::size_t>(std::ceil(duration / step)) + 2;
    grid_.reserve(steps);
    double theta = theta0;
    for (std::size_t n = 0; n < steps; ++n) {
      grid_.push_back(theta);
      theta += step * rate.Rate(static_cast<double>(n) * step);
    }
  }
  // Angle and its rate (the slope of the segment holding t).
  void At(double t, double* theta, double* theta_dot) const {
    auto n = static_cast<std::size_t>(std::floor(t / step_ + 1e-9));
    n = std::min(n, grid_.size() - 1);
    const double t_n = static_cast<double>(n) * step_;
    *theta_dot = rate_.Rate(t_n);
    *theta = grid_[n] + (t - t_n) * *theta_dot;
  }

 private:
  const RateProfile& rate_;
  double step_;
  std::vector<double> grid_;
};

}  // namespace

bool Simulate(const Scenario& scenario, unsigned long long seed,
              SimulationResult* result, std::string* error) {
  std::string problem;
  if (!scenario.IsValid(&problem)) {
    *error = "invalid scenario: " + problem;
    return false;
  }
  if (scenario.model.is_chain()) {
    *error = "objects of " + std::to_string(scenario.model.chain.links()) + " links on " +
             std::to_string(scenario.model.chain.contact_count()) +
             " arms are simulated by SimulateChain (cradle simulate), not Simulate";
    return false;
  }
  const Model& model = scenario.model;

  // Row times: the union of both sensors' sample times.
  const std::vector<double> times1 = internal::SampleTimes(scenario.sensor1, scenario.duration);
  const std::vector<double> times2 = internal::SampleTimes(scenario.sensor2, scenario.duration);
  const double same = 1e-9;
  struct RowTime {
    double t;
    bool sensor1;
    bool sensor2;
  };
  std::vector<RowTime> rows;
  rows.reserve(times1.size() + times2.size());
  for (std::size_t i = 0, j = 0; i < times1.size() || j < times2.size();) {
    if (j == times2.size() || (i < times1.size() && times1[i] < times2[j] - same)) {
      rows.push_back({times1[i++], true, false});
    } else if (i == times1.size() || times2[j] < times1[i] - same) {
      rows.push_back({times2[j++], false, true});
    } else {
      rows.push_back({times1[i], true, true});
      ++i;
      ++j;
    }
  }

  const EulerPath euler1(scenario.theta1_rate, scenario.initial_theta(0),
                         scenario.euler_step, scenario.duration);
  const EulerPath euler2(scenario.theta2_rate, scenario.initial_theta(1),
                         scenario.euler_step, scenario.duration);
  const double r_a = model.arm_radius;

  SimulationResult out;
  out.log.has_arm_offset_columns = scenario.arm_offset_moves;
  out.truth.rows.reserve(rows.size());
  out.log.samples.reserve(rows.size());
  internal::Random random(seed);
  const SensorNoiseModel& noise = scenario.noise;
  std::array<SensorNoiseModel, 2> skin_noise{noise, noise};
  for (int j = 0; j < 2; ++j) skin_noise[j].theta_std = noise.skin_theta_std(j);
  auto measure = [&](int skin, double theta_true) {
    return internal::Measure(skin_noise[skin], theta_true, &random);
  };

  // Separate streams, so that the motion does not depend on the sensor model.
  internal::RandomWalkRate random1(scenario.theta1_rate.random_psd, seed ^ 0x9E3779B97F4A7C15ull);
  internal::RandomWalkRate random2(scenario.theta2_rate.random_psd, seed ^ 0xC2B2AE3D27D4EB4Full);
  internal::RandomWalkAcceleration jerk1(scenario.theta1_rate.random_jerk_psd, seed ^ 0xA0761D6478BD642Full);
  internal::RandomWalkAcceleration jerk2(scenario.theta2_rate.random_jerk_psd, seed ^ 0xE7037ED1A0B428DBull);
  const internal::RestAndMovePath moves1(scenario.theta1_rate.rest_and_move, scenario.duration,
                               seed ^ 0x8EBC6AF09C88C6E3ull);
  const internal::RestAndMovePath moves2(scenario.theta2_rate.rest_and_move, scenario.duration,
                               seed ^ 0x589965CC75374CC3ull);
  const bool jerk = scenario.theta1_rate.random_jerk_psd > 0.0 ||
                    scenario.theta2_rate.random_jerk_psd > 0.0;
  Eigen::Vector2d theta0 = Eigen::Vector2d::Zero(), l0 = Eigen::Vector2d::Zero();
  for (const RowTime& row : rows) {
    const double t = row.t;
    Eigen::Vector2d theta, theta_dot;
    if (scenario.integration == Integration::kEuler) {
      euler1.At(t, &theta(0), &theta_dot(0));
      euler2.At(t, &theta(1), &theta_dot(1));
    } else {
      theta << scenario.initial_theta(0) + scenario.theta1_rate.Integral(t),
          scenario.initial_theta(1) + scenario.theta2_rate.Integral(t);
      theta_dot << scenario.theta1_rate.Rate(t), scenario.theta2_rate.Rate(t);
      const Eigen::Vector2d walk1 = random1.At(t), walk2 = random2.At(t);
      theta += Eigen::Vector2d(walk1(0), walk2(0));
      theta_dot += Eigen::Vector2d(walk1(1), walk2(1));
      // (Added only where present, so that the other scenarios' bytes stay.)
      if (jerk) {
        const Eigen::Vector3d walk1_dot = jerk1.At(t), walk2_dot = jerk2.At(t);
        theta += Eigen::Vector2d(walk1_dot(0), walk2_dot(0));
        theta_dot += Eigen::Vector2d(walk1_dot(1), walk2_dot(1));
      }
      int i = 0;
      for (const internal::RestAndMovePath* moves : {&moves1, &moves2}) {
        if (moves->enabled()) {
          double offset = 0.0, rate = 0.0;
          moves->At(t, &offset, &rate);
          theta(i) += offset;
          theta_dot(i) += rate;
        }
        ++i;
      }
    }
    Eigen::Vector2d offset = model.arm_offset, offset_dot = Eigen::Vector2d::Zero();
    if (scenario.arm_offset_moves) {
      offset += Eigen::Vector2d(scenario.arm_offset_x_rate.Integral(t),
                                scenario.arm_offset_y_rate.Integral(t));
      offset_dot << scenario.arm_offset_x_rate.Rate(t), scenario.arm_offset_y_rate.Rate(t);
      if (offset.norm() <= 2.0 * r_a) {
        *error = internal::AtTime(t) + "the moving arms overlap (centres closer than two radii)";
        return false;
      }
    }
    Eigen::Vector2d l, l_dot;
    if (!SolveLinkLengths(theta(0), theta(1), r_a, offset, model.min_abs_sin, &l, &problem) ||
        !SolveLinkVelocities(theta(0), theta(1), l(0), l(1), theta_dot(0), theta_dot(1), r_a,
                             Eigen::Vector2d(offset_dot), model.min_abs_sin, &l_dot)) {
      *error = internal::AtTime(t) + "the motion reaches " + problem;
      return false;
    }
    for (int i = 0; i < 2; ++i) {
      if (l(i) < 0.0 || l(i) > model.link_lengths(i)) {
        std::ostringstream why;
        why << internal::AtTime(t) << "contact " << i + 1 << " runs off link " << i + 1 << " (l" << i + 1
            << " = " << l(i) << " m outside [0, " << model.link_lengths(i) << "])";
        *error = why.str();
        return false;
      }
    }
    if (out.truth.rows.empty()) {
      theta0 = theta;
      l0 = l;
    }
    const Eigen::Vector2d d = Slip<double>(l - l0, theta - theta0, r_a);
    const Eigen::Vector2d d_dot = SlipRate<double>(l_dot, theta_dot, r_a);
    const Eigen::Vector2d p3 = JointFromRightArm(theta(0), l(0), r_a);

    StateRow state;
    state.t = t;
    state.value = {theta(0), theta(1), l(0),     l(1),     theta_dot(0), theta_dot(1), l_dot(0),
                   l_dot(1), d(0),     d(1),     d_dot(0), d_dot(1),     p3(0),        p3(1)};
    out.truth.rows.push_back(state);

    TactileSample sample;
    sample.t = t;
    // Draws happen for both sensors at every row so that a sensor's readings
    // do not depend on the other sensor's timing.
    const double reading1 =
        measure(0, noise.theta_bias(0) == 0.0 ? theta(0) : theta(0) + noise.theta_bias(0));
    const double reading2 =
        measure(1, noise.theta_bias(1) == 0.0 ? theta(1) : theta(1) + noise.theta_bias(1));
    sample.theta1 = row.sensor1 ? reading1 : std::nan("");
    sample.theta2 = row.sensor2 ? reading2 : std::nan("");
    if (scenario.arm_offset_moves) sample.arm_offset = offset;
    out.log.samples.push_back(sample);
  }
  *result = std::move(out);
  return true;
}

bool WriteSimulation(const SimulationResult& result, const std::string& truth_path,
                     const std::string& log_path, std::string* error) {
  return internal::WriteFilesAtomically(
      {truth_path, log_path}, {FormatStateFile(result.truth), FormatTactileLog(result.log)},
      error);
}

}  // namespace cradle
