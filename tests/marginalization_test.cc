// OldestSamplePrior against an independent dense Schur complement of the
// terms that touch the oldest sample, and its promise of no side effects.
#include "solver/marginalization.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "chain_test_util.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

constexpr std::size_t kSamples = 20;

// A problem of the bundled sample's first samples, started the way the
// window starts them, and its normal equations at those states.
struct Linearized {
  Linearized(const Scenario& scenario, const TactileLog& log, bool oldest_length_held)
      : problem(scenario.model, EstimatorOptions()) {
    problem.SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
    for (std::size_t k = 0; k < kSamples; ++k) {
      AppendLikeTheWindow(scenario.model, log, k, &problem);
    }
    // Away from where the window starts them: there eq. 11 holds to the
    // last bit, and its residual is rounding noise that the closed form and
    // the functors round differently (the whole of nothing); here every
    // residual has a size of its own, and the two must agree to it.
    StateVector offset;
    offset << 1e-3, -2e-3, 0.01, -0.02, 2e-3, -1e-3, 1e-3, 2e-3, 1e-5, -1e-5, 0.1, -0.1;
    problem.sample(0).x += offset;
    problem.sample(1).x -= offset;
    if (oldest_length_held) {
      // l1 of the oldest sample at its lower end and held there (what the
      // active set of a solve leaves, gauss_newton.h).
      ChainSample& a = problem.sample(0);
      a.x(StateIndex::kL) = 0.0;
      a.at_bound[0] = true;
    }
    problem.Linearize(&system);
    ApplyActiveBounds(problem, &system);
  }
  ChainProblem problem;
  BlockTridiagonalSystem system;
};

Linearized Build(bool oldest_length_held) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  return Linearized(scenario, sim.log, oldest_length_held);
}

// The normal equations (24 x 24) of every residual that touches sample 0,
// over samples 0 and 1, built from the registry's Ceres functors
// (VisitResidualBlocks), not from the chain's own linearization.
void DenseFirstPair(const ChainProblem& problem, Eigen::MatrixXd* h, Eigen::VectorXd* g) {
  constexpr int n = 2 * kStateSize;
  h->setZero(n, n);
  g->setZero(n);
  VisitResidualBlocks(problem, problem.options().residuals.huber_width,
                      [&](const std::vector<int>& blocks, double weight,
                          const Eigen::VectorXd& r, const std::vector<BlockJacobian>& j) {
                        if (blocks.front() != 0) return;
                        for (std::size_t p = 0; p < blocks.size(); ++p) {
                          g->segment<kStateSize>(kStateSize * blocks[p]) +=
                              weight * j[p].transpose() * r;
                          for (std::size_t q = 0; q < blocks.size(); ++q) {
                            h->block<kStateSize, kStateSize>(kStateSize * blocks[p],
                                                             kStateSize * blocks[q]) +=
                                weight * j[p].transpose() * j[q];
                          }
                        }
                      });
}

// The Schur complement onto sample 1 of the dense pair's equations, with
// the entries `removed` of sample 0 taken out (a held length: no row, no
// column, no coupling to sample 1). H_aa is inverted densely, on its
// unit-diagonal scaling (the states' units span many orders of magnitude).
void DenseSchur(const Eigen::MatrixXd& h, const Eigen::VectorXd& g, const std::vector<int>& removed,
                StateMatrix* information, StateVector* gradient, StateMatrix* magnitude_h,
                StateVector* magnitude_g) {
  std::vector<int> keep;
  for (int e = 0; e < kStateSize; ++e) {
    if (std::find(removed.begin(), removed.end(), e) == removed.end()) keep.push_back(e);
  }
  const int m = static_cast<int>(keep.size());
  Eigen::MatrixXd h_aa(m, m), h_ab(m, kStateSize);
  Eigen::VectorXd g_a(m);
  for (int i = 0; i < m; ++i) {
    g_a(i) = g(keep[i]);
    for (int j = 0; j < m; ++j) h_aa(i, j) = h(keep[i], keep[j]);
    h_ab.row(i) = h.block(keep[i], kStateSize, 1, kStateSize);
  }
  const StateMatrix h_bb = h.bottomRightCorner<kStateSize, kStateSize>();
  const StateVector g_b = g.tail<kStateSize>();
  const Eigen::VectorXd scale = h_aa.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd h_aa_inverse =
      scale.asDiagonal() * (scale.asDiagonal() * h_aa * scale.asDiagonal()).inverse() *
      scale.asDiagonal();
  const Eigen::MatrixXd k = h_ab.transpose() * h_aa_inverse;  // H_ab^T H_aa^-1
  *information = h_bb - k * h_ab;
  *gradient = g_b - k * g_a;
  // What the differences are measured against: the complement is bounded
  // by H_bb (it is positive semidefinite and below it), so its entry (i, j)
  // by sqrt(H_bb(i, i) H_bb(j, j)); the gradient by its two terms' sizes.
  const StateVector d = h_bb.diagonal().cwiseAbs().cwiseSqrt();
  *magnitude_h = d * d.transpose();
  *magnitude_g = g_b.cwiseAbs() + k.cwiseAbs() * g_a.cwiseAbs();
}

