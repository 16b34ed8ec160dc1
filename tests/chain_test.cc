// The chain solver against Ceres itself: the same residual blocks handed to
// ceres::Solver and ceres::Covariance must give the same solution and the
// same marginal covariances as the block-tridiagonal Gauss-Newton.
#include "solver/chain.h"

#include "solver/arm_offset_rate.h"
#include "solver/sample_start.h"
#include "solver/solver_faults.h"

#include <functional>
#include <random>

#include "ceres/ceres.h"
#include "chain_test_util.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

// With the robust loss on, an outlier reading (|r| > width sigma) enters
// the normal equations with the Huber weight rho'(r^2) = width / |r| (its
// Gauss-Newton curvature; Huber's rho'' < 0 makes Ceres drop its second-order
// correction too), so the covariances must match ceres::Covariance with a
// ceres::HuberLoss on the same readings.
void ExpectChainMatchesCeres(const char* scenario_file, std::size_t n, double huber_width,
                             int expected_min_outliers) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled(scenario_file, &scenario);
  EstimatorOptions options;
  options.residuals.huber_width = huber_width;
  options.solver.max_iterations = 50;
  options.solver.function_tolerance = 1e-15;
  Chain chain(scenario.model, options);
  chain.SetMotionPrior(MixedPrior(scenario.model, 20.0, 0.3));
  StateVector previous = StateVector::Zero();
  const auto offset_of = [&](std::size_t k) {
    return sim.log.samples[k].has_arm_offset() ? sim.log.samples[k].arm_offset
                                               : scenario.model.arm_offset;
  };
  for (std::size_t k = 0; k < n; ++k) {
    const TactileSample& s = sim.log.samples[k];
    const std::array<double, 2> reading = {s.theta1, s.theta2};
    const Eigen::Vector2d guess = FirstAngleGuess(
        {2.356194490192345 + 0.01, 0.7853981633974483 - 0.01});
    const StateVector x =
        k == 0 ? InitialState(scenario.model, guess, offset_of(k))
               : PredictState(scenario.model, previous, s.t - sim.log.samples[k - 1].t, offset_of(k));
    chain.Append(s.t, reading, offset_of(k), k == 0, guess, x);
    previous = x;
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    chain.SetArmOffsetRate(k, (offset_of(k + 1) - offset_of(k)) /
                                  (sim.log.samples[k + 1].t - sim.log.samples[k].t));
  }

  // The same problem in Ceres, from the same starting states.
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  std::vector<StateVector> x;
  AddToCeresProblem(chain, huber_width, &x, &problem);
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(chain.Solve(&result, &error)) << error;
  SCOPED_TRACE(std::string("chain: ") + SolveTerminationName(result.termination) + " after " +
               std::to_string(result.iterations) + " iterations");
  int outliers = 0;
  for (std::size_t k = 0; k < n; ++k) {
    outliers += chain.sample(k).outlier[0] + chain.sample(k).outlier[1];
  }
  EXPECT_GE(outliers, expected_min_outliers) << "the log must exercise the robust loss";

  // Ceres, started from the same states, must not find a lower cost, and
  // started from our solution must find nothing left to improve.
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 200;
  solver_options.function_tolerance = 1e-16;
  solver_options.gradient_tolerance = 1e-16;
  solver_options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  double our_cost = 0.0;
  for (std::size_t k = 0; k < n; ++k) x[k] = chain.sample(k).x;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &our_cost, nullptr, nullptr, nullptr);
  EXPECT_LE(our_cost, summary.final_cost * (1.0 + 1e-9));
  ceres::Solve(solver_options, &problem, &summary);
  EXPECT_NEAR(summary.final_cost, our_cost, 1e-9 * our_cost);

  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  // In raw units the information's eigenvalues span 1e-2 (an acceleration
  // seen through a few readings) to 1e16 (the constant-acceleration
  // prior's position row over 5 ms): beyond Ceres' default limit for its
  // unscaled SVD, though the entries themselves are well determined (the
  // chain's Cholesky is invariant to the states' scaling) and the stds
  // below must agree to 1e-4.
  covariance_options.min_reciprocal_condition_number = 1e-20;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (std::size_t k = 0; k < n; ++k) blocks.emplace_back(x[k].data(), x[k].data());
  ASSERT_TRUE(covariance.Compute(blocks, &problem));
  for (std::size_t k = 0; k < n; ++k) {
    const StateVector& ours = chain.sample(k).x;
    StateMatrix ceres_covariance;
    covariance.GetCovarianceBlock(x[k].data(), x[k].data(), ceres_covariance.data());
    // Where the cost is flat (a rate seen by few readings) both optimizers
    // stop a little apart; measure the difference in standard deviations.
    for (int i = 0; i < kStateSize; ++i) {
      EXPECT_NEAR(ours(i), x[k](i), 1e-3 * std::sqrt(ceres_covariance(i, i)))
          << "sample " << k << " entry " << i;
    }
    const StateMatrix our_covariance = chain.Covariance(k);
    // Compare entry-wise std (the slip entries span 1e-12..1e-2).
    for (int i = 0; i < kStateSize; ++i) {
      EXPECT_NEAR(std::sqrt(our_covariance(i, i)), std::sqrt(ceres_covariance(i, i)),
                  1e-4 * std::sqrt(ceres_covariance(i, i)) + 1e-12)
          << "sample " << k << " entry " << i;
    }
  }
}

