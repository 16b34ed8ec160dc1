#include "cradle/block_tridiagonal.h"

namespace cradle {

void BlockTridiagonalSystem::Resize(std::size_t blocks) {
  diagonal.assign(blocks, StateMatrix::Zero());
  upper.assign(blocks > 0 ? blocks - 1 : 0, StateMatrix::Zero());
  gradient.assign(blocks, StateVector::Zero());
}

bool BlockTridiagonalFactorization::Factorize(const BlockTridiagonalSystem& system,
                                              std::string* error) {
  system_ = &system;
  const std::size_t n = system.diagonal.size();
  factors_.resize(n);
  forward_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    StateMatrix schur = system.diagonal[k];
    forward_[k] = -system.gradient[k];
    if (k > 0) {
      const StateMatrix& u = system.upper[k - 1];
      // U^T S^-1 U and U^T S^-1 y of the previous block.
      const StateMatrix s_inv_u = factors_[k - 1].solve(u);
      schur.noalias() -= u.transpose().lazyProduct(s_inv_u);
      forward_[k].noalias() -= s_inv_u.transpose() * forward_[k - 1];
    }
    factors_[k].compute(schur);
    if (factors_[k].info() != Eigen::Success) {
      if (error != nullptr) {
        *error = "normal equations not positive definite at state " + std::to_string(k) +
                 " of " + std::to_string(n);
      }
      return false;
    }
  }
  return true;
}

void BlockTridiagonalFactorization::Solve(std::vector<StateVector>* step) const {
  const std::size_t n = factors_.size();
  step->resize(n);
  for (std::size_t k = n; k-- > 0;) {
    StateVector rhs = forward_[k];
    if (k + 1 < n) rhs.noalias() -= system_->upper[k] * (*step)[k + 1];
    (*step)[k] = factors_[k].solve(rhs);
  }
}

StateMatrix BlockTridiagonalFactorization::LastCovariance() const {
  return factors_.back().solve(StateMatrix::Identity());
}

void BlockTridiagonalFactorization::MarginalCovariances(
    std::vector<StateMatrix>* covariances) const {
  const std::size_t n = factors_.size();
  covariances->resize(n);
  if (n == 0) return;
  (*covariances)[n - 1] = LastCovariance();
  for (std::size_t k = n - 1; k-- > 0;) {
    const StateMatrix s_inv = factors_[k].solve(StateMatrix::Identity());
    const StateMatrix gain = s_inv.lazyProduct(system_->upper[k]);
    const StateMatrix gain_sigma = gain.lazyProduct((*covariances)[k + 1]);
    StateMatrix sigma = s_inv;
    sigma.noalias() += gain_sigma.lazyProduct(gain.transpose());
    (*covariances)[k] = 0.5 * (sigma + sigma.transpose());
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
