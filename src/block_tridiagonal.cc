#include "block_tridiagonal.h"

#include <algorithm>
#include <cmath>

namespace cradle {

void BlockTridiagonalSystem::Resize(std::size_t blocks) {
  diagonal.assign(blocks, StateMatrix::Zero());
  upper.assign(blocks > 0 ? blocks - 1 : 0, StateMatrix::Zero());
  gradient.assign(blocks, StateVector::Zero());
}

namespace {

// S = L L^T for a 12x12 block, column by column:
//   c = S_j - sum_{k<j} L_jk L_k,   L_j = c / sqrt(c_j)   (rows below j).
// Written out for the fixed size: Eigen's LLT runs its loop on dynamic-size
// views (about 5000 instructions a block, twice this). False unless S
// is positive definite (a NaN fails too).
bool CholeskyLower(const StateMatrix& s, StateMatrix* lower) {
  for (int j = 0; j < kStateSize; ++j) {
    StateVector column = s.col(j);
    for (int k = 0; k < j; ++k) column.noalias() -= (*lower)(j, k) * lower->col(k);
    const double pivot = column(j);
    if (!(pivot > 0.0)) return false;
    column *= 1.0 / std::sqrt(pivot);
    column.head(j).setZero();
    lower->col(j) = column;
  }
  return true;
}

// X = B L^-T for lower-triangular L, from X L^T = B column by column:
//   X_i = (B_i - sum_{k<i} L_ik X_k) / L_ii.
// Columns are contiguous in Eigen's storage, so each step is a vectorized
// axpy, and the 12 divisions are done once. With B = I this is N = L^-T,
// which makes every later solve with the factor a product (no chain of
// dependent divisions per vector); with B = U^T it is W^T = (L^-1 U)^T,
// kept transposed so that the products below run down its columns.
template <typename Rhs>
StateMatrix RightSolveLowerTranspose(const StateMatrix& lower, const Rhs& b) {
  StateMatrix x;
  for (int i = 0; i < kStateSize; ++i) {
    StateVector column = b.col(i);
    for (int k = 0; k < i; ++k) column.noalias() -= lower(i, k) * x.col(k);
    x.col(i) = column * (1.0 / lower(i, i));
  }
  return x;
}

// S^-1 = L^-T L^-1 = N N^T.
StateMatrix InverseFromInverseTranspose(const StateMatrix& inverse_transpose) {
  return inverse_transpose.lazyProduct(inverse_transpose.transpose());
}

}  // namespace

bool BlockTridiagonalFactorization::Factorize(const BlockTridiagonalSystem& system,
                                              std::string* error) {
  return FactorizeFrom(system, 0, error);
}

bool BlockTridiagonalFactorization::FactorizeFrom(const BlockTridiagonalSystem& system,
                                                  std::size_t first, std::string* error) {
  const std::size_t n = system.diagonal.size();
  first = std::min(first, inverse_transpose_.size());
  inverse_transpose_.resize(n);
  coupling_transpose_.resize(n);
  forward_.resize(n);
  for (std::size_t k = first; k < n; ++k) {
    StateMatrix schur = system.diagonal[k];
    StateVector y = -system.gradient[k];
    if (k > 0) {
      // U^T S^-1 U = W^T W and U^T S^-1 y = W^T z of the previous block.
      const StateMatrix& w_transpose = coupling_transpose_[k - 1];
      schur.noalias() -= w_transpose.lazyProduct(w_transpose.transpose());
      y.noalias() -= w_transpose.lazyProduct(forward_[k - 1]);
    }
    StateMatrix lower;
    if (!CholeskyLower(schur, &lower)) {
      if (error != nullptr) {
        *error = "normal equations not positive definite at state " + std::to_string(k) +
                 " of " + std::to_string(n);
      }
      return false;
    }
    inverse_transpose_[k] = RightSolveLowerTranspose(lower, StateMatrix::Identity());
    forward_[k].noalias() = inverse_transpose_[k].transpose().lazyProduct(y);
    if (k + 1 < n) {
      coupling_transpose_[k] = RightSolveLowerTranspose(lower, system.upper[k].transpose());
    }
  }
  return true;
}

void BlockTridiagonalFactorization::ForwardFrom(const BlockTridiagonalSystem& system,
                                                std::size_t first) {
  for (std::size_t k = first; k < inverse_transpose_.size(); ++k) {
    StateVector y = -system.gradient[k];
    if (k > 0) y.noalias() -= coupling_transpose_[k - 1].lazyProduct(forward_[k - 1]);
    forward_[k].noalias() = inverse_transpose_[k].transpose().lazyProduct(y);
  }
}

void BlockTridiagonalFactorization::SolveTail(std::size_t count,
                                              std::vector<StateVector>* step) const {
  const std::size_t n = inverse_transpose_.size();
  step->resize(n);
  const std::size_t stop = count >= n ? 0 : n - count;
  for (std::size_t k = n; k-- > stop;) {
    // x_k = L_k^-T (z_k - W_k x_{k+1}).
    StateVector rhs = forward_[k];
    if (k + 1 < n) rhs.noalias() -= coupling_transpose_[k].transpose().lazyProduct((*step)[k + 1]);
    (*step)[k].noalias() = inverse_transpose_[k].lazyProduct(rhs);
  }
}

StateVector BlockTridiagonalFactorization::SolveLast() const {
  return inverse_transpose_.back().lazyProduct(forward_.back());
}

void BlockTridiagonalFactorization::SaveTail(std::size_t first, Tail* tail) const {
  tail->first = first;
  tail->size = inverse_transpose_.size();
  tail->inverse_transpose.assign(inverse_transpose_.begin() + static_cast<long>(first),
                                 inverse_transpose_.end());
  tail->coupling.assign(coupling_transpose_.begin() + static_cast<long>(first),
                        coupling_transpose_.end());
  tail->forward.assign(forward_.begin() + static_cast<long>(first), forward_.end());
}

void BlockTridiagonalFactorization::RestoreTail(const Tail& tail) {
  inverse_transpose_.resize(tail.first);
  coupling_transpose_.resize(tail.first);
  forward_.resize(tail.first);
  inverse_transpose_.insert(inverse_transpose_.end(), tail.inverse_transpose.begin(),
                            tail.inverse_transpose.end());
  coupling_transpose_.insert(coupling_transpose_.end(), tail.coupling.begin(), tail.coupling.end());
  forward_.insert(forward_.end(), tail.forward.begin(), tail.forward.end());
}

void BlockTridiagonalFactorization::Solve(std::vector<StateVector>* step) const {
  SolveTail(inverse_transpose_.size(), step);
}

void BlockTridiagonalFactorization::DropFirst() {
  if (inverse_transpose_.empty()) return;
  inverse_transpose_.pop_front();
  coupling_transpose_.pop_front();
  forward_.pop_front();
}

StateMatrix BlockTridiagonalFactorization::LastCovariance() const {
  return InverseFromInverseTranspose(inverse_transpose_.back());
}

void BlockTridiagonalFactorization::MarginalCovariances(
    std::vector<StateMatrix>* covariances) const {
  covariances->resize(inverse_transpose_.size());
  VisitMarginalCovariances(
      [covariances](std::size_t k, const StateMatrix& sigma) { (*covariances)[k] = sigma; });
}

void BlockTridiagonalFactorization::VisitMarginalCovariances(
    const std::function<void(std::size_t, const StateMatrix&)>& visit) const {
  const std::size_t n = inverse_transpose_.size();
  if (n == 0) return;
  // Only Sigma_{k+1} is needed for Sigma_k: the pass keeps one block.
  StateMatrix next = LastCovariance();
  visit(n - 1, next);
  for (std::size_t k = n - 1; k-- > 0;) {
    // G_k = S_k^-1 U_k = L_k^-T W_k.
    const StateMatrix gain = inverse_transpose_[k].lazyProduct(coupling_transpose_[k].transpose());
    const StateMatrix gain_sigma = gain.lazyProduct(next);
    StateMatrix sigma = InverseFromInverseTranspose(inverse_transpose_[k]);
    sigma.noalias() += gain_sigma.lazyProduct(gain.transpose());
    next = 0.5 * (sigma + sigma.transpose());
    visit(k, next);
  }
}

bool MarginalizeFirstState(const StateMatrix& h_aa, const StateMatrix& h_ab,
                           const StateMatrix& h_bb, const StateVector& g_a,
                           const StateVector& g_b, const StateVector& x_b,
                           LinearPrior* prior, std::string* error) {
  StateMatrix lower;
  if (!CholeskyLower(h_aa, &lower)) {
    if (error != nullptr) {
      *error = "cannot marginalize: the information of the leaving state is not positive definite";
    }
    return false;
  }
  // H_ab^T H_aa^-1 H_ab = W^T W and H_ab^T H_aa^-1 g_a = W^T L^-1 g_a, W = L^-1 H_ab.
  const StateMatrix w_transpose = RightSolveLowerTranspose(lower, h_ab.transpose());
  const StateVector z = lower.triangularView<Eigen::Lower>().solve(g_a);
  LinearPrior result;
  result.information = h_bb;
  result.information.noalias() -= w_transpose.lazyProduct(w_transpose.transpose());
  result.information = 0.5 * (result.information + result.information.transpose());
  result.gradient = g_b;
  result.gradient.noalias() -= w_transpose.lazyProduct(z);
  result.linearization_point = x_b;
  *prior = result;
  return true;
}

}  // namespace cradle
