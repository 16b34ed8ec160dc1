// The README's online-API example as a program of its own:
//   cradle_consumer MODEL LOG OUT [EXPECTED]
// streams LOG through a WindowEstimator, writes each row's newest-sample
// estimate to OUT and, given EXPECTED (the tool's `--mode online` output),
// fails unless every number equals it exactly.
#include <cmath>
#include <cstdio>
#include <string>

#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "cradle/version.h"
#include "cradle/window_estimator.h"

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "cradle_consumer: %s\n", message.c_str());
  return 1;
}

bool Same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) return Fail("usage: cradle_consumer MODEL LOG OUT [EXPECTED]");
  static_assert(CRADLE_VERSION_MAJOR >= 0 && CRADLE_VERSION_MINOR >= 0, "version.h");

  cradle::Model model;
  std::string error;
  cradle::EstimatorOptions options;
  if (!cradle::LoadModel(argv[1], &model, &options, &error)) return Fail(error);
  cradle::TactileLog stream;
  if (!cradle::ReadTactileLog(argv[2], &stream, &error)) return Fail(error);

  cradle::WindowEstimator estimator(model, options);
  cradle::StateTrajectory online;
  online.has_std = true;
  online.has_flags = true;
  for (const cradle::TactileSample& sample : stream.samples) {
    if (!estimator.Update(sample, &error)) return Fail("rejected sample: " + error);
    cradle::SampleEstimate newest;  // causal
    if (!estimator.CalculateEstimate(&newest)) return Fail("no newest estimate");
    cradle::SampleEstimate older;   // smoothed, the oldest sample in the window
    if (!estimator.CalculateEstimate(0, &older)) return Fail("no smoothed estimate");
    online.rows.push_back(newest.row);
  }
  if (!cradle::WriteStateFile(argv[3], online, &error)) return Fail(error);

  if (argc == 5) {
    cradle::StateTrajectory expected;
    if (!cradle::ReadStateFile(argv[4], &expected, &error)) return Fail(error);
    if (expected.rows.size() != online.rows.size() || !expected.has_std || !expected.has_flags) {
      return Fail(std::string(argv[4]) + ": not an estimate with " +
                  std::to_string(online.rows.size()) + " rows");
    }
    for (std::size_t k = 0; k < online.rows.size(); ++k) {
      const cradle::StateRow& a = online.rows[k];
      const cradle::StateRow& b = expected.rows[k];
      bool same = Same(a.t, b.t) && a.flags == b.flags;
      for (int c = 0; c < cradle::kNumStateColumns; ++c) {
        same = same && Same(a.value[c], b.value[c]) && Same(a.std[c], b.std[c]);
      }
      if (!same) {
        return Fail("row " + std::to_string(k) + " (t = " + std::to_string(a.t) +
                    ") differs from " + argv[4]);
      }
    }
  }
  std::printf("cradle %s: %zu online rows written to %s%s\n", CRADLE_VERSION_STRING,
              online.rows.size(), argv[3], argc == 5 ? ", equal to the tool's" : "");
  return 0;
}
