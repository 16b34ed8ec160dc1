// cradle::tools from the package: an estimate against the truth,
//   cradle_consumer_evaluate TRUTH ESTIMATE
// prints the table `cradle evaluate --truth TRUTH --estimate ESTIMATE` prints.
#include <cstdio>
#include <string>

#include "cradle/evaluation.h"
#include "cradle/state_file.h"

int main(int argc, char** argv) {
  std::string error;
  cradle::StateTrajectory truth, estimate;
  cradle::EvaluationReport report;
  if (argc != 3) {
    error = "usage: cradle_consumer_evaluate TRUTH ESTIMATE";
  } else if (cradle::ReadStateFile(argv[1], &truth, &error) &&
             cradle::ReadStateFile(argv[2], &estimate, &error) &&
             cradle::Evaluate(truth, estimate, &report, &error)) {
    std::fputs(report.Table().c_str(), stdout);
    return 0;
  }
  std::fprintf(stderr, "cradle_consumer_evaluate: %s\n", error.c_str());
  return 1;
}
