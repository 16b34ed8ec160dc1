#include "solver/block_tridiagonal.h"

#include <limits>
#include <random>

#include "Eigen/Dense"
#include "gtest/gtest.h"

namespace cradle {
namespace {

// The block tridiagonal system as one dense matrix and vector.
void Dense(const BlockTridiagonalSystem& system, Eigen::MatrixXd* h, Eigen::VectorXd* g) {
  const int n = static_cast<int>(system.diagonal.size()), s = kStateSize;
  h->setZero(n * s, n * s);
  g->setZero(n * s);
  for (int k = 0; k < n; ++k) {
    const int o = k * s;
    h->block(o, o, s, s) = system.diagonal[k];
    g->segment(o, s) = system.gradient[k];
    if (k + 1 < n) {
      h->block(o, o + s, s, s) = system.upper[k];
      h->block(o + s, o, s, s) = system.upper[k].transpose();
    }
  }
}

// A random chain of n states: H = J^T J + I/10 from random unary and binary
// blocks, and the same matrix densely.
void RandomChain(std::size_t n, unsigned seed, BlockTridiagonalSystem* system,
                 Eigen::MatrixXd* dense_h, Eigen::VectorXd* dense_g) {
  std::mt19937 engine(seed);
  std::normal_distribution<double> normal;
  auto random_matrix = [&](int rows, int cols) {
    Eigen::MatrixXd m(rows, cols);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = normal(engine);
    return m;
  };
  system->Resize(n);
  const int s = kStateSize;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::MatrixXd j = random_matrix(4, s);
    const StateMatrix h = j.transpose() * j + 0.1 * StateMatrix::Identity();
    const StateVector g = random_matrix(s, 1);
    system->diagonal[k] += h;
    system->gradient[k] += g;
    if (k + 1 < n) {
      const Eigen::MatrixXd j_a = random_matrix(6, s), j_b = random_matrix(6, s);
      system->diagonal[k] += j_a.transpose() * j_a;
      system->upper[k] += j_a.transpose() * j_b;
      system->diagonal[k + 1] += j_b.transpose() * j_b;
    }
  }
  Dense(*system, dense_h, dense_g);
}

TEST(BlockTridiagonal, SolveAndCovariancesMatchTheDenseInverse) {
  BlockTridiagonalSystem system;
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  RandomChain(7, 3, &system, &h, &g);
  BlockTridiagonalFactorization factorization;
  std::string error;
  ASSERT_TRUE(factorization.Factorize(system, &error)) << error;
  std::vector<StateVector> step;
  factorization.Solve(&step);
  const Eigen::VectorXd dense_step = h.ldlt().solve(-g);
  const Eigen::MatrixXd dense_inverse = h.inverse();
  std::vector<StateMatrix> covariances;
  factorization.MarginalCovariances(&covariances);
  for (std::size_t k = 0; k < 7; ++k) {
    const int o = static_cast<int>(k) * kStateSize;
    EXPECT_LT((step[k] - dense_step.segment(o, kStateSize)).norm(), 1e-9 * dense_step.norm());
    const StateMatrix expected = dense_inverse.block(o, o, kStateSize, kStateSize);
    EXPECT_LT((covariances[k] - expected).norm(), 1e-9 * expected.norm()) << k;
  }
  EXPECT_LT((factorization.LastCovariance() - covariances.back()).norm(), 1e-12);
  // The variances alone are the covariance's diagonal to the bit (the
  // incremental update's relinearization test uses them).
  const StateVector variances = factorization.LastVariances();
  const StateMatrix last = factorization.LastCovariance();
  for (int i = 0; i < kStateSize; ++i) EXPECT_EQ(variances(i), last(i, i)) << i;
}

TEST(BlockTridiagonal, RefactorizingTheTailMatchesTheDenseSolution) {
  // What the incremental update does: blocks from k on change (a
  // relinearized sample), then only the gradient from j on (a moved prior
  // point); the factorization is redone from k, the forward vectors from j,
  // and the newest `count` steps are back-substituted.
  BlockTridiagonalSystem system;
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  RandomChain(9, 5, &system, &h, &g);
  BlockTridiagonalFactorization factorization;
  std::string error;
  ASSERT_TRUE(factorization.Factorize(system, &error)) << error;
  const std::size_t changed_from = 4, gradient_from = 2, count = 3;
  // New pair terms from block changed_from - 1 on (they change that block,
  // its coupling and every later block), then new gradients from
  // gradient_from on.
  std::mt19937 engine(8);
  std::normal_distribution<double> normal;
  const auto random = [&](auto* m) {
    for (int i = 0; i < m->size(); ++i) m->data()[i] = normal(engine);
  };
  for (std::size_t k = changed_from - 1; k + 1 < 9; ++k) {
    Eigen::Matrix<double, 6, kStateSize> j_a, j_b;
    random(&j_a);
    random(&j_b);
    system.diagonal[k] += j_a.transpose() * j_a;
    system.upper[k] += j_a.transpose() * j_b;
    system.diagonal[k + 1] += j_b.transpose() * j_b;
  }
  ASSERT_TRUE(factorization.FactorizeFrom(system, changed_from - 1, &error)) << error;
  for (std::size_t k = gradient_from; k < 9; ++k) {
    StateVector shift;
    random(&shift);
    system.gradient[k] += shift;
  }
  factorization.ForwardFrom(system, gradient_from);
  // The dense system of what `system` now holds.
  Eigen::MatrixXd dense_h;
  Eigen::VectorXd dense_g;
  Dense(system, &dense_h, &dense_g);
  const Eigen::VectorXd dense_step = dense_h.ldlt().solve(-dense_g);
  std::vector<StateVector> step(9, StateVector::Constant(7.0));
  factorization.SolveTail(count, &step);
  for (std::size_t k = 0; k < 9; ++k) {
    const int o = static_cast<int>(k) * kStateSize;
    if (k < 9 - count) {
      EXPECT_EQ(step[k], StateVector::Constant(7.0)) << k;  // left as it was
    } else {
      EXPECT_LT((step[k] - dense_step.segment(o, kStateSize)).norm(), 1e-9 * dense_step.norm())
          << k;
    }
  }
  EXPECT_LT((factorization.SolveLast() - step.back()).norm(), 1e-12 * dense_step.norm());
  const Eigen::MatrixXd dense_inverse = dense_h.inverse();
  EXPECT_LT((factorization.LastCovariance() -
             dense_inverse.bottomRightCorner(kStateSize, kStateSize))
                .norm(),
            1e-9 * dense_inverse.norm());
  // Every block's marginal covariance, the refactorized ones and the kept
  // ones before them, and the whole step.
  std::vector<StateMatrix> covariances;
  factorization.MarginalCovariances(&covariances);
  factorization.Solve(&step);
  for (std::size_t k = 0; k < 9; ++k) {
    const int o = static_cast<int>(k) * kStateSize;
    const StateMatrix expected = dense_inverse.block(o, o, kStateSize, kStateSize);
    EXPECT_LT((covariances[k] - expected).norm(), 1e-9 * expected.norm()) << k;
    EXPECT_LT((step[k] - dense_step.segment(o, kStateSize)).norm(), 1e-9 * dense_step.norm())
        << k;
  }
}

TEST(BlockTridiagonal, MarginalizingTheFirstStateIsExactOnALinearProblem) {
  // Eliminate state 0 into a prior on state 1; the reduced system must give
  // the same solution and covariances for states 1.. as the full one.
  BlockTridiagonalSystem full;
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  RandomChain(5, 11, &full, &h, &g);
  // The part of H_11 that comes from terms shared with state 0 is, in this
  // construction, unknown; split it off the way the estimator does: here the
  // whole coupling block and a share of H_11 belong to state 0's terms.
  const StateMatrix h_bb_shared = full.upper[0].transpose() * full.diagonal[0].inverse() *
                                      full.upper[0] + 0.5 * StateMatrix::Identity();
  LinearPrior prior;
  std::string error;
  const StateVector x_b = StateVector::Constant(0.3);
  ASSERT_TRUE(MarginalizeFirstState(full.diagonal[0], full.upper[0], h_bb_shared,
                                    full.gradient[0], StateVector::Zero(), x_b, &prior, &error))
      << error;
  BlockTridiagonalSystem reduced;
  reduced.Resize(4);
  for (std::size_t k = 0; k < 4; ++k) {
    reduced.diagonal[k] = full.diagonal[k + 1];
    reduced.gradient[k] = full.gradient[k + 1];
    if (k < 3) reduced.upper[k] = full.upper[k + 1];
  }
  // Remove the shared part from H_11 and add the prior in its place (the
  // prior is taken at x = x_b, the same point as the dense problem's zero,
  // so its gradient enters as is).
  reduced.diagonal[0] += prior.information - h_bb_shared;
  reduced.gradient[0] += prior.gradient;
  BlockTridiagonalFactorization factorization;
  ASSERT_TRUE(factorization.Factorize(reduced, &error)) << error;
  std::vector<StateVector> step;
  factorization.Solve(&step);
  std::vector<StateMatrix> covariances;
  factorization.MarginalCovariances(&covariances);
  const Eigen::VectorXd dense_step = h.ldlt().solve(-g);
  const Eigen::MatrixXd dense_inverse = h.inverse();
  for (std::size_t k = 0; k < 4; ++k) {
    const int o = static_cast<int>(k + 1) * kStateSize;
    EXPECT_LT((step[k] - dense_step.segment(o, kStateSize)).norm(), 1e-9 * dense_step.norm());
    const StateMatrix expected = dense_inverse.block(o, o, kStateSize, kStateSize);
    EXPECT_LT((covariances[k] - expected).norm(), 1e-9 * expected.norm()) << k;
  }
}

TEST(BlockTridiagonal, ReportsAnIndefiniteSystem) {
  BlockTridiagonalSystem system;
  system.Resize(3);
  for (auto& d : system.diagonal) d = StateMatrix::Identity();
  system.diagonal[2](4, 4) = -1.0;
  BlockTridiagonalFactorization factorization;
  std::string error;
  EXPECT_FALSE(factorization.Factorize(system, &error));
  EXPECT_NE(error.find("not positive definite at state 2"), std::string::npos) << error;
  LinearPrior prior;
  EXPECT_FALSE(MarginalizeFirstState(system.diagonal[2], StateMatrix::Zero(),
                                     StateMatrix::Identity(), StateVector::Zero(),
                                     StateVector::Zero(), StateVector::Zero(), &prior, &error));
  EXPECT_NE(error.find("cannot marginalize"), std::string::npos) << error;
  system.diagonal[2](4, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(factorization.Factorize(system, &error));
  EXPECT_NE(error.find("not positive definite at state 2"), std::string::npos) << error;
  // A NaN off the diagonal, in the coupling of blocks 0 and 1, reaches
  // block 1's pivots through its Schur complement.
  system.diagonal[2](4, 4) = 1.0;
  ASSERT_TRUE(factorization.Factorize(system, &error)) << error;
  system.upper[0](3, 7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(factorization.Factorize(system, &error));
  EXPECT_NE(error.find("not positive definite at state 1"), std::string::npos) << error;
  EXPECT_FALSE(MarginalizeFirstState(StateMatrix::Identity(), system.upper[0],
                                     StateMatrix::Identity(), StateVector::Zero(),
                                     StateVector::Zero(), StateVector::Zero(), &prior, &error) &&
               prior.information.allFinite())
      << "a NaN coupling must not give a finite prior";
}

}  // namespace
}  // namespace cradle
