// The incremental smoother (incremental_smoother.h): where it may extend a
// solution (its region and preconditions), and the lazy back substitution
// of its pending steps.
#include "solver/incremental_smoother.h"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "chain_test_util.h"
#include "cradle/kinematics.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

constexpr std::size_t kSamples = 30;

class IncrementalSmootherTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sim_ = testing::SimulateBundled("sample.yaml", &scenario_);
    rooms_ = std::make_unique<ChainRooms>(scenario_.model, EstimatorOptions());
    ASSERT_NO_FATAL_FAILURE(SolveThenAppendOne(scenario_.model, sim_.log, kSamples, rooms_.get()));
  }

  const Model& model() const { return scenario_.model; }
  bool Can() const { return CanUpdateIncrementally(rooms_->problem, rooms_->solution); }

  Scenario scenario_;
  SimulationResult sim_;
  std::unique_ptr<ChainRooms> rooms_;
};

// theta2 set so that sin(theta2 - theta1) = value.
void SetDeterminant(double value, StateVector* x) {
  x->operator()(StateIndex::kTheta + 1) = x->operator()(StateIndex::kTheta) + std::asin(value);
}

// A solved chain with a new sample, inside the region: the update may go on.
TEST_F(IncrementalSmootherTest, CanUpdateAfterAFullSolveAndANewSample) { EXPECT_TRUE(Can()); }

// Near the singular configuration eq. 11 is strongly nonlinear; the full
// solve's checked steps must take over there (bug: a region test on the
// wrong margin, or none, lets the update linearize there).
TEST_F(IncrementalSmootherTest, CannotUpdateNearTheSingularConfiguration) {
  StateVector& x = rooms_->problem.sample(kSamples / 2).x;
  const double margin = 10.0 * model().min_abs_sin;
  SetDeterminant(0.99 * margin, &x);
  EXPECT_FALSE(Can());
  SetDeterminant(-0.99 * margin, &x);
  EXPECT_FALSE(Can());
  SetDeterminant(1.01 * margin, &x);
  EXPECT_TRUE(Can());
}

// Within 1 % of a link end the active set may engage, which only the full
// solve handles; a sample held at its bound is out as well.
TEST_F(IncrementalSmootherTest, CannotUpdateNearALinkEnd) {
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE(i == 0 ? "l1" : "l2");
    const double a = model().link_lengths(i);
    ChainSample& s = rooms_->problem.sample(kSamples / 2);
    const double l = s.x(StateIndex::kL + i);
    for (const double near : {0.009 * a, 0.991 * a}) {
      s.x(StateIndex::kL + i) = near;
      EXPECT_FALSE(Can()) << near;
    }
    for (const double inside : {0.011 * a, 0.989 * a}) {
      s.x(StateIndex::kL + i) = inside;
      EXPECT_TRUE(Can()) << inside;
    }
    s.x(StateIndex::kL + i) = l;
    s.at_bound[i] = true;
    EXPECT_FALSE(Can());
    s.at_bound[i] = false;
  }
}

// Unary terms built for a motion prior or readings' std no longer in force
// cannot be extended (Chain::SetMotionPrior marks them stale).
TEST_F(IncrementalSmootherTest, CannotUpdateFromStaleUnaryTerms) {
  rooms_->solution.unary_state = UnaryTermsState::kStale;
  EXPECT_FALSE(Can());
}

// The solution must be that of every sample but the newest: not twice
// extended, nor missing a sample.
TEST_F(IncrementalSmootherTest, CannotUpdateASolutionOfOtherSamples) {
  AppendLikeTheWindow(scenario_.model, sim_.log, kSamples + 1, &rooms_->problem);
  EXPECT_FALSE(Can());
  rooms_->problem.RemoveNewest();
  EXPECT_TRUE(Can());
  rooms_->problem.RemoveNewest();
  EXPECT_FALSE(Can());
}

