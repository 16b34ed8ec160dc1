// Soak: one hour of 1 kHz data streamed through the online API. Reports,
// per minute of data, the resident memory, the p50/p99 update latency and the
// RMSE of l; then the first against the last minute.
//
//   build/benchmarks/cradle_soak_benchmark [--minutes N] [--window N] [--out DIR]
//
// The motion (the bundled sample's rocking) repeats every 60 s, so each
// minute is simulated anew with its own noise seed and shifted in time.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "benchmark_util.h"
#include "cradle/simulator.h"
#include "cradle/window_estimator.h"

#ifndef CRADLE_BUILD_TYPE
#define CRADLE_BUILD_TYPE "unknown"
#endif

namespace {

double ResidentMegabytes() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  statm >> pages_total >> pages_resident;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6;
}

cradle::Scenario Minute() {
  // One period of the rocking motion: the next minute starts at 60 s.
  cradle::Scenario s = cradle::benchmarks::RockingScenario(60.0 - 0.001, 1000.0, 0.01745);
  s.noise.outlier_fraction = 0.01;
  s.noise.dropout_fraction = 0.05;
  return s;
}

struct MinuteStats {
  double p50_us, p99_us, rss_mb, rmse_l_mm;
};

}  // namespace

int main(int argc, char** argv) {
  int minutes = 60, window = 25;
  std::string out_dir = "benchmarks/results";
  std::string command = argv[0];
  for (int i = 1; i + 1 < argc; i += 2) {
    command += std::string(" ") + argv[i] + " " + argv[i + 1];
    if (std::strcmp(argv[i], "--minutes") == 0) {
      minutes = std::max(2, std::atoi(argv[i + 1]));
    } else if (std::strcmp(argv[i], "--window") == 0) {
      window = std::max(2, std::atoi(argv[i + 1]));
    } else if (std::strcmp(argv[i], "--out") == 0) {
      out_dir = argv[i + 1];
    }
  }
  const cradle::Scenario scenario = Minute();
  cradle::EstimatorOptions options;
  options.window.size = window;
  cradle::WindowEstimator estimator(scenario.model, options);
  std::vector<MinuteStats> stats;
  std::string error;
  for (int minute = 0; minute < minutes; ++minute) {
    cradle::SimulationResult sim;
    if (!cradle::Simulate(scenario, static_cast<unsigned long long>(minute + 1), &sim, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    std::vector<double> micros;
    micros.reserve(sim.log.samples.size());
    double sum_squared = 0.0;
    int count = 0;
    for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
      cradle::TactileSample sample = sim.log.samples[k];
      sample.t += 60.0 * minute;
      const auto start = std::chrono::steady_clock::now();
      if (!estimator.Update(sample, &error)) {
        std::fprintf(stderr, "minute %d row %zu: %s\n", minute, k, error.c_str());
        return 1;
      }
      cradle::SampleEstimate newest;
      estimator.CalculateEstimate(&newest);
      micros.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
              .count());
      for (int c : {cradle::StateColumn::kL1, cradle::StateColumn::kL2}) {
        const double e = newest.row.value[c] - sim.truth.rows[k].value[c];
        sum_squared += e * e;
        ++count;
      }
    }
    std::sort(micros.begin(), micros.end());
    stats.push_back({micros[micros.size() / 2], micros[micros.size() * 99 / 100],
                     ResidentMegabytes(), 1e3 * std::sqrt(sum_squared / count)});
    std::fprintf(stderr, "minute %d: p50 %.0f us, p99 %.0f us, RSS %.1f MB, l RMSE %.2f mm\n",
                 minute + 1, stats.back().p50_us, stats.back().p99_us, stats.back().rss_mb,
                 stats.back().rmse_l_mm);
  }
  std::ostringstream report;
  report << "Machine: " << cradle::benchmarks::MachineDescription() << "; commit: "
         << cradle::benchmarks::SourceCommit() << "; build type: "
         << CRADLE_BUILD_TYPE << "\n\nCommand: `" << command << "` (" << minutes
         << " minutes of 1 kHz data, window " << window << ")\n\n"
         << "| minute | p50 (µs) | p99 (µs) | resident memory (MB) | l RMSE (mm) |\n"
         << "| --- | --- | --- | --- | --- |\n";
  for (std::size_t m = 0; m < stats.size(); ++m) {
    if (m > 1 && m + 2 < stats.size() && m % 10 != 9) continue;  // first, every 10th, last
    char line[128];
    std::snprintf(line, sizeof(line), "| %zu | %.0f | %.0f | %.1f | %.2f |\n", m + 1,
                  stats[m].p50_us, stats[m].p99_us, stats[m].rss_mb, stats[m].rmse_l_mm);
    report << line;
  }
  double max_rss_after_warmup = 0.0;
  for (std::size_t m = 1; m < stats.size(); ++m) {
    max_rss_after_warmup = std::max(max_rss_after_warmup, stats[m].rss_mb - stats[1].rss_mb);
  }
  char summary[256];
  std::snprintf(summary, sizeof(summary),
                "\nResident memory grew by at most %.1f MB after the first two minutes.\n",
                max_rss_after_warmup);
  report << summary;
  std::printf("%s", report.str().c_str());
  std::filesystem::create_directories(out_dir);
  std::ofstream(out_dir + "/soak.md") << "# Soak benchmark\n\n" << report.str();
  return 0;
}
