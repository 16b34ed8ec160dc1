// Shared by the benchmarks: the machine's description and the scenarios
// they simulate.
#ifndef CRADLE_BENCHMARKS_BENCHMARK_UTIL_H_
#define CRADLE_BENCHMARKS_BENCHMARK_UTIL_H_

#include <sys/utsname.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include <vector>

#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/tactile_log.h"

namespace cradle {
namespace benchmarks {

// "CPU model, N cores, kernel", for the results files.
inline std::string MachineDescription() {
  struct utsname u;
  uname(&u);
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  return cpu + ", " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " cores, " + u.sysname +
         " " + u.release + " " + u.machine;
}

// The commit the benchmarked build comes from (`git describe --always
// --dirty` of the source tree), for the results files; "unknown" outside a
// git checkout.
inline std::string SourceCommit() {
  std::string commit;
  const std::string command =
      std::string("git -C '") + CRADLE_SOURCE_DIR + "' describe --always --dirty 2>/dev/null";
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[128];
    while (fgets(buffer, sizeof(buffer), pipe) != nullptr) commit += buffer;
    pclose(pipe);
  }
  while (!commit.empty() && (commit.back() == '\n' || commit.back() == '\r')) commit.pop_back();
  return commit.empty() ? "unknown" : commit;
}

// The substitute geometry of data/ (r_a = 0.1 m, r_rl = (-0.6, 0) m,
// a = 0.8 m, theta(0) = (135, 45) deg), both sensors at `rate_hz` with
// Gaussian noise `theta_std` (rad), known to the model; no motion.
inline Scenario SubstituteScenario(double duration, double rate_hz, double theta_std) {
  Scenario s;
  s.model.arm_radius = 0.10;
  s.model.arm_offset = Eigen::Vector2d(-0.60, 0.0);
  s.model.link_lengths = Eigen::Vector2d(0.80, 0.80);
  s.model.theta_std = theta_std;
  s.duration = duration;
  s.initial_theta = Eigen::Vector2d(2.356194490192345, 0.7853981633974483);
  s.sensor1.rate_hz = s.sensor2.rate_hz = rate_hz;
  s.noise.theta_std = theta_std;
  return s;
}

// The bundled sample's slow rocking motion on that geometry. Every period
// divides 60 s, so the motion repeats each minute.
inline Scenario RockingScenario(double duration, double rate_hz, double theta_std) {
  Scenario s = SubstituteScenario(duration, rate_hz, theta_std);
  s.theta1_rate.sines = {{0.35, 0.3, 3.14159}, {0.1, 0.9, 0.0}};
  s.theta2_rate.sines = {{0.4, 0.2, 0.0}, {0.1, 1.1, 1.0}};
  return s;
}

// A bundled scenario of N links (data/<file>) as a cell: its duration,
// every skin at rate_hz with Gaussian noise of noise_deg (known to the
// model), and with `rest_and_move` every driven angle resting and moving
// (RestAndMove's defaults) instead of the file's motion. `more_yaml`: text
// appended to the file's (a section it lacks).
inline Scenario ChainCellScenario(const std::string& file, double duration_s, double rate_hz,
                                  double noise_deg, bool rest_and_move,
                                  const std::string& more_yaml = std::string()) {
  Scenario s;
  std::string error;
  const std::string path = std::string(CRADLE_SOURCE_DIR) + "/data/" + file;
  bool loaded = false;
  if (more_yaml.empty()) {
    loaded = LoadScenario(path, &s, &error);
  } else {
    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    loaded = in && ParseScenarioText(text + more_yaml, path, &s, &error);
    if (!in) error = path + ": cannot read";
  }
  if (!loaded) {
    std::fprintf(stderr, "%s\n", error.c_str());
    std::exit(1);
  }
  s.duration = duration_s;
  for (SensorTiming& sensor : s.chain.sensors) sensor.rate_hz = rate_hz;
  s.noise = SensorNoiseModel();
  s.noise.theta_std = noise_deg * 3.14159265358979323846 / 180.0;
  s.model.theta_std = s.noise.theta_std;
  if (rest_and_move) {
    for (RateProfile& rate : s.chain.rates) {
      rate = RateProfile();
      rate.rest_and_move.enabled = true;
    }
  }
  return s;
}

// The first `runs` seeds from 1 whose motion the object of `scenario` can
// make (a motion that reaches a singular configuration or runs a contact
// off its link fails to simulate), of at most `max_seeds`; *seeds: how many
// were tried.
inline std::vector<ChainSimulationResult> SimulatingRuns(const Scenario& scenario, int runs,
                                                         int max_seeds, int* seeds) {
  std::vector<ChainSimulationResult> out;
  *seeds = 0;
  while (static_cast<int>(out.size()) < runs && *seeds < max_seeds) {
    ChainSimulationResult result;
    std::string error;
    if (SimulateChain(scenario, static_cast<unsigned long long>(++*seeds), &result, &error)) {
      out.push_back(std::move(result));
    }
  }
  return out;
}

// A run's readings as a log, without skin `skip_skin` (0-based; -1: every skin).
inline TactileLog ChainLogOf(const ChainSimulationResult& run, int skip_skin = -1) {
  TactileLog log;
  log.contacts = run.layout.contacts() - (skip_skin >= 0 ? 1 : 0);
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    TactileSample sample;
    sample.t = run.t[k];
    double* theta[] = {&sample.theta1, &sample.theta2, &sample.theta3, &sample.theta4};
    int to = 0;
    for (int c = 0; c < run.layout.contacts(); ++c) {
      if (c != skip_skin) *theta[to++] = run.theta[k][c];
    }
    log.samples.push_back(sample);
  }
  return log;
}

// (error / std)^2, |error| <= 2 std and error^2 summed over a group's
// entries; an entry without a positive std counts in the RMSE only.
struct ErrorSums {
  double squared = 0.0, nees = 0.0;
  long inside = 0, count = 0, consistency = 0;
  void Add(double error, double std) {
    squared += error * error;
    ++count;
    if (!(std > 0.0)) return;
    nees += (error / std) * (error / std);
    inside += std::abs(error) <= 2.0 * std ? 1 : 0;
    ++consistency;
  }
  double Rmse() const { return std::sqrt(squared / static_cast<double>(count)); }
  double Nees() const { return nees / static_cast<double>(consistency); }
  double Inside() const {  // %
    return 100.0 * static_cast<double>(inside) / static_cast<double>(consistency);
  }
};

}  // namespace benchmarks
}  // namespace cradle

#endif  // CRADLE_BENCHMARKS_BENCHMARK_UTIL_H_
