// The full solve (gauss_newton.h): the streamed factorization against the
// stored one, the active set of the link ends, and the step halving.
#include "solver/gauss_newton.h"

#include <cmath>
#include <string>
#include <vector>

#include "chain_test_util.h"
#include "gtest/gtest.h"
#include "solver/solver_faults.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

// Without kept normal equations (batch), Solve factorizes each block as it
// is linearized: the same arithmetic, so the same solve to the bit. Cases:
// links long enough (every iteration runs along), links so short that the
// contacts sit at their ends (the active set: those iterations store the
// normal equations), single iterations from a poor start (halved steps),
// and no tolerance at all, so that the last steps are rounding noise that
// raises the cost (no descent).
TEST(GaussNewton, FactorizingAsItLinearizesIsTheSameSolve) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  Model short_links = scenario.model;
  short_links.link_lengths = Eigen::Vector2d(0.3, 0.3);
  const Eigen::Vector2d no_offset(0.0, 0.0), poor_start(0.3, -0.3);
  struct Case {
    const char* name;
    const Model* model;
    Eigen::Vector2d start_offset;
    int iterations_per_solve;
    bool to_rounding;
  };
  for (const Case& c : {Case{"long links", &scenario.model, no_offset, 10, false},
                        Case{"at the link ends", &short_links, no_offset, 10, false},
                        Case{"poor start", &scenario.model, poor_start, 1, false},
                        Case{"to rounding", &scenario.model, no_offset, 50, true},
                        Case{"to rounding at the link ends", &short_links, no_offset, 50, true}}) {
    SCOPED_TRACE(c.name);
    EstimatorOptions options;
    if (c.to_rounding) options.solver.function_tolerance = options.solver.step_tolerance = 0.0;
    Chain kept(*c.model, options), running(*c.model, options);
    running.set_keep_normal_equations(false);
    for (Chain* chain : {&kept, &running}) {
      chain->SetMotionPrior(MixedPrior(*c.model, 30.0, 0.2));
      for (std::size_t k = 0; k < 60; ++k) {
        const TactileSample& s = sim.log.samples[k];
        const Eigen::Vector2d guess = FirstAngleGuess({s.theta1, s.theta2});
        const Eigen::Vector2d start =
            std::isnan(guess(0)) || std::isnan(guess(1)) ? Eigen::Vector2d(2.36, 0.79) : guess;
        chain->Append(s.t, {s.theta1, s.theta2}, c.model->arm_offset, k == 0, start,
                      InitialState(*c.model, start + c.start_offset, c.model->arm_offset));
      }
    }
    int at_bound = 0, no_descent = 0;
    for (int solve = 0; solve < (c.iterations_per_solve == 1 ? 20 : 1); ++solve) {
      ChainSolveResult a, b;
      std::string error;
      ASSERT_TRUE(kept.Solve(c.iterations_per_solve, &a, &error)) << error;
      ASSERT_TRUE(running.Solve(c.iterations_per_solve, &b, &error)) << error;
      EXPECT_EQ(a.iterations, b.iterations);
      EXPECT_EQ(a.termination, b.termination);
      EXPECT_EQ(a.initial_cost, b.initial_cost);
      EXPECT_EQ(a.final_cost, b.final_cost);
      EXPECT_EQ(a.bounds_active, b.bounds_active);
      at_bound += a.bounds_active;
      no_descent += a.termination == SolveTermination::kNoDescent;
      for (std::size_t k = 0; k < kept.size(); ++k) {
        ASSERT_EQ(kept.sample(k).x, running.sample(k).x) << "solve " << solve << " sample " << k;
        EXPECT_EQ(kept.sample(k).at_bound, running.sample(k).at_bound) << "sample " << k;
        EXPECT_EQ(kept.sample(k).outlier, running.sample(k).outlier) << "sample " << k;
      }
      std::vector<StateMatrix> covariance_kept, covariance_running;
      kept.AllCovariances(&covariance_kept);
      running.AllCovariances(&covariance_running);
      for (std::size_t k = 0; k < kept.size(); ++k) {
        ASSERT_EQ(covariance_kept[k], covariance_running[k]) << "sample " << k;
      }
    }
    if (c.model == &short_links) {
      EXPECT_GT(at_bound, 0) << "the case under test";
    }
    if (c.to_rounding) {
      EXPECT_GT(no_descent, 0) << "the case under test";
    }
    if (c.model == &scenario.model) {
      // Solved without them, the chain has no normal equations to
      // marginalize from, whatever it is asked to keep from now on.
      running.set_keep_normal_equations(true);
      std::string error;
      EXPECT_FALSE(running.MarginalizeOldest(&error));
      EXPECT_NE(error.find("keeps no normal equations"), std::string::npos) << error;
      EXPECT_TRUE(kept.MarginalizeOldest(&error)) << error;
    }
  }
}