TEST(Chain, MatchesCeresSolverAndCovariance) { ExpectChainMatchesCeres("sample_async.yaml", 40, 0.0, 0); }

TEST(Chain, MatchesCeresWithTheRobustLossOnOutliers) {
  // The bundled sample has 2 % outliers up to 0.2 rad against 1 degree noise.
  ExpectChainMatchesCeres("sample.yaml", 100, 3.0, 1);
}

// The inverse of an information matrix, computed on its unit-diagonal
// scaling D^-1/2 H D^-1/2: the states' units span many orders of magnitude
// (slip in um, accelerations in rad/s^2), and unscaled LU would lose digits
// the factorization under test does not.
Eigen::MatrixXd ScaledInverse(const Eigen::MatrixXd& information) {
  const Eigen::VectorXd scale = information.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = scale.asDiagonal() * information * scale.asDiagonal();
  return scale.asDiagonal() * scaled.inverse() * scale.asDiagonal();
}

// An incremental update reports the window's cost at the linearization
// points from the block costs it kept; each must be the block's cost now,
// after marginalizations (the first block's pair leaves, the prior comes),
// relinearizations, new samples, a full solve and a new motion prior: the cost Ceres
// evaluates, plus the marginalization prior.
TEST(Chain, IncrementalUpdatesReportTheWindowsCost) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  EstimatorOptions options;
  Chain chain(scenario.model, options);
  chain.set_incremental(true);
  chain.SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
  int incremental = 0;
  const auto check = [&](const ChainSolveResult& result) {
    double expected = CeresCost(chain, options.residuals.huber_width);
    if (chain.has_prior()) {
      const LinearPrior& prior = chain.prior();
      const StateVector delta = chain.sample(0).x - prior.linearization_point;
      expected += prior.gradient.dot(delta) + 0.5 * delta.dot(prior.information * delta);
    }
    incremental += result.incremental ? 1 : 0;
    ASSERT_NEAR(result.final_cost, expected, 1e-9 * std::abs(expected))
        << "sample " << chain.size() << (result.incremental ? ", incremental" : ", full solve");
  };
  FeedLikeTheWindow(scenario.model, sim.log, 100, 30, 2, &chain, true, 0, check);
  // One full solve (as when an update leaves the incremental region), whose
  // linearization the next updates keep.
  FeedLikeTheWindow(scenario.model, sim.log, 101, 30, 2, &chain, false, 100, check);
  FeedLikeTheWindow(scenario.model, sim.log, 150, 30, 2, &chain, true, 101, check);
  chain.SetMotionPrior(MixedPrior(scenario.model, 90.0, 0.6));
  FeedLikeTheWindow(scenario.model, sim.log, 200, 30, 2, &chain, true, 150, check);
  EXPECT_GT(incremental, 150);
}