void ExpectPriorNear(const LinearPrior& prior, const StateMatrix& information,
                     const StateVector& gradient, const StateMatrix& magnitude_h,
                     const StateVector& magnitude_g, double relative) {
  for (int i = 0; i < kStateSize; ++i) {
    EXPECT_NEAR(prior.gradient(i), gradient(i), relative * magnitude_g(i)) << "entry " << i;
    for (int j = 0; j < kStateSize; ++j) {
      EXPECT_NEAR(prior.information(i, j), information(i, j), relative * magnitude_h(i, j))
          << "entry (" << i << ", " << j << ")";
    }
  }
}

// A snapshot, bit for bit, of everything OldestSamplePrior reads.
struct Snapshot {
  std::vector<ChainSample> samples;
  std::vector<PairBlocks> pairs;
  bool has_prior = false;
  LinearPrior prior;
  std::vector<StateMatrix> diagonal, upper;
  std::vector<StateVector> gradient;
};

Snapshot Take(const Linearized& l) {
  Snapshot s;
  for (const ChainSample& sample : l.problem.samples()) {
    s.samples.push_back(sample);
    s.pairs.push_back(sample.pair ? *sample.pair : PairBlocks());
  }
  s.has_prior = l.problem.has_prior();
  s.prior = l.problem.prior();
  s.diagonal.assign(l.system.diagonal.begin(), l.system.diagonal.end());
  s.upper.assign(l.system.upper.begin(), l.system.upper.end());
  s.gradient.assign(l.system.gradient.begin(), l.system.gradient.end());
  return s;
}

bool SamePair(const PairBlocks& a, const PairBlocks& b) {
  return SameBits(a.j_a, b.j_a) && SameBits(a.j_b, b.j_b) && SameBits(a.h_aa, b.h_aa) &&
         SameBits(a.h_ab, b.h_ab) && SameBits(a.h_bb, b.h_bb);
}

void ExpectUnchanged(const Snapshot& before, const Snapshot& after) {
  ASSERT_EQ(before.samples.size(), after.samples.size());
  for (std::size_t k = 0; k < before.samples.size(); ++k) {
    const ChainSample &a = before.samples[k], &b = after.samples[k];
    EXPECT_TRUE(SameBits(a.t, b.t) && SameBits(a.reading, b.reading) &&
                SameBits(a.arm_offset, b.arm_offset) &&
                SameBits(a.arm_offset_dot, b.arm_offset_dot) &&
                a.first_of_log == b.first_of_log && SameBits(a.angle_guess, b.angle_guess) &&
                SameBits(a.motion_dt, b.motion_dt) && a.stuck == b.stuck)
        << "sample " << k << "'s fields";
    EXPECT_TRUE(SameBits(a.x, b.x)) << "sample " << k << "'s state";
    EXPECT_EQ(a.outlier, b.outlier) << "sample " << k;
    EXPECT_EQ(a.at_bound, b.at_bound) << "sample " << k;
    EXPECT_EQ(a.pair, b.pair) << "sample " << k << "'s pair blocks (shared)";
    EXPECT_TRUE(SamePair(before.pairs[k], after.pairs[k])) << "sample " << k << "'s pair";
  }
  EXPECT_EQ(before.has_prior, after.has_prior);
  EXPECT_TRUE(SameBits(before.prior.information, after.prior.information));
  EXPECT_TRUE(SameBits(before.prior.gradient, after.prior.gradient));
  EXPECT_TRUE(SameBits(before.prior.linearization_point, after.prior.linearization_point));
  ASSERT_EQ(before.diagonal.size(), after.diagonal.size());
  ASSERT_EQ(before.upper.size(), after.upper.size());
  for (std::size_t k = 0; k < before.diagonal.size(); ++k) {
    EXPECT_TRUE(SameBits(before.diagonal[k], after.diagonal[k])) << "diagonal block " << k;
    EXPECT_TRUE(SameBits(before.gradient[k], after.gradient[k])) << "gradient block " << k;
  }
  for (std::size_t k = 0; k < before.upper.size(); ++k) {
    EXPECT_TRUE(SameBits(before.upper[k], after.upper[k])) << "upper block " << k;
  }
}