// An iteration that starts with a length exactly at its bound stores the
// normal equations; where its step leaves the bound, its trial points lie
// inside and are factorized as linearized, over the factorization the
// iteration started with. When no trial descends, the solve ends at the
// iteration's start, and its factorization must be that start's again.
TEST(GaussNewton, ANoDescentAfterTrialsInsideTheBoundsKeepsTheStartsFactorization) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  Chain kept(scenario.model, options), running(scenario.model, options);
  running.set_keep_normal_equations(false);
  for (Chain* chain : {&kept, &running}) {
    chain->SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
    for (std::size_t k = 0; k < 40; ++k) {
      const TactileSample& s = sim.log.samples[k];
      const Eigen::Vector2d guess = FirstAngleGuess({s.theta1, s.theta2});
      const Eigen::Vector2d start =
          std::isnan(guess(0)) || std::isnan(guess(1)) ? Eigen::Vector2d(2.36, 0.79) : guess;
      StateVector x = InitialState(scenario.model, start, scenario.model.arm_offset);
      if (k == 20) x(StateIndex::kL) = 0.0;  // at its bound; the readings put it well inside
      chain->Append(s.t, {s.theta1, s.theta2}, scenario.model.arm_offset, k == 0, start, x);
    }
  }
  ChainSolveResult a, b;
  std::string error;
  ChainFaultsForTesting().reject_every_step_in = 1;
  ASSERT_TRUE(kept.Solve(&a, &error)) << error;
  ChainFaultsForTesting().reject_every_step_in = 1;
  ASSERT_TRUE(running.Solve(&b, &error)) << error;
  ChainFaultsForTesting().reject_every_step_in = 0;
  ASSERT_EQ(a.termination, SolveTermination::kNoDescent);
  ASSERT_EQ(b.termination, SolveTermination::kNoDescent);
  EXPECT_EQ(a.bounds_active, 0) << "the case under test: the step leaves the bound";
  std::vector<StateMatrix> covariance_kept, covariance_running;
  kept.AllCovariances(&covariance_kept);
  running.AllCovariances(&covariance_running);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    ASSERT_EQ(kept.sample(k).x, running.sample(k).x) << "sample " << k;
    ASSERT_EQ(covariance_kept[k], covariance_running[k]) << "sample " << k;
  }
  // And the stored system is these states': marginalizing from it works.
  EXPECT_TRUE(running.MarginalizeOldest(&error)) << error;
}

// Links so short (0.3 m) that the bundled sample's contacts lie past
// their ends, some lengths pushed past them: where the unconstrained step
// would take a length further out, FactorizeWithBounds must hold it (its
// step zero, its row decoupled), and leave every other length free. A rule
// read off the gradient instead of the step, or a held row left coupled,
// fails here.
TEST(GaussNewton, ALengthBeyondItsBoundWhoseStepPointsOutwardsIsHeld) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  Model short_links = scenario.model;
  short_links.link_lengths = Eigen::Vector2d(0.3, 0.3);
  ChainProblem problem(short_links, EstimatorOptions());
  problem.SetMotionPrior(MixedPrior(short_links, 30.0, 0.2));
  for (std::size_t k = 0; k < 40; ++k) AppendLikeTheWindow(short_links, sim.log, k, &problem);
  for (std::size_t k = 0; k < problem.size(); k += 3) {
    problem.sample(k).x(StateIndex::kL) = 1.02 * short_links.link_lengths(0);  // beyond
  }
  BlockTridiagonalSystem system;
  problem.Linearize(&system);
  // The unconstrained step, from the same normal equations.
  BlockTridiagonalFactorization free_factorization;
  std::string error;
  ASSERT_TRUE(free_factorization.Factorize(system, &error)) << error;
  std::vector<StateVector> free_step;
  free_factorization.Solve(&free_step);

  BlockTridiagonalFactorization factorization;
  std::vector<StateVector> step;
  ASSERT_TRUE(FactorizeWithBounds(&problem, &system, &factorization, &step, &error)) << error;
  std::vector<StateMatrix> covariance;
  factorization.MarginalCovariances(&covariance);
  int held_beyond = 0;
  for (std::size_t k = 0; k < problem.size(); ++k) {
    const ChainSample& s = problem.sample(k);
    for (int i = 0; i < 2; ++i) {
      const int e = StateIndex::kL + i;
      const double l = s.x(e), a = short_links.link_lengths(i), dl = free_step[k](e);
      const bool outwards = (l <= 0.0 && dl < 0.0) || (l >= a && dl > 0.0);
      EXPECT_EQ(s.at_bound[i], outwards) << "sample " << k << " l" << i + 1;
      if (!s.at_bound[i]) continue;
      held_beyond += l > a;
      EXPECT_EQ(step[k](e), 0.0) << "sample " << k << " l" << i + 1;
      // Decoupled: only its own unit variance (which the chain zeroes).
      for (int j = 0; j < kStateSize; ++j) {
        EXPECT_EQ(covariance[k](e, j), j == e ? 1.0 : 0.0) << "sample " << k << " entry " << j;
      }
    }
  }
  EXPECT_GT(held_beyond, 0) << "the case under test";
}

