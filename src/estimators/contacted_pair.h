// Internal: the paper's object an object of N links' contacted part is
// (the layouts the window estimators take, chain_log_estimator.cc), for the
// estimators and the benchmarks' references.
#ifndef CRADLE_SRC_ESTIMATORS_CONTACTED_PAIR_H_
#define CRADLE_SRC_ESTIMATORS_CONTACTED_PAIR_H_

#include <string>

#include "cradle/model.h"

namespace cradle {
namespace internal {

// `model`'s two adjacent contacted links as the paper's object (arm 1 at
// the origin, arm 2 at contact 2's offset, one radius, their link lengths,
// no object section); false with why not, naming the line of `contacts:`.
bool ContactedPairModel(const Model& model, Model* pair, std::string* why);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ESTIMATORS_CONTACTED_PAIR_H_
