// Latency of one online update (WindowEstimator::Update, then the newest
// estimate with its covariance) for windows of 10 to 400 samples, on
// simulated 100 Hz and 1 kHz logs, side by side: the incremental update
// (the default) and the full re-solve of the window
// (estimator.window.incremental: false). Each case times 2000 consecutive
// updates after the window has filled (and 200 more), in the thread's CPU
// time, replayed 5 times by fresh estimators: per update the least of the
// replays, whose distribution (p50, p90, p99, max, us) is the case's. Also:
// the share of updates the incremental path took (the others fell back to a
// full solve), the share that reached max_relinearized_depth, and the
// incremental estimates' distance from a window re-solved to convergence
// at every update (vs_converged_*_sigma: the worst column of the newest
// row, in the converged row's sigmas).
// BM_OnlineForcesAndSlip: what `cradle estimate --mode online --forces
// --events` adds to each update: the row's contact forces with their
// covariance (ComputeForceRow) and the slip detector fed the row; its
// timings are of that part alone, the update's own beside them
// (update_p50_us).
// BM_PersonOnlineUpdate: the bundled four-link person online against its
// contacted part alone (below).
//
//   build/benchmarks/cradle_online_benchmark
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "benchmark_util.h"
#include "cradle/force_file.h"
#include "cradle/log_estimator.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/slip_events.h"
#include "cradle/state_file.h"
#include "cradle/window_estimator.h"

namespace {

cradle::SimulationResult Stream(double rate_hz, double duration) {
  cradle::Scenario s = cradle::benchmarks::RockingScenario(duration, rate_hz, 0.0087);
  s.noise.outlier_fraction = 0.01;
  s.noise.dropout_fraction = 0.05;
  cradle::SimulationResult result;
  std::string error;
  if (!cradle::Simulate(s, 1, &result, &error)) std::abort();
  return result;
}

// The percentiles of `values` as the state's counters, named prefix, p50..max, unit.
void Percentiles(std::vector<double> values, const std::string& prefix, benchmark::State* state,
                 const std::string& unit = "_us") {
  if (values.empty()) return;
  std::sort(values.begin(), values.end());
  auto percentile = [&](double p) {
    const auto index = static_cast<std::size_t>(p * static_cast<double>(values.size()));
    return values[std::min(values.size() - 1, index)];
  };
  state->counters[prefix + "p50" + unit] = percentile(0.50);
  state->counters[prefix + "p90" + unit] = percentile(0.90);
  state->counters[prefix + "p99" + unit] = percentile(0.99);
  state->counters[prefix + "max" + unit] = values.back();
}

// The newest estimate's distance from `reference`'s: its worst column, in
// sigmas of the reference.
double WorstColumnSigmas(const cradle::SampleEstimate& x, const cradle::SampleEstimate& reference) {
  double worst = 0.0;
  for (int c = 0; c < cradle::kNumStateColumns; ++c) {
    if (reference.row.std[c] <= 0.0) continue;
    worst = std::max(worst, std::abs(x.row.value[c] - reference.row.value[c]) / reference.row.std[c]);
  }
  return worst;
}

// The thread's CPU time (us): what another process takes of the machine
// does not count.
double ThreadMicros() {
  timespec now;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) * 1e6 + static_cast<double>(now.tv_nsec) * 1e-3;
}

// kReplays replays of the same stream, each by a fresh estimator: per
// update the least time of the replays (the update's own cost; what other
// processes took from it in one replay does not recur in all).
constexpr int kReplays = 5;
constexpr int kTimedUpdates = 2000;

