// Linear algebra of a chain of states: normal equations that are block
// tridiagonal (each residual touches one sample or two consecutive samples),
// solved and inverted in O(N) small dense blocks, and the marginalization of
// the first state into a Gaussian prior on the second.
#ifndef CRADLE_SRC_BLOCK_TRIDIAGONAL_H_
#define CRADLE_SRC_BLOCK_TRIDIAGONAL_H_

#include <functional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/state.h"
#include "util/ring_deque.h"

namespace cradle {

// H x = -g with H symmetric block tridiagonal:
//   H(k, k)     = diagonal[k]
//   H(k, k + 1) = upper[k]   (upper.size() == diagonal.size() - 1)
// Rings: a sliding window drops its first block at every update, which a
// vector would pay for by moving the whole window.
struct BlockTridiagonalSystem {
  internal::RingDeque<StateMatrix> diagonal;
  internal::RingDeque<StateMatrix> upper;
  internal::RingDeque<StateVector> gradient;  // g

  void Resize(std::size_t blocks);  // and zero
};

// The block Cholesky (forward elimination) of a BlockTridiagonalSystem:
//   S_0 = H_00,  S_k = H_kk - U_{k-1}^T S_{k-1}^-1 U_{k-1}
// S_N^-1 is the marginal covariance of the last state: the newest state's
// covariance costs one forward pass.
class BlockTridiagonalFactorization {
 public:
  // Fails, naming the block, when H is not positive definite.
  bool Factorize(const BlockTridiagonalSystem& system, std::string* error);

  // The same from block `first` on, the blocks before it kept: what
  // changes when blocks from `first` on changed (an appended sample changes
  // the last block and adds one; a relinearized sample k changes k on).
  bool FactorizeFrom(const BlockTridiagonalSystem& system, std::size_t first, std::string* error);

  // The same one block at a time, for a system formed block by block and
  // not stored: Resize(N), then FactorizeBlock(k, ...) for k = 0, ..., N - 1
  // in order, with H(k, k), H(k, k + 1) (null for the last block) and g_k.
  // The same arithmetic as Factorize. After a failed block, the later ones
  // are not valid.
  void Resize(std::size_t blocks);
  bool FactorizeBlock(std::size_t k, const StateMatrix& diagonal, const StateMatrix* upper,
                      const StateVector& gradient, std::string* error);

  // Only the forward vectors z from block `first` on, for a system whose
  // gradient changed there but whose matrix did not.
  void ForwardFrom(const BlockTridiagonalSystem& system, std::size_t first);

  // The solution of H x = -g.
  void Solve(std::vector<StateVector>* step) const;
  // Its last block alone, from the last forward block: O(1).
  StateVector SolveLast() const;
  // Its last `count` blocks (back substitution runs from the last), in
  // step's last entries; the others are left as they are.
  void SolveTail(std::size_t count, std::vector<StateVector>* step) const;

  // The blocks from `first` on, to put back after a failed FactorizeFrom.
  struct Tail {
    std::size_t first = 0;
    std::size_t size = 0;
    std::vector<StateMatrix> factor, coupling;
    std::vector<StateVector> forward;
  };
  void SaveTail(std::size_t first, Tail* tail) const;
  // Moves a saved tail's start back to `first` (< tail->first), with the
  // blocks [first, tail->first) as they are now: for blocks not modified
  // since the tail was saved.
  void ExtendTail(std::size_t first, Tail* tail) const;
  void RestoreTail(const Tail& tail);

  // Marginal covariance of the last block, S_N^-1.
  StateMatrix LastCovariance() const;
  // Its diagonal alone (the same to the bit), in a tenth of the products.
  StateVector LastVariances() const;

  // Marginal covariances of every block, by the backward recursion
  //   Sigma_k = S_k^-1 + G_k Sigma_{k+1} G_k^T,  G_k = S_k^-1 U_k.
  void MarginalCovariances(std::vector<StateMatrix>* covariances) const;
  // The same, handed block by block (last to first, down to block `first`)
  // to `visit`, keeping one block in memory: for long chains.
  void VisitMarginalCovariances(const std::function<void(std::size_t, const StateMatrix&)>& visit,
                                std::size_t first = 0) const;

  // Drops the first block: what remains is the factorization of the system
  // with state 0 marginalized out (the Schur complement of its block, which
  // MarginalizeFirstState computes at the same linearization), because
  // forward elimination has already folded state 0 into S_1.
  void DropFirst();

  std::size_t size() const { return factor_.size(); }

 private:
  // With S_k = L_k L_k^T: L_k with its diagonal stored inverted (every solve
  // multiplies), W_k^T where W_k = L_k^-1 U_k, and z_k = L_k^-1 y_k, where
  // y_k = -g_k - U_{k-1}^T S_{k-1}^-1 y_{k-1}. W_k is kept transposed because
  // W^T W and W^T z run down the columns of W^T. Fixed-size loops written out
  // (block_tridiagonal.cc): Eigen's general ones are built for large matrices.
  internal::RingDeque<StateMatrix> factor_;
  internal::RingDeque<StateMatrix> coupling_transpose_;
  internal::RingDeque<StateVector> forward_;
};

// A Gaussian prior on one state, in information form about a linearization
// point x0:  E(x) = 1/2 (x - x0)^T H (x - x0) + g^T (x - x0).
struct LinearPrior {
  StateMatrix information = StateMatrix::Zero();
  StateVector gradient = StateVector::Zero();
  StateVector linearization_point = StateVector::Zero();
};

// Marginalizes state a out of the quadratic model
//   1/2 [da; db]^T [H_aa H_ab; H_ab^T H_bb] [da; db] + [g_a; g_b]^T [da; db]
// of the terms that touch a (a's own terms, and those it shares with b), by
// the Schur complement:
//   H = H_bb - H_ab^T H_aa^-1 H_ab,   g = g_b - H_ab^T H_aa^-1 g_a.
// No side effects; fails (naming the cause) if H_aa is not positive definite.
bool MarginalizeFirstState(const StateMatrix& h_aa, const StateMatrix& h_ab,
                           const StateMatrix& h_bb, const StateVector& g_a,
                           const StateVector& g_b, const StateVector& x_b,
                           LinearPrior* prior, std::string* error);

}  // namespace cradle

#endif  // CRADLE_SRC_BLOCK_TRIDIAGONAL_H_
