#include "cradle/scenario.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "util/yaml_util.h"

namespace cradle {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;

// A [min, max] pair of positive numbers, e.g. rest_duration: [0.4, 1.2].
bool ParseRange(const internal::YamlReader& reader, const YAML::Node& map,
                const std::string& key, double* min, double* max, std::string* error) {
  Eigen::Vector2d range(*min, *max);
  if (!reader.GetVector2(map, key, false, &range, error)) return false;
  if (!(range(0) > 0.0 && range(0) <= range(1) && std::isfinite(range(1)))) {
    *error = reader.Where(map[key]) + "'" + key + "' must be [min, max] with 0 < min <= max";
    return false;
  }
  *min = range(0);
  *max = range(1);
  return true;
}

bool ParseRestAndMove(const internal::YamlReader& reader, const YAML::Node& map,
                      RestAndMove* motion, std::string* error) {
  YAML::Node node;
  if (!reader.GetMap(map, "rest_and_move", false, &node, error)) return false;
  if (!node) return true;
  motion->enabled = true;
  if (!reader.CheckKeys(node, "'rest_and_move'",
                        {"rest_duration", "move_duration", "amplitude", "max_excursion"},
                        error) ||
      !ParseRange(reader, node, "rest_duration", &motion->rest_min, &motion->rest_max, error) ||
      !ParseRange(reader, node, "move_duration", &motion->move_min, &motion->move_max, error) ||
      !ParseRange(reader, node, "amplitude", &motion->amplitude_min, &motion->amplitude_max,
                  error) ||
      !reader.GetDouble(node, "max_excursion", false, &motion->max_excursion, error)) {
    return false;
  }
  if (!(motion->max_excursion >= motion->amplitude_max) ||
      !std::isfinite(motion->max_excursion)) {
    *error = reader.Where(node["max_excursion"] ? node["max_excursion"] : node) +
             "'max_excursion' must be at least the largest amplitude (rad), so that every "
             "move stays inside the band";
    return false;
  }
  return true;
}

bool ParseRateProfile(const internal::YamlReader& reader, const YAML::Node& map,
                      const std::string& key, bool required,
                      RateProfile* profile, std::string* error) {
  YAML::Node node;
  if (!reader.GetMap(map, key, required, &node, error)) return false;
  if (!node) return true;
  if (!reader.CheckKeys(node, "'" + key + "'",
                        {"constant", "slope", "sines", "random_psd", "random_jerk_psd",
                         "rest_and_move"},
                        error) ||
      !reader.GetDouble(node, "random_psd", false, &profile->random_psd, error) ||
      !reader.GetDouble(node, "random_jerk_psd", false, &profile->random_jerk_psd, error) ||
      !ParseRestAndMove(reader, node, &profile->rest_and_move, error) ||
      !reader.GetDouble(node, "constant", false, &profile->constant, error) ||
      !reader.GetDouble(node, "slope", false, &profile->slope, error)) {
    return false;
  }
  const YAML::Node sines = node["sines"];
  if (!sines) return true;
  if (!sines.IsSequence()) {
    *error = reader.Where(sines) + "'sines' must be a list of {amplitude, frequency, phase}";
    return false;
  }
  for (const YAML::Node& entry : sines) {
    RateProfile::Sine sine;
    if (!entry.IsMap()) {
      *error = reader.Where(entry) + "each entry of 'sines' must be {amplitude, frequency, phase}";
      return false;
    }
    if (!reader.CheckKeys(entry, "a sine", {"amplitude", "frequency", "phase"}, error) ||
        !reader.GetDouble(entry, "amplitude", true, &sine.amplitude, error) ||
        !reader.GetDouble(entry, "frequency", true, &sine.frequency, error) ||
        !reader.GetDouble(entry, "phase", false, &sine.phase, error)) {
      return false;
    }
    profile->sines.push_back(sine);
  }
  return true;
}

bool ParseTiming(const internal::YamlReader& reader, const YAML::Node& sensors,
                 const std::string& key, SensorTiming* timing, std::string* error) {
  YAML::Node node;
  if (!reader.GetMap(sensors, key, false, &node, error)) return false;
  if (!node) return true;
  return reader.CheckKeys(node, "'sensors." + key + "'", {"rate", "time_offset"}, error) &&
         reader.GetDouble(node, "rate", false, &timing->rate_hz, error) &&
         reader.GetDouble(node, "time_offset", false, &timing->time_offset, error);
}

// The `noise:` section but its theta_bias (one entry per skin).
bool ParseNoise(const internal::YamlReader& reader, const YAML::Node& noise, SensorNoiseModel* n,
                std::string* error) {
  return reader.CheckKeys(noise, "'noise'",
                          {"theta_std", "taxel_pitch", "outlier_fraction", "outlier_amplitude",
                           "dropout_fraction", "theta_bias"},
                          error) &&
         reader.GetDouble(noise, "theta_std", false, &n->theta_std, error) &&
         reader.GetDouble(noise, "taxel_pitch", false, &n->taxel_pitch, error) &&
         reader.GetDouble(noise, "outlier_fraction", false, &n->outlier_fraction, error) &&
         reader.GetDouble(noise, "outlier_amplitude", false, &n->outlier_amplitude, error) &&
         reader.GetDouble(noise, "dropout_fraction", false, &n->dropout_fraction, error);
}

// The `simulation:` section of an object of N links (Scenario::Chain).
bool ParseChainSimulation(const internal::YamlReader& reader, const YAML::Node& sim,
                          Scenario* scenario, std::string* error) {
  const int m = scenario->model.chain.contact_count();
  Scenario::Chain& chain = scenario->chain;
  if (!reader.CheckKeys(sim, "'simulation'",
                        {"duration", "initial_theta", "theta1_rate", "theta2_rate", "theta3_rate",
                         "theta4_rate", "sensors", "noise", "seed", "integration",
                         "arm_offset_rate"},
                        error) ||
      !reader.GetDouble(sim, "duration", true, &scenario->duration, error) ||
      !reader.GetList(sim, "initial_theta", true, &chain.initial_theta, error) ||
      !reader.GetUint64(sim, "seed", false, &scenario->seed, error)) {
    return false;
  }
  for (const char* key : {"integration", "arm_offset_rate"}) {
    if (sim[key]) {
      *error = reader.Where(sim[key]) + "simulation." + key +
               " is not yet supported for objects of N links (the motion is integrated "
               "exactly and the arms keep their offsets)";
      return false;
    }
  }
  if (static_cast<int>(chain.initial_theta.size()) != m) {
    *error = reader.Where(sim["initial_theta"]) + "simulation.initial_theta needs " +
             std::to_string(m) + " angles, one per arm, got " +
             std::to_string(chain.initial_theta.size());
    return false;
  }
  chain.rates.assign(m, RateProfile());
  chain.driven.assign(m, false);
  chain.sensors.assign(m, SensorTiming());
  chain.theta_bias.assign(m, 0.0);
  YAML::Node sensors, noise;
  if (!reader.GetMap(sim, "sensors", false, &sensors, error) ||
      (sensors &&
       !reader.CheckKeys(sensors, "'sensors'", {"theta1", "theta2", "theta3", "theta4"}, error))) {
    return false;
  }
  for (int k = 0; k < ObjectTopology::kMaxContacts; ++k) {
    const std::string rate = "theta" + std::to_string(k + 1) + "_rate";
    const std::string sensor = "theta" + std::to_string(k + 1);
    const YAML::Node none(YAML::NodeType::Undefined);
    for (const auto& [node, name] : {std::make_pair(sim[rate], rate),
                                     std::make_pair(sensors ? sensors[sensor] : none, sensor)}) {
      if (node && k >= m) {
        *error = reader.Where(node) + "'" + name + "': the object has " + std::to_string(m) +
                 " arms";
        return false;
      }
    }
    if (k >= m) continue;
    chain.driven[k] = static_cast<bool>(sim[rate]);
    if (!ParseRateProfile(reader, sim, rate, false, &chain.rates[k], error) ||
        (sensors && !ParseTiming(reader, sensors, sensor, &chain.sensors[k], error))) {
      return false;
    }
  }
  scenario->noise.theta_std = scenario->model.theta_std;
  if (!reader.GetMap(sim, "noise", false, &noise, error)) return false;
  chain.theta_std.clear();
  for (const ModelContact& contact : scenario->model.chain.contacts) {
    chain.theta_std.push_back(contact.theta_std);
  }
  if (!noise) return true;
  if (!ParseNoise(reader, noise, &scenario->noise, error) ||
      !reader.GetList(noise, "theta_bias", false, &chain.theta_bias, error)) {
    return false;
  }
  if (noise["theta_std"]) chain.theta_std.assign(m, 0.0);
  if (static_cast<int>(chain.theta_bias.size()) != m) {
    *error = reader.Where(noise["theta_bias"]) + "simulation.noise.theta_bias needs " +
             std::to_string(m) + " angles, one per arm";
    return false;
  }
  return true;
}

bool ParseSimulation(const internal::YamlReader& reader, const YAML::Node& sim,
                     Scenario* scenario, std::string* error) {
  if (scenario->model.is_chain()) return ParseChainSimulation(reader, sim, scenario, error);
  if (!reader.CheckKeys(sim, "'simulation'",
                        {"duration", "initial_theta", "theta1_rate", "theta2_rate",
                         "arm_offset_rate", "integration", "sensors", "noise", "seed"},
                        error) ||
      !reader.GetDouble(sim, "duration", true, &scenario->duration, error) ||
      !reader.GetVector2(sim, "initial_theta", true, &scenario->initial_theta, error) ||
      !ParseRateProfile(reader, sim, "theta1_rate", true, &scenario->theta1_rate, error) ||
      !ParseRateProfile(reader, sim, "theta2_rate", true, &scenario->theta2_rate, error) ||
      !reader.GetUint64(sim, "seed", false, &scenario->seed, error)) {
    return false;
  }
  YAML::Node offset_rate;
  if (!reader.GetMap(sim, "arm_offset_rate", false, &offset_rate, error)) return false;
  if (offset_rate) {
    scenario->arm_offset_moves = true;
    if (!reader.CheckKeys(offset_rate, "'arm_offset_rate'", {"x", "y"}, error) ||
        !ParseRateProfile(reader, offset_rate, "x", false, &scenario->arm_offset_x_rate, error) ||
        !ParseRateProfile(reader, offset_rate, "y", false, &scenario->arm_offset_y_rate, error)) {
      return false;
    }
    for (const char* axis : {"x", "y"}) {
      const YAML::Node profile = offset_rate[axis];
      for (const char* key : {"random_jerk_psd", "rest_and_move"}) {
        if (profile && profile[key]) {
          *error = reader.Where(profile[key]) + "'" + key + "' applies to theta1_rate and " +
                   "theta2_rate only, not to 'arm_offset_rate." + axis + "'";
          return false;
        }
      }
    }
  }
  YAML::Node integration;
  if (!reader.GetMap(sim, "integration", false, &integration, error)) return false;
  if (integration) {
    std::string method = "exact";
    if (!reader.CheckKeys(integration, "'integration'", {"method", "step"}, error) ||
        !reader.GetString(integration, "method", true, &method, error) ||
        !reader.GetDouble(integration, "step", false, &scenario->euler_step, error)) {
      return false;
    }
    if (method == "exact") {
      scenario->integration = Integration::kExact;
    } else if (method == "euler") {
      scenario->integration = Integration::kEuler;
    } else {
      *error = reader.Where(integration["method"]) + "integration method '" + method +
               "' is not one of: exact, euler";
      return false;
    }
  }
  YAML::Node sensors;
  if (!reader.GetMap(sim, "sensors", false, &sensors, error)) return false;
  if (sensors && (!reader.CheckKeys(sensors, "'sensors'", {"theta1", "theta2"}, error) ||
                  !ParseTiming(reader, sensors, "theta1", &scenario->sensor1, error) ||
                  !ParseTiming(reader, sensors, "theta2", &scenario->sensor2, error))) {
    return false;
  }
  scenario->noise.theta_std = scenario->model.theta_std;
  YAML::Node noise;
  if (!reader.GetMap(sim, "noise", false, &noise, error)) return false;
  scenario->noise.arm_theta_std = scenario->model.arm_theta_std;
  if (noise) {
    if (!ParseNoise(reader, noise, &scenario->noise, error) ||
        !reader.GetVector2(noise, "theta_bias", false, &scenario->noise.theta_bias, error)) {
      return false;
    }
    if (noise["theta_std"]) scenario->noise.arm_theta_std.setZero();
  }
  return true;
}

}  // namespace