void BM_OnlineUpdate(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  const double rate_hz = static_cast<double>(state.range(1));
  const bool incremental = state.range(2) != 0;
  static const cradle::SimulationResult slow = Stream(100.0, 60.0);
  static const cradle::SimulationResult fast = Stream(1000.0, 6.0);
  const cradle::SimulationResult& sim = rate_hz < 500.0 ? slow : fast;
  const cradle::Model model = cradle::benchmarks::SubstituteScenario(1.0, rate_hz, 0.0087).model;
  cradle::EstimatorOptions options;
  options.window.size = window;
  options.window.incremental = incremental;
  // The reference of the incremental update: the window re-solved to
  // convergence at every update.
  cradle::EstimatorOptions converged = options;
  converged.window.incremental = false;
  converged.window.max_iterations_per_update = 20;
  const std::size_t warm_up = static_cast<std::size_t>(window) + 200;
  if (warm_up + kTimedUpdates > sim.log.samples.size()) {
    state.SkipWithError("stream too short");
    return;
  }
  std::vector<double> micros(kTimedUpdates, 1e300), sigmas;
  int incremental_updates = 0, depth_limited = 0;
  for (auto _ : state) {
    for (int replay = 0; replay < kReplays; ++replay) {
      cradle::WindowEstimator estimator(model, options), reference(model, converged);
      const bool compare = incremental && replay == 0;
      std::string error;
      for (std::size_t k = 0; k < warm_up; ++k) {
        if (!estimator.Update(sim.log.samples[k], &error)) std::abort();
        if (compare && !reference.Update(sim.log.samples[k], &error)) std::abort();
      }
      for (int i = 0; i < kTimedUpdates; ++i) {
        const cradle::TactileSample& sample = sim.log.samples[warm_up + i];
        const double start = ThreadMicros();
        if (!estimator.Update(sample, &error)) std::abort();
        cradle::SampleEstimate newest;
        estimator.CalculateEstimate(&newest);
        benchmark::DoNotOptimize(newest.row);
        micros[i] = std::min(micros[i], ThreadMicros() - start);
        if (replay > 0) continue;
        incremental_updates += estimator.summary().incremental ? 1 : 0;
        depth_limited += estimator.summary().depth_limited ? 1 : 0;
        if (!compare) continue;
        if (!reference.Update(sample, &error)) std::abort();
        cradle::SampleEstimate best;
        reference.CalculateEstimate(&best);
        sigmas.push_back(WorstColumnSigmas(newest, best));
      }
    }
    double total = 0.0;
    for (const double us : micros) total += us;
    state.SetIterationTime(total * 1e-6);
  }
  Percentiles(micros, "", &state);
  const double updates = static_cast<double>(kTimedUpdates);
  state.counters["incremental_share"] = incremental_updates / updates;
  state.counters["depth_limited_share"] = depth_limited / updates;
  if (!sigmas.empty()) {
    Percentiles(sigmas, "vs_converged_", &state, "_sigma");
  }
}

void BM_OnlineForcesAndSlip(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  const double rate_hz = static_cast<double>(state.range(1));
  static const cradle::SimulationResult slow = Stream(100.0, 60.0);
  static const cradle::SimulationResult fast = Stream(1000.0, 6.0);
  const cradle::SimulationResult& sim = rate_hz < 500.0 ? slow : fast;
  cradle::Model model = cradle::benchmarks::SubstituteScenario(1.0, rate_hz, 0.0087).model;
  // data/slipping.yaml's object.
  model.has_object = true;
  model.object.link_masses_kg = Eigen::Vector2d(1.0, 1.0);
  model.object.friction_coefficients = Eigen::Vector2d(0.8, 0.8);
  model.object.link_masses_std_kg = Eigen::Vector2d(0.02, 0.02);
  cradle::EstimatorOptions options;
  options.window.size = window;
  cradle::WindowEstimator estimator(model, options);
  cradle::SlipEventDetector detector(cradle::SlipEventOptionsFor(model));
  std::string error;
  std::size_t next = 0;
  for (; next < static_cast<std::size_t>(window) + 200; ++next) {
    if (!estimator.Update(sim.log.samples[next], &error)) std::abort();
  }
  std::vector<double> micros, update_micros;
  cradle::SlipDetectorUpdate update;
  for (auto _ : state) {
    if (next == sim.log.samples.size()) {
      state.SkipWithError("stream exhausted");
      break;
    }
    const auto start = std::chrono::steady_clock::now();
    if (!estimator.Update(sim.log.samples[next++], &error)) std::abort();
    cradle::SampleEstimate newest;
    estimator.CalculateEstimate(&newest);
    const auto middle = std::chrono::steady_clock::now();
    const cradle::ForceRow forces =
        cradle::ComputeForceRow(model, newest.t, newest.state, newest.covariance);
    benchmark::DoNotOptimize(forces.estimate.slip_probability);
    if (!detector.Add(cradle::SlipSamplesFromStateRows({newest.row}, true).front(), &update,
                      &error)) {
      std::abort();
    }
    benchmark::DoNotOptimize(update.probability);
    const auto stop = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(stop - middle).count();
    micros.push_back(us);
    update_micros.push_back(std::chrono::duration<double, std::micro>(middle - start).count());
    state.SetIterationTime(us * 1e-6);
  }
  Percentiles(micros, "", &state);
  Percentiles(update_micros, "update_", &state);
}