// After incremental updates every estimate is its linearization point plus
// the Gauss-Newton step of the whole window, though an update
// back-substitutes only the samples it checks: asked newest first (as a
// control loop asks), then the older ones, each equals x + step from the
// dense normal equations.
TEST(Chain, IncrementalEstimatesCarryTheWholeWindowsStep) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  for (const std::size_t n : {std::size_t{61}, std::size_t{87}, std::size_t{123}})
  for (const bool new_prior : {false, true}) {
    SCOPED_TRACE(new_prior ? "the last update after a new motion prior" : "one prior");
    Chain chain(scenario.model, options);
    chain.set_incremental(true);
    chain.SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
    FeedLikeTheWindow(scenario.model, sim.log, n - 1, 30, 1, &chain, true);
    // A new PSD refactorizes the whole window in the next update.
    if (new_prior) chain.SetMotionPrior(MixedPrior(scenario.model, 90.0, 0.6));
    FeedLikeTheWindow(scenario.model, sim.log, n, 30, 1, &chain, true, n - 1);
    ASSERT_TRUE(chain.pending_steps()) << n;
    const Eigen::MatrixXd information = DenseInformation(chain, options.residuals.huber_width);
    // Solved on the unit-diagonal scaling with iterative refinement: the
    // slip terms (std 1e-6 m) make the system stiff.
    const Eigen::VectorXd gradient = DenseGradient(chain, options.residuals.huber_width);
    const Eigen::VectorXd scale = information.diagonal().cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd scaled = scale.asDiagonal() * information * scale.asDiagonal();
    const Eigen::VectorXd rhs = -(scale.asDiagonal() * gradient);
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(scaled);
    Eigen::VectorXd scaled_step = lu.solve(rhs);
    for (int refinement = 0; refinement < 3; ++refinement) {
      scaled_step += lu.solve(rhs - scaled * scaled_step);
    }
    const Eigen::VectorXd step = scale.asDiagonal() * scaled_step;
    double largest_step = 0.0, worst = 0.0;
    for (std::size_t i = chain.size(); i-- > 0;) {
      const StateVector estimate = chain.Estimate(i);
      const StateMatrix covariance = chain.Covariance(i);
      for (int e = 0; e < kStateSize; ++e) {
        const double sigma = std::sqrt(covariance(e, e));
        const double expected_step = step(kStateSize * static_cast<int>(i) + e);
        largest_step = std::max(largest_step, std::abs(expected_step) / sigma);
        worst = std::max(worst,
                         std::abs(estimate(e) - chain.sample(i).x(e) - expected_step) / sigma);
      }
    }
    EXPECT_LT(worst, 1e-6) << "after " << n << " samples";
    // Not vacuous: the older samples do carry steps.
    EXPECT_GT(largest_step, 1e-4) << "after " << n << " samples";
  }
}

// A restart (a sensor's return after a gap) on a window whose estimates
// carry pending incremental steps: every estimate of the angle moves by
// the one step that brings the newest to the reading, the other angle's
// entries stay where they were, and restarting both angles lands both on
// their readings (the pending steps counted once, not again).
TEST(Chain, ARestartMovesTheEstimatesOnceWithTheirPendingSteps) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  for (const bool both : {false, true}) {
    Chain chain(scenario.model, EstimatorOptions());
    chain.set_incremental(true);
    chain.SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
    FeedLikeTheWindow(scenario.model, sim.log, 87, 30, 1, &chain, true);
    ASSERT_TRUE(chain.pending_steps()) << "the case under test";
    const std::size_t n = chain.size();
    std::vector<StateVector> before(n);
    double largest_pending = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      before[k] = chain.Estimate(k);
      largest_pending = std::max(largest_pending, (before[k] - chain.sample(k).x).cwiseAbs().maxCoeff());
    }
    ASSERT_GT(largest_pending, 1e-9) << "the case under test: pending steps";
    const double reading0 = before[n - 1](StateIndex::kTheta) + 0.3;
    const double reading1 = before[n - 1](StateIndex::kTheta + 1) - 0.2;
    chain.RestartAngle(0, reading0);
    if (both) chain.RestartAngle(1, reading1);
    EXPECT_NEAR(chain.Estimate(n - 1)(StateIndex::kTheta), reading0, 1e-12);
    if (both) {
      EXPECT_NEAR(chain.Estimate(n - 1)(StateIndex::kTheta + 1), reading1, 1e-12);
    }
    for (std::size_t k = 0; k < n; ++k) {
      const StateVector x = chain.Estimate(k);
      EXPECT_NEAR(x(StateIndex::kTheta) - before[k](StateIndex::kTheta), 0.3, 1e-12) << k;
      for (int e : {StateIndex::kThetaDot, StateIndex::kThetaDot + 1, StateIndex::kSlip,
                    StateIndex::kSlip + 1}) {
        EXPECT_EQ(x(e), before[k](e)) << "sample " << k << ", entry " << e;
      }
      if (!both) {
        EXPECT_EQ(x(StateIndex::kTheta + 1), before[k](StateIndex::kTheta + 1)) << k;
      }
    }
  }
}