// The chain drops the oldest sample only after it has the prior; a helper
// that moved a state, a flag or a block (say, cut the held row in the
// system instead of in a copy) would change the samples that stay.
TEST(Marginalization, OldestSamplePriorLeavesTheProblemAndTheSystemUntouched) {
  for (bool held : {false, true}) {
    SCOPED_TRACE(held ? "a length held" : "no length held");
    const Linearized l = Build(held);
    const Snapshot before = Take(l);
    LinearPrior prior;
    StateMatrix pair_information_b;
    StateVector pair_gradient_b;
    std::string error;
    ASSERT_TRUE(OldestSamplePrior(l.problem, l.system, &prior, &pair_information_b,
                                  &pair_gradient_b, &error))
        << error;
    ExpectUnchanged(before, Take(l));
  }
}

// The prior is H_bb - H_ab^T H_aa^-1 H_ab (and its gradient) of the terms
// that touch the oldest sample: a term missing from H_aa, a pair block of
// the wrong side, or a sign error in g would leave it off by far more
// than rounding.
TEST(Marginalization, ThePriorIsTheDenseSchurComplementOfTheFirstPair) {
  const Linearized l = Build(false);
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  DenseFirstPair(l.problem, &h, &g);
  StateMatrix information, magnitude_h;
  StateVector gradient, magnitude_g;
  DenseSchur(h, g, {}, &information, &gradient, &magnitude_h, &magnitude_g);
  LinearPrior prior;
  StateMatrix pair_information_b;
  StateVector pair_gradient_b;
  std::string error;
  ASSERT_TRUE(OldestSamplePrior(l.problem, l.system, &prior, &pair_information_b,
                                &pair_gradient_b, &error))
      << error;
  ExpectPriorNear(prior, information, gradient, magnitude_h, magnitude_g, 1e-9);
  EXPECT_TRUE(SameBits(prior.linearization_point, l.problem.sample(1).x));
  // What b's block loses with the pair: the pair's share of it, which the
  // prior gives back.
  const StateMatrix h_bb = h.bottomRightCorner<kStateSize, kStateSize>();
  for (int i = 0; i < kStateSize; ++i) {
    for (int j = 0; j < kStateSize; ++j) {
      EXPECT_NEAR(pair_information_b(i, j), h_bb(i, j), 1e-9 * magnitude_h(i, j));
    }
    EXPECT_NEAR(pair_gradient_b(i), g(kStateSize + i), 1e-9 * magnitude_g(i));
  }
}

// A length of the oldest sample held at its bound is known exactly: its
// row of H_ab must be cut, or the prior would carry information the
// constrained problem does not have. The prior must equal the Schur
// complement with that entry removed, and differ from the uncut one.
TEST(Marginalization, AHeldLengthOfTheOldestSampleHasItsCouplingCut) {
  const Linearized l = Build(true);
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  DenseFirstPair(l.problem, &h, &g);
  StateMatrix information, magnitude_h, uncut_information, uncut_magnitude_h;
  StateVector gradient, magnitude_g, uncut_gradient, uncut_magnitude_g;
  DenseSchur(h, g, {StateIndex::kL}, &information, &gradient, &magnitude_h, &magnitude_g);
  DenseSchur(h, g, {}, &uncut_information, &uncut_gradient, &uncut_magnitude_h,
             &uncut_magnitude_g);
  LinearPrior prior;
  StateMatrix pair_information_b;
  StateVector pair_gradient_b;
  std::string error;
  ASSERT_TRUE(OldestSamplePrior(l.problem, l.system, &prior, &pair_information_b,
                                &pair_gradient_b, &error))
      << error;
  ExpectPriorNear(prior, information, gradient, magnitude_h, magnitude_g, 1e-9);
  // The case under test: the cut changes the prior beyond the tolerance.
  const StateMatrix scaled_difference =
      (uncut_information - information).cwiseQuotient(magnitude_h);
  EXPECT_GT(scaled_difference.cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