BENCHMARK(BM_OnlineForcesAndSlip)
    ->Args({50, 100})
    ->Args({50, 1000})
    ->ArgNames({"window", "rate_hz"})
    ->UseManualTime()
    ->Iterations(2000)
    ->Unit(benchmark::kMicrosecond);

// BM_PersonOnlineUpdate: the bundled person (data/person.yaml at 1 kHz,
// Gaussian noise) online through EstimateChainOnlineStream (person = 1),
// against its contacted part alone, the paper's object on the same
// readings through EstimateOnlineStream (person = 0): per row the thread
// CPU time from the sample handed over to its row received, so both carry
// the same stream machinery; the person's adds its joints and hanging
// links. 2000 rows after window + 200, the least of 5 replays per row.
void BM_PersonOnlineUpdate(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  const bool person = state.range(1) != 0;
  static const cradle::Scenario scenario = [] {
    cradle::Scenario s;
    std::string error;
    if (!cradle::LoadScenario(std::string(CRADLE_SOURCE_DIR) + "/data/person.yaml", &s, &error)) {
      std::abort();
    }
    s.duration = 3.0;
    for (cradle::SensorTiming& sensor : s.chain.sensors) sensor.rate_hz = 1000.0;
    s.noise.outlier_fraction = 0.0;
    s.noise.dropout_fraction = 0.0;
    return s;
  }();
  static const cradle::ChainSimulationResult sim = [] {
    cradle::ChainSimulationResult result;
    std::string error;
    if (!cradle::SimulateChain(scenario, 1, &result, &error)) std::abort();
    return result;
  }();
  // The thigh and the torso as the paper's object (arm 2's offset, their
  // lengths, one radius).
  cradle::Model pair = scenario.model;
  pair.chain = cradle::ModelChain();
  pair.has_object = false;
  pair.arm_radius = scenario.model.chain.contacts[0].radius;
  pair.arm_offset = scenario.model.chain.contacts[1].offset;
  pair.link_lengths = Eigen::Vector2d(scenario.model.chain.link_lengths[1],
                                      scenario.model.chain.link_lengths[2]);
  cradle::EstimatorOptions options;
  options.window.size = window;
  const std::size_t first = static_cast<std::size_t>(window) + 200, rows = 2000;
  std::vector<double> least(rows, 1e300);
  for (auto _ : state) {
    for (int replay = 0; replay < 5; ++replay) {
      std::size_t next = 0, received = 0;
      double handed = 0.0;
      const cradle::SampleSource source = [&](cradle::TactileSample* sample, bool* end,
                                              std::string*) {
        *end = next == first + rows;
        if (*end) return true;
        sample->t = sim.t[next];
        sample->theta1 = sim.theta[next][0];
        sample->theta2 = sim.theta[next][1];
        ++next;
        handed = ThreadMicros();
        return true;
      };
      const auto received_row = [&]() {
        const double us = ThreadMicros() - handed;
        if (received >= first) least[received - first] = std::min(least[received - first], us);
        ++received;
        return true;
      };
      std::string error;
      cradle::LogEstimationReport report;
      const bool ok =
          person ? cradle::EstimateChainOnlineStream(
                       scenario.model, options, source,
                       [&](const cradle::ChainStateRow&, std::string*) { return received_row(); },
                       nullptr, &report, &error)
                 : cradle::EstimateOnlineStream(
                       pair, options, source,
                       [&](const cradle::StateRow&, std::string*) { return received_row(); },
                       &report, &error);
      if (!ok) {
        state.SkipWithError(error.c_str());
        return;
      }
    }
  }
  double total = 0.0;
  for (double us : least) total += us;
  state.SetIterationTime(total * 1e-6);
  Percentiles(least, "", &state);
}

BENCHMARK(BM_PersonOnlineUpdate)
    ->Args({50, 0})
    ->Args({50, 1})
    ->ArgNames({"window", "person"})
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMicrosecond);

void Arguments(benchmark::internal::Benchmark* b) {
  for (int rate : {100, 1000}) {
    for (int window : {10, 25, 50, 100, 200, 400}) {
      for (int incremental : {1, 0}) b->Args({window, rate, incremental});
    }
  }
}

BENCHMARK(BM_OnlineUpdate)
    ->Apply(Arguments)
    ->ArgNames({"window", "rate_hz", "incremental"})
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

// Google Benchmark's main, with the commit in the JSON's context (for
// benchmarks/latency_table.py).
int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("cradle_commit", cradle::benchmarks::SourceCommit());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
