// Throughput and peak memory of each estimation mode against log length,
// the online mode end to end (CSV in, CSV out) against real time, and the
// CSV I/O (reading a log, writing a state file, direct end to end) in rows/s.
//
//   build/benchmarks/cradle_throughput_benchmark [--max-rows N] [--out DIR]
//
// Each measurement runs in a child process of its own, so that its peak
// resident memory (getrusage) is its own. Logs are the rocking motion of the
// bundled sample at 100 Hz (1 kHz for the end-to-end run), simulated in the
// child; the peak memory includes the simulated log and truth.
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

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
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"

#ifndef CRADLE_BUILD_TYPE
#define CRADLE_BUILD_TYPE "unknown"
#endif

namespace {

using Clock = std::chrono::steady_clock;

cradle::Scenario Rocking(double duration, double rate_hz) {
  cradle::Scenario s = cradle::benchmarks::RockingScenario(duration, rate_hz, 0.01745);
  s.noise.outlier_fraction = 0.02;
  s.noise.dropout_fraction = 0.1;
  return s;
}

struct Measurement {
  double seconds = 0.0;
  double peak_mb = 0.0;
  double l_rmse_mm = 0.0;  // NaN: not measured
  bool ok = false;
};

// Set by a child's work: the RMSE of l1, l2 against the truth (mm).
double child_l_rmse_mm = std::nan("");

double LinkRmseMm(const cradle::StateTrajectory& truth, const cradle::StateTrajectory& estimate) {
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < truth.rows.size() && k < estimate.rows.size(); ++k) {
    for (const int c : {cradle::StateColumn::kL1, cradle::StateColumn::kL2}) {
      const double e = estimate.rows[k].value[c] - truth.rows[k].value[c];
      sum += e * e;
      ++count;
    }
  }
  return count > 0 ? 1e3 * std::sqrt(sum / static_cast<double>(count)) : std::nan("");
}

