#include "solver/marginalization.h"

namespace cradle {
namespace internal {

bool OldestSamplePrior(const ChainProblem& problem, const BlockTridiagonalSystem& system,
                       LinearPrior* prior, StateMatrix* pair_information_b,
                       StateVector* pair_gradient_b, std::string* error) {
  const ChainSample& a = problem.sample(0);
  const ChainSample& b = problem.sample(1);
  const PairBlocks& pair = *b.pair;
  StateMatrix h_ab = pair.h_ab;
  for (int i = 0; i < 2; ++i) {
    if (a.at_bound[i]) h_ab.row(StateIndex::kL + i).setZero();
  }
  const PairBlocks::Residual r = pair.j_a.lazyProduct(a.x) + pair.j_b.lazyProduct(b.x);
  const StateVector g_b = pair.j_b.transpose().lazyProduct(r);
  if (!MarginalizeFirstState(system.diagonal[0], h_ab, pair.h_bb, system.gradient[0], g_b, b.x,
                             prior, error)) {
    return false;
  }
  *pair_information_b = pair.h_bb;
  *pair_gradient_b = g_b;
  return true;
}

}  // namespace internal
}  // namespace cradle
