// The simulator of an object of N links on M arms (cradle/simulator.h's
// SimulateChain): the driven contact angles move as Simulate moves the
// paper's two, everything else follows from the chain's geometry
// (model/chain_geometry.h).
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Dense"
#include "cradle/simulator.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "tools/simulated_motion.h"
#include "util/atomic_file.h"
#include "util/csv.h"
#include "util/random.h"

namespace cradle {
namespace {

using internal::ChainGeometry;
using internal::HangingAngles;
using internal::SolveNewton;

// Stream seeds per contact: those of contacts 1 and 2 are Simulate's.
constexpr std::uint64_t kWalkSeeds[] = {0x9E3779B97F4A7C15ull, 0xC2B2AE3D27D4EB4Full,
                                        0x165667B19E3779F9ull, 0xD6E8FEB86659FD93ull};
constexpr std::uint64_t kJerkSeeds[] = {0xA0761D6478BD642Full, 0xE7037ED1A0B428DBull,
                                        0x94D049BB133111EBull, 0x1D8E4E27C47D124Full};
constexpr std::uint64_t kMoveSeeds[] = {0x8EBC6AF09C88C6E3ull, 0x589965CC75374CC3ull,
                                        0xF1357AEA2E62A9C5ull, 0x9FB21C651E98DF25ull};

// The driven angles' motion, one contact: the profile's deterministic part,
// its random walks and rest-and-move part (Simulate's, per contact).
class ContactMotionPath {
 public:
  ContactMotionPath(const RateProfile& rate, double theta0, double duration, int k,
                    unsigned long long seed)
      : rate_(rate),
        theta0_(theta0),
        walk_(rate.random_psd, seed ^ kWalkSeeds[k]),
        jerk_(rate.random_jerk_psd, seed ^ kJerkSeeds[k]),
        moves_(rate.rest_and_move, duration, seed ^ kMoveSeeds[k]) {}
  // Angle and rate at t (increasing t).
  void At(double t, double* theta, double* theta_dot) {
    const Eigen::Vector2d walk = walk_.At(t);
    *theta = theta0_ + rate_.Integral(t) + walk(0);
    *theta_dot = rate_.Rate(t) + walk(1);
    if (rate_.random_jerk_psd > 0.0) {
      const Eigen::Vector3d jerk = jerk_.At(t);
      *theta += jerk(0);
      *theta_dot += jerk(1);
    }
    if (moves_.enabled()) {
      double offset = 0.0, rate = 0.0;
      moves_.At(t, &offset, &rate);
      *theta += offset;
      *theta_dot += rate;
    }
  }