// Through the chain: after a solve, a length held at its bound has a zero
// covariance row and column (the problem constrained to the bound), and
// stays exactly at the bound.
TEST(GaussNewton, AHeldLengthHasAZeroCovarianceRow) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  Model short_links = scenario.model;
  short_links.link_lengths = Eigen::Vector2d(0.3, 0.3);
  Chain chain(short_links, EstimatorOptions());
  FeedLikeTheWindow(short_links, sim.log, 30, 1000, 3, &chain);
  int held = 0;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const StateMatrix covariance = chain.Covariance(k);
    for (int i = 0; i < 2; ++i) {
      if (!chain.sample(k).at_bound[i]) continue;
      ++held;
      const int e = StateIndex::kL + i;
      const double l = chain.sample(k).x(e);
      EXPECT_TRUE(l == 0.0 || l == short_links.link_lengths(i)) << "sample " << k;
      EXPECT_EQ(covariance.row(e).cwiseAbs().maxCoeff(), 0.0) << "sample " << k;
      EXPECT_EQ(covariance.col(e).cwiseAbs().maxCoeff(), 0.0) << "sample " << k;
    }
  }
  EXPECT_GT(held, 0) << "the case under test";
}

// A problem from a poor start (angles 0.3 rad off), where a step descends.
void PoorStart(const Scenario& scenario, const TactileLog& log, ChainProblem* problem) {
  problem->SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
  const Eigen::Vector2d guess(2.356194490192345, 0.7853981633974483), offset(0.3, -0.3);
  for (std::size_t k = 0; k < 30; ++k) {
    const TactileSample& s = log.samples[k];
    problem->Append(s.t, {s.theta1, s.theta2}, scenario.model.arm_offset, k == 0, guess,
                    InitialState(scenario.model, guess + offset, scenario.model.arm_offset),
                    false);
  }
}

// When no fraction of the step lowers the cost (every trial rejected by the
// hook), the line search must put the states back bit for bit, and with
// them the start's factorization; the solve ends `no descent`. A trial
// point left behind, or the last trial's factorization kept, fails here.
TEST(GaussNewton, ALineSearchWithoutDescentLeavesTheStatesAsTheyWere) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  ChainProblem problem(scenario.model, EstimatorOptions()), twin(scenario.model, EstimatorOptions()),
      free(scenario.model, EstimatorOptions());
  for (ChainProblem* p : {&problem, &twin, &free}) PoorStart(scenario, sim.log, p);
  GaussNewtonWorkspace workspace, twin_workspace, free_workspace;
  ChainSolveResult result, twin_result, free_result;
  std::string error;

  // Without the hook the first step descends: the case under test.
  ASSERT_TRUE(GaussNewtonSolver(&free, &free_workspace, false, true).Solve(1, &free_result, &error))
      << error;
  ASSERT_LT(free_result.final_cost, free_result.initial_cost);

  ChainFaultsForTesting().reject_every_step_in = 1;
  const bool solved = GaussNewtonSolver(&problem, &workspace, false, true).Solve(10, &result, &error);
  ChainFaultsForTesting().reject_every_step_in = 0;
  ASSERT_TRUE(solved) << error;
  EXPECT_EQ(result.termination, SolveTermination::kNoDescent);
  EXPECT_EQ(result.iterations, 1);
  EXPECT_EQ(result.final_cost, result.initial_cost);
  // The twin, not solved at all (no iteration: the start's factorization).
  ASSERT_TRUE(GaussNewtonSolver(&twin, &twin_workspace, false, true).Solve(0, &twin_result, &error))
      << error;
  EXPECT_EQ(result.initial_cost, twin_result.initial_cost);
  for (std::size_t k = 0; k < problem.size(); ++k) {
    EXPECT_TRUE(SameBits(problem.sample(k).x, twin.sample(k).x)) << "sample " << k;
    EXPECT_EQ(problem.sample(k).at_bound, twin.sample(k).at_bound) << "sample " << k;
    EXPECT_EQ(problem.sample(k).outlier, twin.sample(k).outlier) << "sample " << k;
    EXPECT_TRUE(SameBits(workspace.linear.system.diagonal[k], twin_workspace.linear.system.diagonal[k]))
        << "sample " << k;
  }
  EXPECT_TRUE(SameBits(workspace.linear.factorization.LastCovariance(),
                       twin_workspace.linear.factorization.LastCovariance()));
}

}  // namespace
}  // namespace internal
}  // namespace cradle
