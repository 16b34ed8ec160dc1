#include "solver/solver_faults.h"

namespace cradle {
namespace internal {

ChainFaults& ChainFaultsForTesting() {
  thread_local ChainFaults faults;
  return faults;
}

bool FaultFires(int* counter) {
  if (*counter <= 0) return false;
  return --*counter == 0;
}

bool FactorizationFailureForced(std::string* error) {
  if (!FaultFires(&ChainFaultsForTesting().fail_factorization_in)) return false;
  *error = "normal equations not positive definite (forced by a test)";
  return true;
}

}  // namespace internal
}  // namespace cradle