// The region's margins, at their edges: l strictly inside (1 %, 99 %) of
// its link, |sin(theta2 - theta1)| at least 10 min_abs_sin.
TEST(IncrementalRegion, Margins) {
  Model model;
  model.arm_radius = 0.1;
  model.link_lengths = Eigen::Vector2d(0.8, 0.6);
  model.min_abs_sin = 0.01;
  ChainSample s;
  StateVector x = StateVector::Zero();
  x(StateIndex::kTheta) = 2.0;
  SetDeterminant(0.5, &x);
  x.segment<2>(StateIndex::kL) = 0.5 * model.link_lengths;
  EXPECT_TRUE(InIncrementalRegion(model, s, x));
  for (int i = 0; i < 2; ++i) {
    const double a = model.link_lengths(i);
    StateVector y = x;
    for (const double l : {0.01 * a, 0.99 * a, 0.0, a, -0.1, 1.1 * a}) {
      y(StateIndex::kL + i) = l;
      EXPECT_FALSE(InIncrementalRegion(model, s, y)) << "l" << i + 1 << " = " << l;
    }
    for (const double l : {0.0101 * a, 0.9899 * a}) {
      y(StateIndex::kL + i) = l;
      EXPECT_TRUE(InIncrementalRegion(model, s, y)) << "l" << i + 1 << " = " << l;
    }
    ChainSample held;
    held.at_bound[i] = true;
    EXPECT_FALSE(InIncrementalRegion(model, held, x)) << "l" << i + 1 << " held";
  }
  // The singular margin, on either side of parallel links.
  StateVector y = x;
  for (const double sign : {1.0, -1.0}) {
    SetDeterminant(sign * 0.1 * (1.0 + 1e-9), &y);
    EXPECT_TRUE(InIncrementalRegion(model, s, y)) << sign;
    SetDeterminant(sign * 0.1 * (1.0 - 1e-9), &y);
    EXPECT_FALSE(InIncrementalRegion(model, s, y)) << sign;
  }
}

// max_relinearized_depth bounds what one update relinearizes: with every
// step over the threshold (0) on an update that checks the whole window,
// the newest `depth` samples move to their estimates and the older ones
// keep their linearization points bit for bit, reported; without the bound
// every sample moves.
TEST_F(IncrementalSmootherTest, MaxRelinearizedDepthKeepsOlderSamplesWhereTheyWere) {
  constexpr int kDepth = 5;
  const std::size_t n = rooms_->problem.size();
  ASSERT_EQ(rooms_->solution.incremental_updates % 10, 0) << "the case under test: checks all";
  std::vector<StateVector> before;
  for (std::size_t k = 0; k < n; ++k) before.push_back(rooms_->problem.sample(k).x);
  for (const int depth : {kDepth, 0}) {
    SCOPED_TRACE(depth);
    ChainRooms rooms = *rooms_;
    ChainSolveResult result;
    std::string error;
    ASSERT_EQ(rooms.Incremental({1, 0.0, 10, depth}, &result, &error),
              IncrementalOutcome::kSolved)
        << error;
    const std::size_t kept = depth == 0 ? 0 : n - depth;
    for (std::size_t k = 0; k < n; ++k) {
      const bool moved = !SameBits(rooms.problem.sample(k).x, before[k]);
      EXPECT_EQ(moved, k >= kept) << "sample " << k;
    }
    EXPECT_EQ(result.relinearized, depth == 0 ? static_cast<int>(n) : depth);
    EXPECT_EQ(result.depth_limited, depth != 0);
  }
}

// An update back-substitutes only the steps it checks (the newest
// samples); an estimate of an older sample must complete the back
// substitution, giving what a full Solve of the factorization gives (a
// stale step of an older sample, or one from an earlier factorization,
// fails here).
TEST_F(IncrementalSmootherTest, EstimateWithPendingStepCompletesTheBackSubstitution) {
  const IncrementalSettings settings{2, 0.05, 10};
  ChainSolveResult result;
  std::string error;
  // The first update checks every sample (incremental_updates % skip == 0);
  // the second only the newest.
  ASSERT_EQ(rooms_->Incremental(settings, &result, &error), IncrementalOutcome::kSolved)
      << error;
  AppendLikeTheWindow(scenario_.model, sim_.log, kSamples + 1, &rooms_->problem);
  ASSERT_TRUE(Can());
  ASSERT_EQ(rooms_->Incremental(settings, &result, &error), IncrementalOutcome::kSolved)
      << error;
  const ChainSolution& solution = rooms_->solution;
  ASSERT_EQ(solution.factorization_state, FactorizationState::kAtLinearizationPoints);
  ASSERT_GT(solution.pending_exact_from, 0u) << "the case under test: older steps pending";
  ASSERT_NE(solution.pending_exact_from, ChainSolution::kNoExactSteps);

  std::vector<StateVector> step;
  solution.linear.factorization.Solve(&step);
  const std::size_t n = rooms_->problem.size();
  ASSERT_EQ(step.size(), n);
  // The newest first (already exact), then the oldest (completing it).
  for (const std::size_t i : {n - 1, std::size_t{0}}) {
    EXPECT_TRUE(SameBits(EstimateWithPendingStep(rooms_->problem, solution, i),
                         StateVector(rooms_->problem.sample(i).x + step[i])))
        << "sample " << i;
  }
  EXPECT_EQ(solution.pending_exact_from, 0u);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_TRUE(SameBits(EstimateWithPendingStep(rooms_->problem, solution, i),
                         StateVector(rooms_->problem.sample(i).x + step[i])))
        << "sample " << i;
  }
}

}  // namespace
}  // namespace internal
}  // namespace cradle
