// Latency of one online update (WindowEstimator::Update, then the newest
// estimate with its covariance) for several window sizes, on simulated
// 100 Hz and 1 kHz logs, side by side: the incremental update (the default)
// and the full re-solve of the window (estimator.window.incremental: false).
// Besides Google Benchmark's mean, each case reports the distribution of
// single-update times: p50, p90, p99 and max (us), and the share of updates
// the incremental path took (the others fell back to a full solve).
// BM_OnlineForcesAndSlip: what `cradle estimate --mode online --forces
// --events` adds to each update: the row's contact forces with their
// covariance (ComputeForceRow) and the slip detector fed the row; its
// timings are of that part alone, the update's own beside them
// (update_p50_us).
//
//   build/benchmarks/cradle_online_benchmark
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "benchmark_util.h"
#include "cradle/force_file.h"
#include "cradle/simulator.h"
#include "cradle/slip_events.h"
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
  cradle::WindowEstimator estimator(model, options);
  std::string error;
  // Warm up: fill the window and let the motion prior settle.
  std::size_t next = 0;
  for (; next < static_cast<std::size_t>(window) + 200; ++next) {
    if (!estimator.Update(sim.log.samples[next], &error)) std::abort();
  }
  std::vector<double> micros;
  int incremental_updates = 0;
  for (auto _ : state) {
    if (next == sim.log.samples.size()) {
      state.SkipWithError("stream exhausted");
      break;
    }
    const auto start = std::chrono::steady_clock::now();
    if (!estimator.Update(sim.log.samples[next++], &error)) std::abort();
    cradle::SampleEstimate newest;
    estimator.CalculateEstimate(&newest);
    benchmark::DoNotOptimize(newest.row);
    incremental_updates += estimator.summary().incremental ? 1 : 0;
    const auto stop = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(stop - start).count();
    micros.push_back(us);
    state.SetIterationTime(us * 1e-6);
  }
  if (micros.empty()) return;
  std::sort(micros.begin(), micros.end());
  auto percentile = [&](double p) {
    const auto index = static_cast<std::size_t>(p * static_cast<double>(micros.size()));
    return micros[std::min(micros.size() - 1, index)];
  };
  state.counters["p50_us"] = percentile(0.50);
  state.counters["p90_us"] = percentile(0.90);
  state.counters["p99_us"] = percentile(0.99);
  state.counters["max_us"] = micros.back();
  state.counters["incremental_share"] =
      static_cast<double>(incremental_updates) / static_cast<double>(micros.size());
}

// The percentiles of `micros` as the state's counters, with `prefix`.
void Percentiles(std::vector<double> micros, const std::string& prefix,
                 benchmark::State* state) {
  if (micros.empty()) return;
  std::sort(micros.begin(), micros.end());
  auto percentile = [&](double p) {
    const auto index = static_cast<std::size_t>(p * static_cast<double>(micros.size()));
    return micros[std::min(micros.size() - 1, index)];
  };
  state->counters[prefix + "p50_us"] = percentile(0.50);
  state->counters[prefix + "p90_us"] = percentile(0.90);
  state->counters[prefix + "p99_us"] = percentile(0.99);
  state->counters[prefix + "max_us"] = micros.back();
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

void Arguments(benchmark::internal::Benchmark* b) {
  for (int rate : {100, 1000}) {
    for (int window : {10, 25, 50, 100, 200}) {
      for (int incremental : {1, 0}) b->Args({window, rate, incremental});
    }
  }
}

BENCHMARK(BM_OnlineUpdate)
    ->Apply(Arguments)
    ->ArgNames({"window", "rate_hz", "incremental"})
    ->UseManualTime()
    ->Iterations(2000)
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
