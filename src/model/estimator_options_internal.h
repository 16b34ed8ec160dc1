// Internal: the check of the estimator options' ranges, with the key each
// problem concerns, for the model file's parser to name the key's line.
#ifndef CRADLE_SRC_ESTIMATOR_OPTIONS_INTERNAL_H_
#define CRADLE_SRC_ESTIMATOR_OPTIONS_INTERNAL_H_

#include <string>

#include "cradle/estimator_options.h"

namespace cradle {
namespace internal {

// The first value out of range (EstimatorOptions::IsValid): true with the
// problem and the key it concerns, dotted as in the file
// ("estimator.huber_width"); false when every value is in range.
bool FindEstimatorOptionsProblem(const EstimatorOptions& options, std::string* key,
                                 std::string* problem);

// An IsValid from such a function: true, or false with the problem.
template <typename Value, typename FindProblem>
bool HasNoProblem(const Value& value, FindProblem find_problem, std::string* error) {
  std::string key, problem;
  if (!find_problem(value, &key, &problem)) return true;
  if (error != nullptr) *error = problem;
  return false;
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ESTIMATOR_OPTIONS_INTERNAL_H_
