// Internal: marginalizing a chain's oldest sample into a Gaussian prior on
// the next one (basalt's and VINS-Mono's marginalization, on a chain): a
// helper without side effects; the chain (chain.h) drops the sample after.
#ifndef CRADLE_SRC_MARGINALIZATION_H_
#define CRADLE_SRC_MARGINALIZATION_H_

#include <string>

#include "solver/block_tridiagonal.h"
#include "solver/chain_problem.h"

namespace cradle {
namespace internal {

// The prior that sample a = problem.sample(0) leaves on b = sample(1), from
// the normal equations `system` at the current states (their held bounds
// applied). a's terms are all in the first block row of `system`; only the
// b-side of the pair (a, b) has to be added, from the pair's constant
// blocks, so no residual can be left out here that the solve used:
//
//   H = H_bb - H_ab^T H_aa^-1 H_ab,   g = g_b - H_ab^T H_aa^-1 g_a
//
// with H_bb, g_b the pair's share of b's block (returned in
// `pair_information_b`, `pair_gradient_b`: what b's block loses with the
// pair, and the prior gives back). Fails, naming the cause, when H_aa is not
// positive definite.
bool OldestSamplePrior(const ChainProblem& problem, const BlockTridiagonalSystem& system,
                       LinearPrior* prior, StateMatrix* pair_information_b,
                       StateVector* pair_gradient_b, std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MARGINALIZATION_H_