 private:
  const RateProfile& rate_;
  double theta0_;
  internal::RandomWalkRate walk_;
  internal::RandomWalkAcceleration jerk_;
  internal::RestAndMovePath moves_;
};

// Row times: the union of every sensor's sample times (those within 1e-9 s
// of a row's first are the same row), and which sensors sample there.
void RowTimes(const Scenario& scenario, std::vector<double>* times,
              std::vector<std::vector<bool>>* sampled) {
  const int m = static_cast<int>(scenario.chain.sensors.size());
  std::vector<std::pair<double, int>> all;
  for (int k = 0; k < m; ++k) {
    for (double t : internal::SampleTimes(scenario.chain.sensors[k], scenario.duration)) {
      all.emplace_back(t, k);
    }
  }
  std::sort(all.begin(), all.end());
  for (const auto& [t, k] : all) {
    if (times->empty() || t > times->back() + 1e-9) {
      times->push_back(t);
      sampled->emplace_back(m, false);
    }
    sampled->back()[k] = true;
  }
}

}  // namespace

bool SimulateChain(const Scenario& scenario, unsigned long long seed,
                   ChainSimulationResult* result, std::string* error) {
  std::string problem;
  if (!scenario.model.is_chain()) {
    *error = "the paper's two-link object is simulated by Simulate";
    return false;
  }
  if (!scenario.IsValid(&problem)) {
    *error = "invalid scenario: " + problem;
    return false;
  }
  const Model& model = scenario.model;
  const Scenario::Chain& motion = scenario.chain;
  const ChainGeometry geometry = internal::ChainGeometryOfModel(model);
  ChainSimulationResult out;
  if (!StateLayout::Create(geometry.topology(), &out.layout, &problem)) {
    *error = problem;
    return false;
  }
  const StateLayout& layout = out.layout;
  const int m = geometry.contact_count();
  std::vector<std::vector<bool>> sampled;
  RowTimes(scenario, &out.t, &sampled);
  // Each skin's noise: its own Gaussian std where the scenario gives one.
  std::vector<SensorNoiseModel> skin_noise(m, scenario.noise);
  for (int k = 0; k < m && !motion.theta_std.empty(); ++k) {
    if (motion.theta_std[k] > 0.0) skin_noise[k].theta_std = motion.theta_std[k];
  }

  // Unknowns per row: every length, then the angles no rate drives.
  std::vector<int> dependent;
  for (int k = 0; k < m; ++k) {
    if (!motion.driven[k]) dependent.push_back(k);
  }
  const int unknowns = m + static_cast<int>(dependent.size());
  std::vector<ContactMotionPath> paths;
  paths.reserve(m);
  for (int k = 0; k < m; ++k) {
    paths.emplace_back(motion.rates[k], motion.initial_theta[k], scenario.duration, k, seed);
  }
  Eigen::VectorXd z = Eigen::VectorXd::Zero(unknowns);
  for (std::size_t i = 0; i < dependent.size(); ++i) z(m + i) = motion.initial_theta[dependent[i]];
  // The first row's lengths start from the least-squares lengths of the
  // initial angles.
  std::vector<double> l(m, 0.0);
  internal::SolveContactLengths(geometry, motion.initial_theta.data(), 0.0, l.data(), &problem);
  for (int k = 0; k < m; ++k) z(k) = std::isfinite(l[k]) ? l[k] : 0.0;

  std::vector<double> theta(m), theta_dot(m), l_dot(m), theta0, l0, hanging;
  internal::Random random(seed);
  out.truth.reserve(out.t.size());
  out.theta.reserve(out.t.size());
  for (std::size_t row = 0; row < out.t.size(); ++row) {
    const double t = out.t[row];
    for (int k = 0; k < m; ++k) paths[k].At(t, &theta[k], &theta_dot[k]);
    // Position: the closures (eq. 11 per consecutive pair) in l and the
    // dependent angles.
    auto closures = [&](const Eigen::VectorXd& x, Eigen::VectorXd* r) {
      std::vector<double> angles = theta;
      for (std::size_t i = 0; i < dependent.size(); ++i) angles[dependent[i]] = x(m + i);
      int at = 0;
      for (int k = 0; k + 1 < m; ++k) {
        at += internal::ClosureResidual<double>(geometry, k, angles.data(), x.data(), nullptr,
                                                r->data() + at);
      }
    };
    if (!SolveNewton(closures, model.min_abs_sin, &z, &problem)) {
      *error = internal::AtTime(t) + "the motion reaches " + problem;
      return false;
    }
    for (int k = 0; k < m; ++k) l[k] = z(k);
    for (std::size_t i = 0; i < dependent.size(); ++i) theta[dependent[i]] = z(m + i);
    // Rates: the closures' derivatives (eq. 17) are linear in l_dot and the
    // dependent angles' rates; b at zero, a column per unit rate.
    auto rates = [&](const Eigen::VectorXd& x, Eigen::VectorXd* r) {
      std::vector<internal::ContactMotion<double>> c(m);
      for (int k = 0; k < m; ++k) c[k] = {theta[k], theta_dot[k], l[k], x(k)};
      for (std::size_t i = 0; i < dependent.size(); ++i) c[dependent[i]].theta_dot = x(m + i);
      int at = 0;
      for (int k = 0; k + 1 < m; ++k) {
        at += internal::ClosureRateResidual<double>(geometry, k, c[k], c[k + 1], r->data() + at);
      }
    };
    Eigen::VectorXd b(unknowns), column(unknowns), x = Eigen::VectorXd::Zero(unknowns);
    Eigen::MatrixXd a(unknowns, unknowns);
    rates(x, &b);
    for (int i = 0; i < unknowns; ++i) {
      x(i) = 1.0;
      rates(x, &column);
      a.col(i) = column - b;
      x(i) = 0.0;
    }
    x = a.colPivHouseholderQr().solve(-b);
    for (int k = 0; k < m; ++k) l_dot[k] = x(k);
    for (std::size_t i = 0; i < dependent.size(); ++i) theta_dot[dependent[i]] = x(m + i);
    for (int k = 0; k < m; ++k) {
      const double a_link = geometry.link_lengths_m[geometry.contacts[k].link];
      if (l[k] < 0.0 || l[k] > a_link) {
        std::ostringstream why;
        why << internal::AtTime(t) << "contact " << k + 1 << " runs off link "
            << geometry.contacts[k].link + 1 << " (l" << k + 1 << " = " << l[k]
            << " m outside [0, " << a_link << "])";
        *error = why.str();
        return false;
      }
    }
    if (!HangingAngles(model, geometry, layout, theta, l, &hanging, &problem)) {
      *error = internal::AtTime(t) + problem;
      return false;
    }
    if (row == 0) {
      theta0 = theta;
      l0 = l;
    }
    std::vector<double> values(layout.columns());
    for (int k = 0; k < m; ++k) {
      const internal::ChainContact& contact = geometry.contacts[k];
      values[layout.theta_column(k)] = theta[k];
      values[layout.l_column(k)] = l[k];
      values[layout.theta_dot_column(k)] = theta_dot[k];
      values[layout.l_dot_column(k)] = l_dot[k];
      // Eq. 12 and eq. 18 per contact.
      values[layout.d_column(k)] = internal::ContactSlip(contact, l[k] - l0[k], theta[k] - theta0[k]);
      values[layout.d_dot_column(k)] = internal::ContactSlip(contact, l_dot[k], theta_dot[k]);
    }
    const std::vector<Eigen::Vector2d> joints =
        internal::JointsFromState(geometry, theta.data(), l.data(), hanging.data());
    for (int j = 0; j + 1 < geometry.links(); ++j) {
      values[layout.joint_x_column(j)] = joints[j](0);
      values[layout.joint_y_column(j)] = joints[j](1);
    }
    for (std::size_t i = 0; i < hanging.size(); ++i) {
      values[layout.hanging_angle_column(static_cast<int>(i))] = hanging[i];
    }
    out.truth.push_back(std::move(values));
    // A reading is drawn for every skin at every row, so that one sensor's
    // readings do not depend on another's timing (as Simulate does).
    std::vector<double> readings(m);
    for (int k = 0; k < m; ++k) {
      const double bias = motion.theta_bias[k];
      const double reading = internal::Measure(skin_noise[k],
                                               bias == 0.0 ? theta[k] : theta[k] + bias, &random);
      readings[k] = sampled[row][k] ? reading : std::nan("");
    }
    out.theta.push_back(std::move(readings));
  }
  *result = std::move(out);
  return true;
}

std::string FormatChainTruth(const ChainSimulationResult& result) {
  std::string text = result.layout.Header(false, false) + "\n";
  for (std::size_t row = 0; row < result.t.size(); ++row) {
    text += internal::FormatNumber(result.t[row]);
    for (double v : result.truth[row]) text += "," + internal::FormatNumber(v);
    text += "\n";
  }
  return text;
}

std::string FormatChainLog(const ChainSimulationResult& result) {
  std::string text = "t";
  for (int k = 0; k < result.layout.contacts(); ++k) text += ",theta" + std::to_string(k + 1);
  text += "\n";
  for (std::size_t row = 0; row < result.t.size(); ++row) {
    text += internal::FormatNumber(result.t[row]);
    for (double v : result.theta[row]) {
      text += "," + (std::isnan(v) ? std::string() : internal::FormatNumber(v));
    }
    text += "\n";
  }
  return text;
}

bool WriteChainSimulation(const ChainSimulationResult& result, const std::string& truth_path,
                          const std::string& log_path, std::string* error) {
  return internal::WriteFilesAtomically({truth_path, log_path},
                                        {FormatChainTruth(result), FormatChainLog(result)}, error);
}

}  // namespace cradle
