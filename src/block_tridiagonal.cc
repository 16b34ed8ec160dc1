#include "block_tridiagonal.h"

#include <algorithm>

namespace cradle {

void BlockTridiagonalSystem::Resize(std::size_t blocks) {
  diagonal.assign(blocks, StateMatrix::Zero());
  upper.assign(blocks > 0 ? blocks - 1 : 0, StateMatrix::Zero());
  gradient.assign(blocks, StateVector::Zero());
}

namespace {

// Solves L X = B in place for lower-triangular L (row operations, which
// vectorize across the columns of B).
template <typename Matrix>
void LowerSolveInPlace(const StateMatrix& lower, Matrix* b) {
  for (int i = 0; i < kStateSize; ++i) {
    for (int k = 0; k < i; ++k) b->row(i) -= lower(i, k) * b->row(k);
    b->row(i) /= lower(i, i);
  }
}

// Solves L^T X = B in place.
template <typename Matrix>
void UpperSolveInPlace(const StateMatrix& lower, Matrix* b) {
  for (int i = kStateSize - 1; i >= 0; --i) {
    for (int k = i + 1; k < kStateSize; ++k) b->row(i) -= lower(k, i) * b->row(k);
    b->row(i) /= lower(i, i);
  }
}

// S^-1 = L^-T L^-1.
StateMatrix InverseFromLower(const StateMatrix& lower) {
  StateMatrix inverse_lower = StateMatrix::Identity();
  LowerSolveInPlace(lower, &inverse_lower);
  return inverse_lower.transpose().lazyProduct(inverse_lower);
}

}  // namespace

bool BlockTridiagonalFactorization::Factorize(const BlockTridiagonalSystem& system,
                                              std::string* error) {
  return FactorizeFrom(system, 0, error);
}

bool BlockTridiagonalFactorization::FactorizeFrom(const BlockTridiagonalSystem& system,
                                                  std::size_t first, std::string* error) {
  const std::size_t n = system.diagonal.size();
  first = std::min(first, lower_.size());
  lower_.resize(n);
  coupling_.resize(n);
  forward_.resize(n);
  for (std::size_t k = first; k < n; ++k) {
    StateMatrix schur = system.diagonal[k];
    StateVector y = -system.gradient[k];
    if (k > 0) {
      // U^T S^-1 U = W^T W and U^T S^-1 y = W^T z of the previous block.
      const StateMatrix& w = coupling_[k - 1];
      schur.noalias() -= w.transpose().lazyProduct(w);
      y.noalias() -= w.transpose().lazyProduct(forward_[k - 1]);
    }
    Eigen::LLT<StateMatrix> llt(schur);
    if (llt.info() != Eigen::Success) {
      if (error != nullptr) {
        *error = "normal equations not positive definite at state " + std::to_string(k) +
                 " of " + std::to_string(n);
      }
      return false;
    }
    lower_[k] = llt.matrixL();
    LowerSolveInPlace(lower_[k], &y);
    forward_[k] = y;
    if (k + 1 < n) {
      coupling_[k] = system.upper[k];
      LowerSolveInPlace(lower_[k], &coupling_[k]);
    }
  }
  return true;
}

void BlockTridiagonalFactorization::ForwardFrom(const BlockTridiagonalSystem& system,
                                               std::size_t first) {
  for (std::size_t k = first; k < lower_.size(); ++k) {
    StateVector y = -system.gradient[k];
    if (k > 0) y.noalias() -= coupling_[k - 1].transpose().lazyProduct(forward_[k - 1]);
    LowerSolveInPlace(lower_[k], &y);
    forward_[k] = y;
  }
}

void BlockTridiagonalFactorization::SolveTail(std::size_t count,
                                             std::vector<StateVector>* step) const {
  const std::size_t n = lower_.size();
  step->resize(n);
  const std::size_t stop = count >= n ? 0 : n - count;
  for (std::size_t k = n; k-- > stop;) {
    StateVector rhs = forward_[k];
    if (k + 1 < n) rhs.noalias() -= coupling_[k].lazyProduct((*step)[k + 1]);
    UpperSolveInPlace(lower_[k], &rhs);
    (*step)[k] = rhs;
  }
}

StateVector BlockTridiagonalFactorization::SolveLast() const {
  StateVector last = forward_.back();
  UpperSolveInPlace(lower_.back(), &last);
  return last;
}

void BlockTridiagonalFactorization::SaveTail(std::size_t first, Tail* tail) const {
  tail->first = first;
  tail->size = lower_.size();
  tail->lower.assign(lower_.begin() + static_cast<long>(first), lower_.end());
  tail->coupling.assign(coupling_.begin() + static_cast<long>(first), coupling_.end());
  tail->forward.assign(forward_.begin() + static_cast<long>(first), forward_.end());
}

void BlockTridiagonalFactorization::RestoreTail(const Tail& tail) {
  lower_.resize(tail.first);
  coupling_.resize(tail.first);
  forward_.resize(tail.first);
  lower_.insert(lower_.end(), tail.lower.begin(), tail.lower.end());
  coupling_.insert(coupling_.end(), tail.coupling.begin(), tail.coupling.end());
  forward_.insert(forward_.end(), tail.forward.begin(), tail.forward.end());
}

void BlockTridiagonalFactorization::Solve(std::vector<StateVector>* step) const {
  const std::size_t n = lower_.size();
  step->resize(n);
  for (std::size_t k = n; k-- > 0;) {
    // x_k = L_k^-T (z_k - W_k x_{k+1}).
    StateVector rhs = forward_[k];
    if (k + 1 < n) rhs.noalias() -= coupling_[k].lazyProduct((*step)[k + 1]);
    UpperSolveInPlace(lower_[k], &rhs);
    (*step)[k] = rhs;
  }
}

void BlockTridiagonalFactorization::DropFirst() {
  if (lower_.empty()) return;
  lower_.pop_front();
  coupling_.pop_front();
  forward_.pop_front();
}

StateMatrix BlockTridiagonalFactorization::LastCovariance() const {
  return InverseFromLower(lower_.back());
}

void BlockTridiagonalFactorization::MarginalCovariances(
    std::vector<StateMatrix>* covariances) const {
  covariances->resize(lower_.size());
  VisitMarginalCovariances(
      [covariances](std::size_t k, const StateMatrix& sigma) { (*covariances)[k] = sigma; });
}

void BlockTridiagonalFactorization::VisitMarginalCovariances(
    const std::function<void(std::size_t, const StateMatrix&)>& visit) const {
  const std::size_t n = lower_.size();
  if (n == 0) return;
  // Only Sigma_{k+1} is needed for Sigma_k: the pass keeps one block.
  StateMatrix next = LastCovariance();
  visit(n - 1, next);
  for (std::size_t k = n - 1; k-- > 0;) {
    // G_k = S_k^-1 U_k = L_k^-T W_k.
    StateMatrix gain = coupling_[k];
    UpperSolveInPlace(lower_[k], &gain);
    const StateMatrix gain_sigma = gain.lazyProduct(next);
    StateMatrix sigma = InverseFromLower(lower_[k]);
    sigma.noalias() += gain_sigma.lazyProduct(gain.transpose());
    next = 0.5 * (sigma + sigma.transpose());
    visit(k, next);
  }
}

bool MarginalizeFirstState(const StateMatrix& h_aa, const StateMatrix& h_ab,
                           const StateMatrix& h_bb, const StateVector& g_a,
                           const StateVector& g_b, const StateVector& x_b,
                           LinearPrior* prior, std::string* error) {
  const Eigen::LLT<StateMatrix> factor(h_aa);
  if (factor.info() != Eigen::Success) {
    if (error != nullptr) {
      *error = "cannot marginalize: the information of the leaving state is not positive definite";
    }
    return false;
  }
  const StateMatrix h_aa_inv_h_ab = factor.solve(h_ab);
  LinearPrior result;
  result.information = h_bb - h_ab.transpose() * h_aa_inv_h_ab;
  result.information = 0.5 * (result.information + result.information.transpose());
  result.gradient = g_b - h_aa_inv_h_ab.transpose() * g_a;
  result.linearization_point = x_b;
  *prior = result;
  return true;
}

}  // namespace cradle
