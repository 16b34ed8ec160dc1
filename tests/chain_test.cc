// The chain solver against Ceres itself: the same residual blocks handed to
// ceres::Solver and ceres::Covariance must give the same solution and the
// same marginal covariances as the block-tridiagonal Gauss-Newton.
#include "chain.h"

#include "ceres/ceres.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

TEST(Chain, MatchesCeresSolverAndCovariance) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  EstimatorOptions options;
  options.huber_width = 0.0;  // plain least squares, as Ceres without a loss
  options.max_iterations = 50;
  options.function_tolerance = 1e-15;
  Chain chain(scenario.model, options);
  chain.SetMotionPsd(Eigen::Vector2d(0.2, 0.3));
  const std::size_t n = 40;
  StateVector previous = StateVector::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const TactileSample& s = sim.log.samples[k];
    const std::array<double, 2> reading = {s.theta1, s.theta2};
    const Eigen::Vector2d guess = FirstAngleGuess(
        {2.356194490192345 + 0.01, 0.7853981633974483 - 0.01});
    const StateVector x =
        k == 0 ? InitialState(scenario.model, guess, s.arm_offset)
               : PredictState(scenario.model, previous, s.t - sim.log.samples[k - 1].t, s.arm_offset);
    chain.Append(s.t, reading, s.arm_offset, k == 0, guess, x);
    previous = x;
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    chain.SetArmOffsetRate(k, (sim.log.samples[k + 1].arm_offset - sim.log.samples[k].arm_offset) /
                                  (sim.log.samples[k + 1].t - sim.log.samples[k].t));
  }

  // The same problem in Ceres, from the same starting states.
  std::vector<StateVector> x = chain.states();
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (std::size_t k = 0; k < n; ++k) {
    const ChainSample& s = chain.sample(k);
    for (const auto& m : s.measurement) {
      if (m) problem.AddResidualBlock(m.get(), nullptr, x[k].data());
    }
    problem.AddResidualBlock(s.position.get(), nullptr, x[k].data());
    problem.AddResidualBlock(s.velocity.get(), nullptr, x[k].data());
    if (s.initial_prior) problem.AddResidualBlock(s.initial_prior.get(), nullptr, x[k].data());
    if (k > 0) {
      problem.AddResidualBlock(s.motion.get(), nullptr, x[k - 1].data(), x[k].data());
      problem.AddResidualBlock(s.slip_increment.get(), nullptr, x[k - 1].data(), x[k].data());
    }
  }
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(chain.Solve(&result, &error)) << error;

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

}  // namespace
}  // namespace internal
}  // namespace cradle
