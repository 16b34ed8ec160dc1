// Internal: the direct estimate with the size of its pieces (the rows one
// thread solves at a time) given, so that tests can check that any piece
// size gives the one-piece result.
#ifndef CRADLE_SRC_DIRECT_ESTIMATOR_INTERNAL_H_
#define CRADLE_SRC_DIRECT_ESTIMATOR_INTERNAL_H_

#include <cstddef>
#include <string>

#include "cradle/direct_estimator.h"

namespace cradle {
namespace internal {

bool EstimateDirect(const Model& model, const TactileLog& log, int threads,
                    std::size_t rows_per_piece, StateTrajectory* estimate, std::string* error,
                    const RowStateObserver& observer = RowStateObserver());

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_DIRECT_ESTIMATOR_INTERNAL_H_
