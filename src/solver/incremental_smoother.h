// Internal: the incremental update of a chain's solution after a sample is
// appended (iSAM2's fluid relinearization on a chain). The chain keeps, per
// sample, its linearization point (sample.x) and its linearized unary terms,
// and the forward factorization of the normal equations (the algebra of a
// Kalman filter in information form):
//
//   extend   the new sample's unary terms and its pair with the previous
//            one; forward elimination from the first changed block
//   repeat up to max_iterations:
//     back-substitute the pending steps of the samples checked
//     relinearize each checked sample whose pending step exceeds
//       relinearize_threshold sigmas (of the newest sample) in theta,
//       theta_dot, l or l_dot, and rerun forward elimination from it
//
// The newest samples are checked at every update, all of them (or the
// newest max_relinearized_depth) every relinearize_skip-th (GTSAM's
// ISAM2Params relinearizeThreshold and relinearizeSkip). The estimate is
// the linearization point plus the pending step (EstimateWithPendingStep). Where the update leaves the
// region it is built for (a length near a link end, the singular
// configuration), it hands over to the full solve (gauss_newton.h).
#ifndef CRADLE_SRC_INCREMENTAL_SMOOTHER_H_
#define CRADLE_SRC_INCREMENTAL_SMOOTHER_H_

#include <cstddef>
#include <string>

#include "cradle/model.h"
#include "solver/chain_problem.h"
#include "solver/chain_solution.h"
#include "solver/update_transaction.h"

namespace cradle {
namespace internal {

struct IncrementalSettings {
  int max_iterations = 2;
  double relinearize_threshold = 0.05;  // sigmas of the newest sample
  int relinearize_skip = 10;            // updates
  // The newest samples an update may relinearize (0: all). Relinearizing
  // the sample j from the newest reruns forward elimination over j + 1
  // blocks: this bounds one update's work whatever the window. Older
  // samples keep their linearization point (their steps stay exact for it).
  int max_relinearized_depth = 0;
};

enum class IncrementalOutcome {
  kSolved,
  kFailed,          // a factorization failed
  kNeedsFullSolve,  // outside the region the incremental update is built for
};

// Whether `solution` can be extended by the newest sample of `problem`: it
// factorizes every sample but the newest, from current unary terms, with
// every sample inside the incremental region.
bool CanUpdateIncrementally(const ChainProblem& problem, const ChainSolution& solution);

// The incremental update (see above), from a solution CanUpdateIncrementally
// accepts, with `undo` open for it (BeginIncremental). On kSolved the
// solution is that of the samples' linearization points with their pending
// steps; otherwise the caller rolls `undo` back.
IncrementalOutcome UpdateIncrementally(const IncrementalSettings& settings, ChainProblem* problem,
                                       ChainSolution* solution, UpdateTransaction* undo,
                                       ChainSolveResult* result, std::string* error);

// Whether an estimate x of sample s is where the incremental update may
// linearize: away from the link ends (the active set) and from the singular
// configuration (strongly nonlinear: there the checked steps of the full
// solve keep the estimate in its basin).
bool InIncrementalRegion(const Model& model, const ChainSample& s, const StateVector& x);

// Sample i's linearization point plus its pending step, completing the back
// substitution when that step is not exact yet (lazily: an update computes
// only the steps it checks).
StateVector EstimateWithPendingStep(const ChainProblem& problem, const ChainSolution& solution,
                                    std::size_t i);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_INCREMENTAL_SMOOTHER_H_