double RateProfile::Rate(double t) const {
  double rate = constant + slope * t;
  for (const Sine& s : sines) {
    rate += s.amplitude * std::sin(kTwoPi * s.frequency * t + s.phase);
  }
  return rate;
}

double RateProfile::Integral(double t) const {
  double integral = constant * t + 0.5 * slope * t * t;
  for (const Sine& s : sines) {
    const double omega = kTwoPi * s.frequency;
    integral += omega == 0.0
                    ? s.amplitude * std::sin(s.phase) * t
                    : s.amplitude / omega * (std::cos(s.phase) - std::cos(omega * t + s.phase));
  }
  return integral;
}

namespace {

// The first value of the simulation out of range: true with the problem and
// the key it concerns, dotted as in the file ("simulation.noise.theta_std"),
// for the parser to name its line.
// Degrees of freedom of a valid object of N links on M arms: N_c + 2 - M
// for its N_c contacted links (the multi-link design note's count).
int ChainDegreesOfFreedom(const Model& model) {
  const ObjectTopology topology = model.topology();
  return topology.contact_link.back() - topology.contact_link.front() + 1 + 2 -
         topology.contacts();
}

bool FindSimulationProblem(const Scenario& s, std::string* key, std::string* problem) {
  std::ostringstream why;
  const auto finite_profile = [](const RateProfile& p) {
    bool ok = std::isfinite(p.constant) && std::isfinite(p.slope) &&
              std::isfinite(p.random_psd) && p.random_psd >= 0.0 &&
              std::isfinite(p.random_jerk_psd) && p.random_jerk_psd >= 0.0;
    for (const auto& sine : p.sines) {
      ok = ok && std::isfinite(sine.amplitude) && std::isfinite(sine.frequency) &&
           std::isfinite(sine.phase) && sine.frequency >= 0.0;
    }
    return ok;
  };
  const auto valid_rest_and_move = [](const RestAndMove& m) {
    auto range = [](double min, double max) {
      return min > 0.0 && min <= max && std::isfinite(max);
    };
    return !m.enabled ||
           (range(m.rest_min, m.rest_max) && range(m.move_min, m.move_max) &&
            range(m.amplitude_min, m.amplitude_max) && m.max_excursion >= m.amplitude_max &&
            std::isfinite(m.max_excursion));
  };
  // The angles' rates (angle: true) and the arm offset's, the sensors, the
  // initial angles and the skins' biases: two of each for the paper's
  // object, one per contact for an object of N links.
  struct NamedProfile {
    std::string name;
    const RateProfile* profile;
    bool angle;
  };
  std::vector<NamedProfile> profiles;
  std::vector<std::pair<std::string, const SensorTiming*>> sensors;
  std::vector<double> initial_theta, theta_bias;
  const bool chain = s.model.is_chain();
  if (chain) {
    for (std::size_t k = 0; k < s.chain.rates.size(); ++k) {
      const std::string name = "simulation.theta" + std::to_string(k + 1);
      if (s.chain.driven[k]) profiles.push_back({name + "_rate", &s.chain.rates[k], true});
      sensors.emplace_back("simulation.sensors.theta" + std::to_string(k + 1), &s.chain.sensors[k]);
    }
    initial_theta = s.chain.initial_theta;
    theta_bias = s.chain.theta_bias;
  } else {
    profiles = {{"simulation.theta1_rate", &s.theta1_rate, true},
                {"simulation.theta2_rate", &s.theta2_rate, true},
                {"simulation.arm_offset_rate.x", &s.arm_offset_x_rate, false},
                {"simulation.arm_offset_rate.y", &s.arm_offset_y_rate, false}};
    sensors = {{"simulation.sensors.theta1", &s.sensor1}, {"simulation.sensors.theta2", &s.sensor2}};
    initial_theta = {s.initial_theta(0), s.initial_theta(1)};
    theta_bias = {s.noise.theta_bias(0), s.noise.theta_bias(1)};
  }
  const SensorNoiseModel& noise = s.noise;
  bool random_motion = false;
  double samples_per_second = 0.0;
  for (const NamedProfile& p : profiles) {
    random_motion = random_motion || (p.angle && (p.profile->random_psd > 0.0 ||
                                                  p.profile->random_jerk_psd > 0.0 ||
                                                  p.profile->rest_and_move.enabled));
  }
  for (const auto& sensor : sensors) samples_per_second += sensor.second->rate_hz;
  const auto max_abs = [](const std::vector<double>& v) {
    double largest = 0.0;
    for (double x : v) largest = std::isfinite(x) ? std::max(largest, std::abs(x)) : x;
    return largest;
  };
  if (!std::isfinite(s.duration) || s.duration <= 0.0 || s.duration > 1e5) {
    *key = "simulation.duration";
    why << "simulation.duration must be in (0, 1e5] s, got " << s.duration;
    *problem = why.str();
    return true;
  }
  if (!(max_abs(initial_theta) <= 4.0 * 3.14159265358979323846)) {
    *key = "simulation.initial_theta";
    *problem = "simulation.initial_theta must be finite angles in radians (|theta| <= 4 pi)";
    return true;
  }
  for (const auto& [name, profile, angle] : profiles) {
    *key = name;
    if (!finite_profile(*profile)) {
      *problem = name +
                 ": rate profiles must be finite with non-negative frequencies and random_psd";
      return true;
    }
    if (!valid_rest_and_move(profile->rest_and_move)) {
      *key += ".rest_and_move";
      *problem = *key + " needs 0 < min <= max for rest_duration, move_duration and "
                 "amplitude, and max_excursion >= the largest amplitude";
      return true;
    }
    if (!angle && (profile->random_jerk_psd != 0.0 || profile->rest_and_move.enabled)) {
      *problem = *key + ": random_jerk_psd and rest_and_move apply to theta1_rate and "
                        "theta2_rate only";
      return true;
    }
  }
  for (const auto& [name, timing] : sensors) {
    *key = name + ".rate";
    if (!(timing->rate_hz > 0.0) || !std::isfinite(timing->rate_hz)) {
      why << *key << " must be a positive rate in Hz, got " << timing->rate_hz;
      *problem = why.str();
      return true;
    }
    *key = name + ".time_offset";
    if (!(timing->time_offset >= 0.0 && timing->time_offset <= s.duration)) {
      why << *key << " must be within [0, duration] s, got " << timing->time_offset;
      *problem = why.str();
      return true;
    }
  }
  if (s.integration == Integration::kEuler && random_motion) {
    *key = "simulation.integration.method";
    why << "simulation.integration.method euler: random_psd, random_jerk_psd and rest_and_move "
           "need integration method exact";
  } else if (!(s.euler_step > 0.0) || !std::isfinite(s.euler_step)) {
    *key = "simulation.integration.step";
    why << "simulation.integration.step must be a positive time in seconds";
  } else if (s.duration * samples_per_second > 5e7) {
    *key = "simulation.duration";
    why << "simulation.duration " << s.duration << " s at the sensor rates gives "
        << s.duration * samples_per_second
        << " samples; at most 5e7 are simulated";
  } else if (!std::isfinite(noise.theta_std) || noise.theta_std < 0.0 || noise.theta_std > 0.5 ||
             !(noise.arm_theta_std.minCoeff() >= 0.0 && noise.arm_theta_std.maxCoeff() <= 0.5) ||
             (chain && !s.chain.theta_std.empty() &&
              !(s.chain.theta_std.size() == s.chain.initial_theta.size() &&
                std::all_of(s.chain.theta_std.begin(), s.chain.theta_std.end(),
                            [](double v) { return v >= 0.0 && v <= 0.5; })))) {
    *key = "simulation.noise.theta_std";
    why << "simulation.noise.theta_std must be in [0, 0.5] rad (angles are in radians)"
        << (chain ? ", one per arm or none" : "");
  } else if (!std::isfinite(noise.taxel_pitch) || noise.taxel_pitch < 0.0 ||
             noise.taxel_pitch > 0.5) {
    *key = "simulation.noise.taxel_pitch";
    why << "simulation.noise.taxel_pitch must be in [0, 0.5] rad";
  } else if (!(noise.outlier_fraction >= 0.0 && noise.outlier_fraction < 1.0)) {
    *key = "simulation.noise.outlier_fraction";
    why << "simulation.noise.outlier_fraction must be in [0, 1)";
  } else if (!(noise.dropout_fraction >= 0.0 && noise.dropout_fraction < 1.0)) {
    *key = "simulation.noise.dropout_fraction";
    why << "simulation.noise.dropout_fraction must be in [0, 1)";
  } else if (!std::isfinite(noise.outlier_amplitude) || noise.outlier_amplitude < 0.0 ||
             noise.outlier_amplitude > 3.2) {
    *key = "simulation.noise.outlier_amplitude";
    why << "simulation.noise.outlier_amplitude must be in [0, pi] rad";
  } else if (!(max_abs(theta_bias) <= 0.5)) {
    *key = "simulation.noise.theta_bias";
    why << "simulation.noise.theta_bias must be within [-0.5, 0.5] rad (angles are in radians)";
  } else if (chain && static_cast<int>(profiles.size()) != ChainDegreesOfFreedom(s.model)) {
    // The closures fix the rest: 2 rows per pair of contacts on adjacent
    // links, 3 on one link (chain_geometry.h).
    // The line of the first rate given (of initial_theta when none is).
    *key = profiles.empty() ? std::string("simulation.initial_theta") : profiles.front().name;
    why << "simulation: the object of " << s.model.chain.links() << " links on "
        << s.model.chain.contact_count() << " arms moves with " << ChainDegreesOfFreedom(s.model)
        << " degrees of freedom: give that many of theta1_rate..theta"
        << s.model.chain.contact_count() << "_rate (got " << profiles.size()
        << "); the other angles follow from closure";
  } else {
    return false;
  }
  *problem = why.str();
  return true;
}

}  // namespace