// After marginalizations, the covariance of every window sample is the
// dense inverse of that window's linearized problem with its prior (a
// factorization indexed by the samples it was built from, not shifted by
// the ones that left).
TEST(Chain, WindowCovariancesAfterMarginalizationEqualTheDenseInverse) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  for (const bool incremental : {false, true})
  for (const std::size_t n : {std::size_t{14}, std::size_t{60}, std::size_t{97}}) {
    SCOPED_TRACE(incremental ? "incremental" : "full re-solves");
    Chain fresh(scenario.model, options);
    fresh.set_incremental(incremental);
    fresh.SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
    FeedLikeTheWindow(scenario.model, sim.log, n, 12, 2, &fresh, incremental);
    ASSERT_TRUE(fresh.factorized());
    ASSERT_EQ(fresh.size(), 12u);
    ASSERT_TRUE(fresh.has_prior());
    const Eigen::MatrixXd covariance =
        ScaledInverse(DenseInformation(fresh, options.residuals.huber_width));
    std::vector<StateMatrix> all;
    fresh.AllCovariances(&all);
    for (std::size_t i = 0; i < fresh.size(); ++i) {
      const StateMatrix expected =
          covariance.block<kStateSize, kStateSize>(kStateSize * i, kStateSize * i);
      const StateMatrix ours = fresh.Covariance(i);
      for (int e = 0; e < kStateSize; ++e) {
        const double sigma = std::sqrt(expected(e, e));
        EXPECT_NEAR(std::sqrt(ours(e, e)), sigma, 1e-6 * sigma + 1e-15)
            << "after " << n << " samples, window sample " << i << " entry " << e;
        EXPECT_NEAR(std::sqrt(all[i](e, e)), sigma, 1e-6 * sigma + 1e-15);
      }
      // The whole block, relative to its scale.
      EXPECT_LT((ours - expected).norm(), 1e-6 * expected.norm()) << "window sample " << i;
    }
  }
}

// A model switch makes the marginalization prior forget that angle's
// acceleration and nothing else: its Schur complement, whose inverse is the
// old prior's inverse without that entry.
TEST(Chain, AModelSwitchDropsTheAccelerationFromThePrior) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  Chain chain(scenario.model, options);
  const MotionPrior mixed = MixedPrior(scenario.model, 30.0, 0.2);
  chain.SetMotionPrior(mixed);
  FeedLikeTheWindow(scenario.model, sim.log, 60, 12, 2, &chain, false);
  ASSERT_TRUE(chain.has_prior());
  const LinearPrior before = chain.prior();
  MotionPrior velocity = mixed;
  velocity.model[0] = MotionModel::kConstantVelocity;
  chain.SetMotionPrior(velocity);
  const LinearPrior& after = chain.prior();
  const int e = StateIndex::kThetaDdot;
  EXPECT_EQ(after.information.row(e).norm(), 0.0);
  EXPECT_EQ(after.information.col(e).norm(), 0.0);
  EXPECT_EQ(after.gradient(e), 0.0);
  // For any other entries, the new quadratic is the old one minimized over
  // the acceleration, up to one constant.
  const auto quadratic = [](const LinearPrior& p, const StateVector& d) {
    return p.gradient.dot(d) + 0.5 * d.dot(p.information * d);
  };
  std::mt19937 engine(3);
  std::normal_distribution<double> normal;
  double constant = std::nan("");
  for (int trial = 0; trial < 4; ++trial) {
    StateVector d;
    for (int i = 0; i < kStateSize; ++i) d(i) = 1e-3 * normal(engine);
    d(e) = 0.0;
    // The old quadratic's minimum over d_e.
    d(e) = -(before.information.row(e).dot(d) + before.gradient(e)) / before.information(e, e);
    const double minimized = quadratic(before, d);
    d(e) = 0.0;
    const double difference = minimized - quadratic(after, d);
    if (trial == 0) constant = difference;
    EXPECT_NEAR(difference, constant, 1e-9 * (std::abs(minimized) + 1.0)) << "trial " << trial;
  }
  // The angle held at zero now; the chain still solves.
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(chain.Solve(&result, &error)) << error;
  EXPECT_LT(std::abs(chain.sample(chain.size() - 1).x(e)), 1e-6);
}

