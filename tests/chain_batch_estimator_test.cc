// EstimateChainBatch (src/estimators/chain_batch_estimator.h): the batch
// estimate of layouts the window solver does not hold (three arms, two
// contacts on one link).
#include "estimators/chain_batch_estimator.h"

#include <cmath>
#include <string>
#include <vector>

#include "chain_scenario_util.h"
#include "cradle/direct_estimator.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

using testing::ChainLogOf;
using testing::ChainScenarioWithNoise;
using testing::PapersObjectAsChain;
using testing::SimulatedChain;

// The same problem as the paper's batch: on the paper's object, with the
// same motion prior and both solves run to convergence, the same estimate
// (to 1e-4 of its std) and std, flags and all, under either motion model.
TEST(ChainBatchEstimator, ThePapersObjectIsThePapersBatchEstimate) {
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(LoadScenario(testing::DataPath("sample.yaml"), &scenario, &error)) << error;
  const Model& paper = scenario.model;
  const Model chain = PapersObjectAsChain(paper);
  ASSERT_TRUE(chain.IsValid(&error)) << error;
  SimulationResult sim;
  ASSERT_TRUE(Simulate(scenario, 5, &sim, &error)) << error;
  for (MotionModelChoice choice :
       {MotionModelChoice::kConstantVelocity, MotionModelChoice::kConstantAcceleration}) {
    SCOPED_TRACE(MotionModelChoiceName(choice));
    EstimatorOptions options;
    options.prior.motion_model = choice;
    options.prior.motion_psd = choice == MotionModelChoice::kConstantVelocity ? 0.05 : 2.0;
    options.prior.estimate_theta_std = false;
    // Both solves to convergence.
    options.solver.max_iterations = 50;
    options.solver.function_tolerance = 1e-14;
    options.solver.step_tolerance = 1e-14;
    StateTrajectory expected;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateLog(paper, sim.log, EstimationMode::kBatch, options, &expected, &report,
                            &error))
        << error;
    ChainStateTrajectory estimate;
    ASSERT_TRUE(internal::EstimateChainBatch(chain, sim.log, options, nullptr, &estimate, &report,
                                             &error))
        << error;
    ASSERT_EQ(estimate.t.size(), expected.rows.size());
    const StateLayout& layout = estimate.layout;
    double worst = 0.0, worst_std = 0.0;
    for (std::size_t k = 0; k < expected.rows.size(); ++k) {
      const StateRow& row = expected.rows[k];
      EXPECT_EQ(estimate.flags[k], row.flags) << k;
      for (int c = 0; c < StateColumn::kP3x; ++c) {
        worst = std::max(worst, std::abs(estimate.value[k][c] - row.value[c]) / row.std[c]);
        worst_std = std::max(worst_std, std::abs(estimate.std[k][c] / row.std[c] - 1.0));
      }
      worst = std::max(worst, std::abs(estimate.value[k][layout.joint_x_column(0)] -
                                       row.value[StateColumn::kP3x]) /
                                  row.std[StateColumn::kP3x]);
      worst_std = std::max(worst_std, std::abs(estimate.std[k][layout.joint_x_column(0)] /
                                                   row.std[StateColumn::kP3x] -
                                               1.0));
    }
    // Measured: 3.5e-5 sigma and 4e-7 of the std.
    EXPECT_LT(worst, 1e-4);
    EXPECT_LT(worst_std, 1e-5);
  }
}

}  // namespace
}  // namespace cradle