bool Scenario::IsValid(std::string* error) const {
  if (!model.IsValid(error)) return false;
  std::string key, problem;
  if (!FindSimulationProblem(*this, &key, &problem)) return true;
  if (error != nullptr) *error = problem;
  return false;
}

namespace {

// The `simulation:` section of a document whose model keys `parsed`
// already holds (the model file's parser reads them, and the
// document's errors in them, first).
bool ParseSimulationDocument(const internal::YamlReader& reader, const YAML::Node& root,
                             Scenario* parsed, std::string* error) {
  YAML::Node sim;
  if (!reader.GetMap(root, "simulation", true, &sim, error) ||
      !ParseSimulation(reader, sim, parsed, error)) {
    return false;
  }
  std::string key, problem;
  if (FindSimulationProblem(*parsed, &key, &problem)) {
    *error = reader.WhereKey(root, key) + problem;
    return false;
  }
  return true;
}

}  // namespace

bool LoadScenario(const std::string& path, Scenario* scenario, std::string* error) {
  Scenario parsed;
  if (!LoadModel(path, &parsed.model, &parsed.estimator, error)) return false;
  try {
    internal::YamlReader reader(path);
    YAML::Node root;
    if (!reader.Load(&root, error) || !ParseSimulationDocument(reader, root, &parsed, error)) {
      return false;
    }
  } catch (const YAML::Exception& e) {
    *error = path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg;
    return false;
  }
  *scenario = std::move(parsed);
  return true;
}

bool ParseScenarioText(const std::string& text, const std::string& name, Scenario* scenario,
                       std::string* error) {
  Scenario parsed;
  if (!ParseModelText(text, name, &parsed.model, &parsed.estimator, error)) return false;
  try {
    internal::YamlReader reader(name);
    YAML::Node root;
    if (!reader.LoadText(text, &root, error) ||
        !ParseSimulationDocument(reader, root, &parsed, error)) {
      return false;
    }
  } catch (const YAML::Exception& e) {
    *error = name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg;
    return false;
  }
  *scenario = std::move(parsed);
  return true;
}

}  // namespace cradle