// Marginalizing when the next sample's length is held at a bound
// refactorizes what remains (the prior keeps the coupling the held row had
// cut). Where that fails the chain must be as it was: every sample's state
// and flags where they were (not shifted by the sample put back), the
// prior, and what RevertSolve restores.
TEST(Chain, AFailedRefactorizationAtALinkEndLeavesTheChainAsItWas) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  Model short_links = scenario.model;
  short_links.link_lengths = Eigen::Vector2d(0.3, 0.3);  // the contacts beyond the link ends
  EstimatorOptions options;
  Chain chain(short_links, options), twin(short_links, options);
  for (Chain* c : {&chain, &twin}) {
    c->set_incremental(true);
    FeedLikeTheWindow(short_links, sim.log, 40, 1000, 3, c, true);
  }
  ASSERT_TRUE(chain.sample(1).at_bound[0] || chain.sample(1).at_bound[1])
      << "the case under test: the next sample's length held";
  const std::vector<StateVector> states = chain.states();
  ChainFaultsForTesting().fail_factorization_in = 1;
  std::string error;
  EXPECT_FALSE(chain.MarginalizeOldest(&error));
  ChainFaultsForTesting().fail_factorization_in = 0;
  ASSERT_EQ(chain.size(), twin.size());
  for (std::size_t k = 0; k < chain.size(); ++k) {
    EXPECT_EQ(chain.sample(k).t, twin.sample(k).t);
    EXPECT_EQ(chain.sample(k).x, states[k]) << "sample " << k;
    EXPECT_EQ(chain.sample(k).at_bound, twin.sample(k).at_bound) << "sample " << k;
    EXPECT_EQ(chain.sample(k).outlier, twin.sample(k).outlier) << "sample " << k;
  }
  EXPECT_EQ(chain.has_prior(), twin.has_prior());
  // Undoing the last solve and going on gives what the twin, which never
  // tried to marginalize, gives.
  chain.RevertSolve();
  twin.RevertSolve();
  for (Chain* c : {&chain, &twin}) {
    FeedLikeTheWindow(short_links, sim.log, 45, 1000, 3, c, true, 40);
  }
  for (std::size_t k = 0; k < chain.size(); ++k) {
    EXPECT_EQ(chain.Estimate(k), twin.Estimate(k)) << "sample " << k;
  }
}

// From a poor start (angles 0.3 rad off, where eq. 11 is far from linear),
// single Gauss-Newton iterations: no accepted step may raise the cost, and
// the reported costs are the costs of the states the chain holds.
TEST(Chain, EveryStepIsCheckedEvenWithOneIterationPerSolve) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  Chain chain(scenario.model, options);
  chain.SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
  const Eigen::Vector2d offset(0.3, -0.3);
  for (std::size_t k = 0; k < 30; ++k) {
    const TactileSample& s = sim.log.samples[k];
    const std::array<double, 2> reading = {s.theta1, s.theta2};
    const Eigen::Vector2d guess = FirstAngleGuess({2.356194490192345, 0.7853981633974483});
    chain.Append(s.t, reading, scenario.model.arm_offset, k == 0, guess,
                 InitialState(scenario.model, guess + offset, scenario.model.arm_offset));
  }
  std::string error;
  double previous = CeresCost(chain, options.residuals.huber_width);
  int no_descent = 0, stepped = 0;
  for (int solve = 0; solve < 12; ++solve) {
    ChainSolveResult result;
    ASSERT_TRUE(chain.Solve(1, &result, &error)) << error;
    const double now = CeresCost(chain, options.residuals.huber_width);
    EXPECT_NEAR(result.initial_cost, previous, 1e-9 * previous) << "solve " << solve;
    EXPECT_NEAR(result.final_cost, now, 1e-9 * now) << "solve " << solve;
    EXPECT_LE(now, previous) << "solve " << solve;
    EXPECT_EQ(result.iterations, 1);
    no_descent += result.termination == SolveTermination::kNoDescent;
    stepped += now < previous;
    EXPECT_NE(result.termination == SolveTermination::kConverged, now < previous);
    previous = now;
  }
  EXPECT_GT(stepped, 3);
  (void)no_descent;
}

// Normal equations from an earlier solve are not the current states':
// after solves without them, marginalizing fails until a solve keeps them.
TEST(Chain, NoStaleNormalEquationsAfterSolvesWithoutThem) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  Chain chain(scenario.model, options);
  chain.SetMotionPrior(MixedPrior(scenario.model, 30.0, 0.2));
  for (std::size_t k = 0; k < 30; ++k) {
    const TactileSample& s = sim.log.samples[k];
    const Eigen::Vector2d start(2.36, 0.79);
    chain.Append(s.t, {s.theta1, s.theta2}, scenario.model.arm_offset, k == 0, start,
                 InitialState(scenario.model, start, scenario.model.arm_offset));
  }
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(chain.Solve(1, &result, &error)) << error;  // kept
  chain.set_keep_normal_equations(false);
  for (int solve = 0; solve < 2; ++solve) {
    ASSERT_TRUE(chain.Solve(1, &result, &error)) << error;
  }
  chain.set_keep_normal_equations(true);
  EXPECT_FALSE(chain.MarginalizeOldest(&error));
  EXPECT_NE(error.find("keeps no normal equations"), std::string::npos) << error;
  ASSERT_TRUE(chain.Solve(1, &result, &error)) << error;
  EXPECT_TRUE(chain.MarginalizeOldest(&error)) << error;
}

}  // namespace
}  // namespace internal
}  // namespace cradle
