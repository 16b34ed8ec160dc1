// Internal: test hooks that make the chain's solvers fail where real data
// rarely makes them fail, to check that a failed update leaves an estimator
// exactly as it was. Each counter fails the call it reaches zero at (1: the
// next one); 0 is off.
#ifndef CRADLE_SRC_SOLVER_FAULTS_H_
#define CRADLE_SRC_SOLVER_FAULTS_H_

#include <string>

namespace cradle {
namespace internal {

struct ChainFaults {
  int fail_factorization_in = 0;  // counts the factorizations inside a solve
  int fail_marginalization_in = 0;
  int reject_every_step_in = 0;  // counts full solves' line searches: none descends
};
// This thread's hooks (thread_local, off by default).
ChainFaults& ChainFaultsForTesting();

// Counts a hook down; true when it fires.
bool FaultFires(int* counter);
// The fail_factorization_in hook, at a factorization inside a solve: true
// (with the error set) when it fires.
bool FactorizationFailureForced(std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_SOLVER_FAULTS_H_
