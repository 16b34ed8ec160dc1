#include "solver/block_tridiagonal.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cradle {

void BlockTridiagonalSystem::Resize(std::size_t blocks) {
  diagonal.assign(blocks, StateMatrix::Zero());
  upper.assign(blocks > 0 ? blocks - 1 : 0, StateMatrix::Zero());
  gradient.assign(blocks, StateVector::Zero());
}

namespace {

// The factors below are stored as L with its diagonal replaced by 1 / L_ii
// ("factor"): every solve then multiplies, and a division per entry (about
// ten times a multiplication, and in a dependent chain) is done once.
// Written for any fixed block size N (the state's, kStateSize, here), so
// every loop below has its length at compile time.
template <int N>
using Block = Eigen::Matrix<double, N, N>;
template <int N>
using BlockVector = Eigen::Matrix<double, N, 1>;

// S = L L^T for an N x N block, column by column:
//   c = S_j - sum_{k<j} L_jk L_k,   L_j = c / sqrt(c_j)   (rows j and below).
// Written out for the fixed size: Eigen's LLT runs its loop on dynamic-size
// views (about 5000 instructions a 12x12 block, twice this), and sums and
// divides in another order (its outputs differ in the last bits). Column J works on
// its rows J.. alone (a fixed-size segment), so the lengths shrink with J.
// Reads only the lower triangle of S (with the diagonal). False unless S is
// positive definite (a NaN fails too).
template <int J, int N>
bool CholeskyColumn(const Block<N>& s, Block<N>* factor) {
  constexpr int kRows = N - J;
  Eigen::Matrix<double, kRows, 1> column = s.template block<kRows, 1>(J, J);
  for (int k = 0; k < J; ++k) {
    column.noalias() -= (*factor)(J, k) * factor->template block<kRows, 1>(J, k);
  }
  const double pivot = column(0);
  if (!(pivot > 0.0)) return false;
  const double inverse_diagonal = 1.0 / std::sqrt(pivot);
  column *= inverse_diagonal;
  column(0) = inverse_diagonal;
  if constexpr (J > 0) factor->template block<J, 1>(0, J).setZero();
  factor->template block<kRows, 1>(J, J) = column;
  return true;
}
template <int N, std::size_t... J>
bool CholeskyColumns(const Block<N>& s, Block<N>* factor, std::index_sequence<J...>) {
  return (CholeskyColumn<static_cast<int>(J)>(s, factor) && ...);
}
template <int N>
bool CholeskyFactor(const Block<N>& s, Block<N>* factor) {
  return CholeskyColumns(s, factor, std::make_index_sequence<N>());
}

// X = B L^-T, from X L^T = B column by column:
//   X_i = (B_i - sum_{k<i} L_ik X_k) / L_ii.
// Columns are contiguous in Eigen's storage, so each step is a vectorized
// axpy. With B = U^T it is W^T = (L^-1 U)^T, kept transposed so that the
// products below run down its columns; with B = I it is L^-T.
template <int N, typename Rhs>
Block<N> RightSolveTranspose(const Block<N>& factor, const Rhs& b) {
  Block<N> x;
  for (int i = 0; i < N; ++i) {
    BlockVector<N> column = b.col(i);
    for (int k = 0; k < i; ++k) column.noalias() -= factor(i, k) * x.col(k);
    x.col(i) = column * factor(i, i);
  }
  return x;
}

// S -= W^T W on the lower triangle only (CholeskyFactor reads no more), a
// column at a time: S(J:, J) -= W^T(J:, :) W^T(J, :)^T, in about half the
// multiplications. Each entry is summed over k in order, as Eigen sums the
// whole product's coefficients, so the result is the same to the bit.
template <int J, int N>
void SubtractLowerColumn(const Block<N>& w_transpose, Block<N>* s) {
  constexpr int kRows = N - J;
  Eigen::Matrix<double, kRows, 1> sum =
      w_transpose.template block<kRows, 1>(J, 0) * w_transpose(J, 0);
  for (int k = 1; k < N; ++k) {
    sum.noalias() += w_transpose.template block<kRows, 1>(J, k) * w_transpose(J, k);
  }
  s->template block<kRows, 1>(J, J) -= sum;
}
template <int N, std::size_t... J>
void SubtractLowerProduct(const Block<N>& w_transpose, Block<N>* s, std::index_sequence<J...>) {
  (SubtractLowerColumn<static_cast<int>(J)>(w_transpose, s), ...);
}

// L^-1 y, by columns of L (full-length axpys: the entries above the
// diagonal are zero, and entry k is set after its own column's).
template <int N>
BlockVector<N> ForwardSolve(const Block<N>& factor, BlockVector<N> y) {
  for (int k = 0; k < N; ++k) {
    const double z_k = y(k) * factor(k, k);
    y.noalias() -= factor.col(k) * z_k;
    y(k) = z_k;
  }
  return y;
}

// L^-T r, from the last entry up: x_k = r_k / L_kk, then r_i -= L_ki x_k
// for i < k. (Each step waits for one product; as dot products of the
// columns of L with x, each step waited for a whole sum: 3x the time.)
template <int N>
BlockVector<N> BackSolve(const Block<N>& factor, BlockVector<N> r) {
  BlockVector<N> x;
  for (int k = N; k-- > 0;) {
    const double x_k = r(k) * factor(k, k);
    x(k) = x_k;
    for (int i = 0; i < k; ++i) r(i) -= factor(k, i) * x_k;
  }
  return x;
}

// L^-T, from the factor.
template <int N>
Block<N> InverseTransposeOfFactor(const Block<N>& factor) {
  return RightSolveTranspose(factor, Block<N>::Identity());
}

// S^-1 = L^-T L^-1.
template <int N>
Block<N> InverseFromFactor(const Block<N>& factor) {
  const Block<N> inverse_transpose = InverseTransposeOfFactor(factor);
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
  first = std::min(first, factor_.size());
  Resize(n);
  for (std::size_t k = first; k < n; ++k) {
    if (!FactorizeBlock(k, system.diagonal[k], k + 1 < n ? &system.upper[k] : nullptr,
                        system.gradient[k], error)) {
      return false;
    }
  }
  return true;
}

void BlockTridiagonalFactorization::Resize(std::size_t blocks) {
  factor_.resize(blocks);
  coupling_transpose_.resize(blocks);
  forward_.resize(blocks);
}

bool BlockTridiagonalFactorization::FactorizeBlock(std::size_t k, const StateMatrix& diagonal,
                                                   const StateMatrix* upper,
                                                   const StateVector& gradient,
                                                   std::string* error) {
  StateMatrix schur = diagonal;
  StateVector y = -gradient;
  if (k > 0) {
    // U^T S^-1 U = W^T W and U^T S^-1 y = W^T z of the previous block
    // (the Schur complement's lower triangle: all the Cholesky reads).
    const StateMatrix& w_transpose = coupling_transpose_[k - 1];
    SubtractLowerProduct(w_transpose, &schur, std::make_index_sequence<kStateSize>());
    y.noalias() -= w_transpose.lazyProduct(forward_[k - 1]);
  }
  StateMatrix& factor = factor_[k];
  if (!CholeskyFactor(schur, &factor)) {
    if (error != nullptr) {
      *error = "normal equations not positive definite at state " + std::to_string(k) + " of " +
               std::to_string(factor_.size());
    }
    return false;
  }
  forward_[k] = ForwardSolve(factor, y);
  if (upper != nullptr) coupling_transpose_[k] = RightSolveTranspose(factor, upper->transpose());
  return true;
}

void BlockTridiagonalFactorization::ForwardFrom(const BlockTridiagonalSystem& system,
                                                std::size_t first) {
  for (std::size_t k = first; k < factor_.size(); ++k) {
    StateVector y = -system.gradient[k];
    if (k > 0) y.noalias() -= coupling_transpose_[k - 1].lazyProduct(forward_[k - 1]);
    forward_[k] = ForwardSolve(factor_[k], y);
  }
}

void BlockTridiagonalFactorization::SolveTail(std::size_t count,
                                              std::vector<StateVector>* step) const {
  const std::size_t n = factor_.size();
  step->resize(n);
  const std::size_t stop = count >= n ? 0 : n - count;
  for (std::size_t k = n; k-- > stop;) {
    // x_k = L_k^-T (z_k - W_k x_{k+1}).
    StateVector rhs = forward_[k];
    if (k + 1 < n) rhs.noalias() -= coupling_transpose_[k].transpose().lazyProduct((*step)[k + 1]);
    (*step)[k] = BackSolve(factor_[k], rhs);
  }
}

StateVector BlockTridiagonalFactorization::SolveLast() const {
  return BackSolve(factor_.back(), forward_.back());
}

void BlockTridiagonalFactorization::SaveTail(std::size_t first, Tail* tail) const {
  tail->first = first;
  tail->size = factor_.size();
  tail->factor.assign(factor_.begin() + static_cast<long>(first), factor_.end());
  tail->coupling.assign(coupling_transpose_.begin() + static_cast<long>(first),
                        coupling_transpose_.end());
  tail->forward.assign(forward_.begin() + static_cast<long>(first), forward_.end());
}

void BlockTridiagonalFactorization::ExtendTail(std::size_t first, Tail* tail) const {
  const auto range = [first, tail](const auto& blocks) {
    return std::make_pair(blocks.begin() + static_cast<long>(first),
                          blocks.begin() + static_cast<long>(tail->first));
  };
  const auto [factor_from, factor_to] = range(factor_);
  const auto [coupling_from, coupling_to] = range(coupling_transpose_);
  const auto [forward_from, forward_to] = range(forward_);
  tail->factor.insert(tail->factor.begin(), factor_from, factor_to);
  tail->coupling.insert(tail->coupling.begin(), coupling_from, coupling_to);
  tail->forward.insert(tail->forward.begin(), forward_from, forward_to);
  tail->first = first;
}

void BlockTridiagonalFactorization::RestoreTail(const Tail& tail) {
  factor_.resize(tail.first);
  coupling_transpose_.resize(tail.first);
  forward_.resize(tail.first);
  factor_.append(tail.factor.begin(), tail.factor.end());
  coupling_transpose_.append(tail.coupling.begin(), tail.coupling.end());
  forward_.append(tail.forward.begin(), tail.forward.end());
}

void BlockTridiagonalFactorization::Solve(std::vector<StateVector>* step) const {
  SolveTail(factor_.size(), step);
}

void BlockTridiagonalFactorization::DropFirst() {
  if (factor_.empty()) return;
  factor_.pop_front();
  coupling_transpose_.pop_front();
  forward_.pop_front();
}

StateMatrix BlockTridiagonalFactorization::LastCovariance() const {
  return InverseFromFactor(factor_.back());
}

StateVector BlockTridiagonalFactorization::LastVariances() const {
  // (L^-T L^-1)_ii = sum_k (L^-T)_ik^2, summed over k in order as
  // InverseFromFactor's product sums it.
  const StateMatrix inverse_transpose = InverseTransposeOfFactor(factor_.back());
  StateVector variances = inverse_transpose.col(0).cwiseAbs2();
  for (int k = 1; k < kStateSize; ++k) variances += inverse_transpose.col(k).cwiseAbs2();
  return variances;
}

void BlockTridiagonalFactorization::MarginalCovariances(
    std::vector<StateMatrix>* covariances) const {
  covariances->resize(factor_.size());
  VisitMarginalCovariances(
      [covariances](std::size_t k, const StateMatrix& sigma) { (*covariances)[k] = sigma; });
}

void BlockTridiagonalFactorization::VisitMarginalCovariances(
    const std::function<void(std::size_t, const StateMatrix&)>& visit, std::size_t first) const {
  const std::size_t n = factor_.size();
  if (n == 0 || first >= n) return;
  // Only Sigma_{k+1} is needed for Sigma_k: the pass keeps one block.
  StateMatrix next = LastCovariance();
  visit(n - 1, next);
  for (std::size_t k = n - 1; k-- > first;) {
    // G_k = S_k^-1 U_k = L_k^-T W_k.
    const StateMatrix inverse_transpose = InverseTransposeOfFactor(factor_[k]);
    const StateMatrix gain = inverse_transpose.lazyProduct(coupling_transpose_[k].transpose());
    const StateMatrix gain_sigma = gain.lazyProduct(next);
    StateMatrix sigma = inverse_transpose.lazyProduct(inverse_transpose.transpose());
    sigma.noalias() += gain_sigma.lazyProduct(gain.transpose());
    next = 0.5 * (sigma + sigma.transpose());
    visit(k, next);
  }
}

bool MarginalizeFirstState(const StateMatrix& h_aa, const StateMatrix& h_ab,
                           const StateMatrix& h_bb, const StateVector& g_a,
                           const StateVector& g_b, const StateVector& x_b,
                           LinearPrior* prior, std::string* error) {
  StateMatrix factor;
  if (!CholeskyFactor(h_aa, &factor)) {
    if (error != nullptr) {
      *error = "cannot marginalize: the information of the leaving state is not positive definite";
    }
    return false;
  }
  // H_ab^T H_aa^-1 H_ab = W^T W and H_ab^T H_aa^-1 g_a = W^T L^-1 g_a, W = L^-1 H_ab.
  const StateMatrix w_transpose = RightSolveTranspose(factor, h_ab.transpose());
  const StateVector z = ForwardSolve(factor, g_a);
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