// Runs `work` in a child; it returns the seconds to report (or < 0 on error).
template <typename Work>
Measurement InChild(Work work) {
  int pipe_fd[2];
  if (::pipe(pipe_fd) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipe_fd[0]);
    const double seconds = work();
    struct rusage usage;
    ::getrusage(RUSAGE_SELF, &usage);
    const double result[3] = {seconds, static_cast<double>(usage.ru_maxrss) / 1024.0,
                              child_l_rmse_mm};
    const ssize_t written = ::write(pipe_fd[1], result, sizeof(result));
    ::_exit(written == static_cast<ssize_t>(sizeof(result)) ? 0 : 1);
  }
  ::close(pipe_fd[1]);
  double result[3] = {-1.0, 0.0, 0.0};
  const ssize_t got = ::read(pipe_fd[0], result, sizeof(result));
  ::close(pipe_fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  Measurement m;
  m.ok = got == static_cast<ssize_t>(sizeof(result)) && WIFEXITED(status) &&
         WEXITSTATUS(status) == 0 && result[0] >= 0.0;
  m.seconds = result[0];
  m.peak_mb = result[1];
  m.l_rmse_mm = result[2];
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  // The heap as the CLI sets it (cradle_main.cc): freed segments' memory
  // kept for the next segment instead of faulted in again.
  ::mallopt(M_TRIM_THRESHOLD, 256 << 20);
  ::mallopt(M_TOP_PAD, 64 << 20);
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  long max_rows = 1000000;
  std::string out_dir = "benchmarks/results";
  std::string command = argv[0];
  for (int i = 1; i < argc; ++i) {
    command += std::string(" ") + argv[i];
    if (std::strcmp(argv[i], "--max-rows") == 0 && i + 1 < argc) {
      max_rows = std::atol(argv[++i]);
      command += std::string(" ") + argv[i];
    } else if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out_dir = argv[++i];
      command += std::string(" ") + argv[i];
    } else {
      std::fprintf(stderr, "usage: %s [--max-rows N] [--out DIR]\n", argv[0]);
      return 2;
    }
  }
  std::ostringstream table;
  table << "| mode | rows | seconds | rows/s | peak memory (MB) | l RMSE (mm) |\n"
           "| --- | --- | --- | --- | --- | --- |\n";
  struct Case {
    cradle::EstimationMode mode;
    long max_rows;  // the window modes cost ~0.2 ms a row: keep them to 1e5
  };
  const std::vector<Case> cases = {{cradle::EstimationMode::kDirect, 1000000},
                                   {cradle::EstimationMode::kBatch, 1000000},
                                   {cradle::EstimationMode::kFixedLag, 100000},
                                   {cradle::EstimationMode::kOnline, 100000}};
  for (const Case& c : cases) {
    for (long rows = 1000; rows <= std::min(c.max_rows, max_rows); rows *= 10) {
      const Measurement m = InChild([&]() -> double {
        const cradle::Scenario scenario = Rocking(static_cast<double>(rows - 1) / 100.0, 100.0);
        cradle::SimulationResult sim;
        std::string error;
        if (!cradle::Simulate(scenario, 1, &sim, &error)) return -1.0;
        cradle::StateTrajectory estimate;
        cradle::LogEstimationReport report;
        const auto start = Clock::now();
        if (!cradle::EstimateLog(scenario.model, sim.log, c.mode, cradle::EstimatorOptions(),
                                 &estimate, &report, &error)) {
          return -1.0;
        }
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        child_l_rmse_mm = LinkRmseMm(sim.truth, estimate);
        return seconds;
      });
      char line[200];
      if (m.ok) {
        std::snprintf(line, sizeof(line), "| %s | %ld | %.3f | %.3g | %.0f | %.2f |\n",
                      cradle::EstimationModeName(c.mode), rows, m.seconds,
                      static_cast<double>(rows) / m.seconds, m.peak_mb, m.l_rmse_mm);
      } else {
        std::snprintf(line, sizeof(line), "| %s | %ld | failed | - | - | - |\n",
                      cradle::EstimationModeName(c.mode), rows);
      }
      table << line;
      std::fprintf(stderr, "%s", line);
    }
  }
  // Online end to end on a 1 kHz log: read the CSV, estimate, write the CSV.
  const double duration_s = 20.0;
  const std::string dir = std::filesystem::temp_directory_path().string() +
                          "/cradle_throughput_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const cradle::Scenario fast = Rocking(duration_s, 1000.0);
  cradle::SimulationResult sim;
  std::string error;
  if (!cradle::Simulate(fast, 1, &sim, &error) ||
      !cradle::WriteTactileLog(dir + "/log.csv", sim.log, &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  // One mode end to end in a child: read the CSV, estimate, write the CSV.
  const auto end_to_end = [&](cradle::EstimationMode mode) {
    return InChild([&]() -> double {
      const auto start = Clock::now();
      cradle::TactileLog log;
      cradle::StateTrajectory estimate;
      cradle::LogEstimationReport report;
      std::string child_error;
      if (!cradle::ReadTactileLog(dir + "/log.csv", &log, &child_error) ||
          !cradle::EstimateLog(fast.model, log, mode, cradle::EstimatorOptions(), &estimate,
                               &report, &child_error) ||
          !cradle::WriteStateFile(dir + "/estimate.csv", estimate, &child_error)) {
        return -1.0;
      }
      return std::chrono::duration<double>(Clock::now() - start).count();
    });
  };
  const Measurement e2e = end_to_end(cradle::EstimationMode::kOnline);
  const Measurement batch_e2e = end_to_end(cradle::EstimationMode::kBatch);
  // CSV I/O on the same log: reading the tactile log, writing a state file
  // (the direct estimate: 30 numbers a row), and direct end to end.
  const auto seconds_since = [](Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  const Measurement read_log = InChild([&]() -> double {
    cradle::TactileLog log;
    std::string child_error;
    const auto start = Clock::now();
    if (!cradle::ReadTactileLog(dir + "/log.csv", &log, &child_error)) return -1.0;
    return seconds_since(start);
  });
  const Measurement write_state = InChild([&]() -> double {
    cradle::StateTrajectory estimate;
    cradle::LogEstimationReport report;
    std::string child_error;
    if (!cradle::EstimateLog(fast.model, sim.log, cradle::EstimationMode::kDirect,
                             cradle::EstimatorOptions(), &estimate, &report, &child_error)) {
      return -1.0;
    }
    const auto start = Clock::now();
    if (!cradle::WriteStateFile(dir + "/direct.csv", estimate, &child_error)) return -1.0;
    return seconds_since(start);
  });
  const Measurement direct_e2e = end_to_end(cradle::EstimationMode::kDirect);
  std::filesystem::remove_all(dir);
  const double io_rows = static_cast<double>(sim.log.samples.size());
  const auto rate = [&](const Measurement& m) { return m.ok ? io_rows / m.seconds : 0.0; };
  char io_line[400];
  std::snprintf(io_line, sizeof(io_line),
                "CSV I/O on the same %zu rows: reading the tactile log %.3f s (%.3g rows/s), "
                "writing the direct estimate's state file (30 numbers a row, synced) %.3f s "
                "(%.3g rows/s); direct end to end (CSV in, CSV out) %.3f s (%.3g rows/s).\n",
                sim.log.samples.size(), read_log.seconds, rate(read_log), write_state.seconds,
                rate(write_state), direct_e2e.seconds, rate(direct_e2e));
  std::fprintf(stderr, "%s", io_line);
  char e2e_line[512];
  std::snprintf(e2e_line, sizeof(e2e_line),
                "End to end (CSV in, CSV out), %.0f s of 1 kHz data (%zu rows): online %.2f s, "
                "%.1f x faster than real time, peak memory %.0f MB; batch %.2f s, %.1f x, "
                "peak memory %.0f MB.\n",
                duration_s, sim.log.samples.size(), e2e.seconds, duration_s / e2e.seconds,
                e2e.peak_mb, batch_e2e.seconds, duration_s / batch_e2e.seconds,
                batch_e2e.peak_mb);
  std::ostringstream header;
  header << "Machine: " << cradle::benchmarks::MachineDescription() << "\n\nCommit: "
         << cradle::benchmarks::SourceCommit() << "\n\nBuild type: " << CRADLE_BUILD_TYPE
         << "\n\nCommand: `" << command << "`\n\n";
  std::printf("%s%s\n%s\n%s", header.str().c_str(), table.str().c_str(), e2e_line, io_line);
  std::filesystem::create_directories(out_dir);
  std::ofstream(out_dir + "/throughput.md")
      << "# Throughput benchmark\n\n" << header.str() << table.str() << "\n" << e2e_line
      << "\n" << io_line;
  return 0;
}
