// ChainUndo: every way of undoing a solve puts the chain back bit for bit
// (the states and flags of every sample, the normal equations, the unary
// terms, the factorization and the solution's bookkeeping), and the undo
// ends in the state its documentation names.
#include "chain_undo.h"

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "chain_test_util.h"
#include "gtest/gtest.h"
#include "solver_faults.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

constexpr std::size_t kSamples = 30;

// What an undo must restore, bit for bit.
struct Snapshot {
  std::vector<SampleSolveState> samples;
  FactorizationState factorization_state = FactorizationState::kNone;
  UnaryTermsState unary_state = UnaryTermsState::kStale;
  std::uint64_t motion_version = 0;
  long incremental_updates = 0;
  std::size_t factorization_size = 0;
  StateMatrix newest_covariance = StateMatrix::Zero();
  std::vector<StateMatrix> diagonal, upper, unary_h;
  std::vector<StateVector> gradient, unary_g;
};

Snapshot Take(const ChainRooms& c) {
  Snapshot s;
  SaveSampleStates(c.problem, &s.samples);
  s.factorization_state = c.solution.factorization_state;
  s.unary_state = c.solution.unary_state;
  s.motion_version = c.solution.motion_version;
  s.incremental_updates = c.solution.incremental_updates;
  s.factorization_size = c.solution.linear.factorization.size();
  if (s.factorization_size > 0) {
    s.newest_covariance = c.solution.linear.factorization.LastCovariance();
  }
  const BlockTridiagonalSystem& system = c.solution.linear.system;
  s.diagonal.assign(system.diagonal.begin(), system.diagonal.end());
  s.upper.assign(system.upper.begin(), system.upper.end());
  s.gradient.assign(system.gradient.begin(), system.gradient.end());
  for (const UnaryTerms& u : c.solution.linear.unary) {
    s.unary_h.push_back(u.h);
    s.unary_g.push_back(u.g);
  }
  return s;
}

// `samples`: how many samples, from the oldest, must be as they were (all
// by default). An incremental update saves the samples held before it
// (SaveFrom); the new sample's state is its caller's, which removes it
// when the update is undone (window_estimator.cc) or solves it in full.
void ExpectSame(const Snapshot& a, const Snapshot& b, std::size_t samples = -1) {
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size() && k < samples; ++k) {
    EXPECT_TRUE(SameBits(a.samples[k].x, b.samples[k].x)) << "sample " << k << "'s state";
    EXPECT_EQ(a.samples[k].outlier, b.samples[k].outlier) << "sample " << k;
    EXPECT_EQ(a.samples[k].at_bound, b.samples[k].at_bound) << "sample " << k;
  }
  EXPECT_EQ(a.factorization_state, b.factorization_state);
  EXPECT_EQ(a.unary_state, b.unary_state);
  EXPECT_EQ(a.motion_version, b.motion_version);
  EXPECT_EQ(a.incremental_updates, b.incremental_updates);
  ASSERT_EQ(a.factorization_size, b.factorization_size);
  EXPECT_TRUE(SameBits(a.newest_covariance, b.newest_covariance)) << "the factorization";
  ASSERT_EQ(a.diagonal.size(), b.diagonal.size());
  ASSERT_EQ(a.upper.size(), b.upper.size());
  for (std::size_t k = 0; k < a.diagonal.size(); ++k) {
    EXPECT_TRUE(SameBits(a.diagonal[k], b.diagonal[k])) << "diagonal block " << k;
    EXPECT_TRUE(SameBits(a.gradient[k], b.gradient[k])) << "gradient block " << k;
  }
  for (std::size_t k = 0; k < a.upper.size(); ++k) {
    EXPECT_TRUE(SameBits(a.upper[k], b.upper[k])) << "upper block " << k;
  }
  // The unary terms of the samples held before the solve (an undone
  // incremental update may leave the newest sample's entry behind: it is
  // rebuilt by the next update, which relinearizes that sample).
  const std::size_t common = std::min(a.unary_h.size(), b.unary_h.size());
  EXPECT_GE(common + 1, std::max(a.unary_h.size(), b.unary_h.size()));
  for (std::size_t k = 0; k < common; ++k) {
    EXPECT_TRUE(SameBits(a.unary_h[k], b.unary_h[k]) && SameBits(a.unary_g[k], b.unary_g[k]))
        << "unary terms " << k;
  }
}

// Whether a state of the first `samples` samples moved.
bool AnyStateMoved(const Snapshot& a, const ChainRooms& c, std::size_t samples = -1) {
  for (std::size_t k = 0; k < a.samples.size() && k < samples; ++k) {
    if (!SameBits(a.samples[k].x, c.problem.sample(k).x)) return true;
  }
  return false;
}

class ChainUndoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sim_ = testing::SimulateBundled("sample.yaml", &scenario_);
    rooms_ = std::make_unique<ChainRooms>(scenario_.model, EstimatorOptions());
    // The solve under test sees a new sample, as the window's do.
    ASSERT_NO_FATAL_FAILURE(SolveThenAppendOne(scenario_.model, sim_.log, kSamples, rooms_.get()));
  }
  void TearDown() override { ChainFaultsForTesting() = ChainFaults(); }

  // Relinearizing every sample at every iteration: the update moves the
  // states and changes blocks far back, which the undo must all put back.
  static IncrementalSettings Eager() { return IncrementalSettings{2, 0.0, 1}; }

  Scenario scenario_;
  SimulationResult sim_;
  std::unique_ptr<ChainRooms> rooms_;
};

// A full solve swaps its linearization in; Revert must swap the previous
// one back and put back every state (a missed swap, or states left where
// the solve took them, fails here).
TEST_F(ChainUndoTest, RevertAfterACommittedFullSolvePutsBackEverything) {
  const Snapshot before = Take(*rooms_);
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(rooms_->FullSolve(5, true, &result, &error)) << error;
  ASSERT_EQ(rooms_->undo.state(), ChainUndo::State::kFullSolveCommitted);
  ASSERT_TRUE(AnyStateMoved(before, *rooms_)) << "the case under test";
  rooms_->undo.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
  EXPECT_EQ(rooms_->undo.state(), ChainUndo::State::kNothing);
  ExpectSame(before, Take(*rooms_));
}

// An incremental update changes the blocks from some sample on in place;
// Revert must copy back every one it saved (a tail saved from too late a
// sample, or a factorization tail not restored, fails here).
TEST_F(ChainUndoTest, RevertAfterACommittedIncrementalSolvePutsBackEverything) {
  ASSERT_TRUE(CanUpdateIncrementally(rooms_->problem, rooms_->solution));
  const Snapshot before = Take(*rooms_);
  ChainSolveResult result;
  std::string error;
  ASSERT_EQ(rooms_->Incremental(Eager(), true, &result, &error), IncrementalOutcome::kSolved)
      << error;
  ASSERT_EQ(rooms_->undo.state(), ChainUndo::State::kIncrementalCommitted);
  ASSERT_GT(result.relinearized, 0) << "the case under test";
  ASSERT_TRUE(AnyStateMoved(before, *rooms_, kSamples)) << "the case under test";
  rooms_->undo.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
  EXPECT_EQ(rooms_->undo.state(), ChainUndo::State::kNothing);
  ExpectSame(before, Take(*rooms_), kSamples);
}

// A full solve that fails once its states have moved (its second
// factorization forced to fail) is rolled back: the states must be where
// they began, and the solution (untouched: the solve worked in the
// workspace) with its bookkeeping as it was.
TEST_F(ChainUndoTest, RollbackOfAFailedFullSolveIsExact) {
  const Snapshot before = Take(*rooms_);
  ChainFaultsForTesting().fail_factorization_in = 2;
  ChainSolveResult result;
  std::string error;
  EXPECT_FALSE(rooms_->FullSolve(5, true, &result, &error));
  EXPECT_EQ(ChainFaultsForTesting().fail_factorization_in, 0) << "the hook fired";
  EXPECT_EQ(rooms_->undo.state(), ChainUndo::State::kNothing);
  ExpectSame(before, Take(*rooms_));
}

// The same for an incremental update that fails after it has moved and
// relinearized samples (the factorization after its first relinearization
// forced to fail).
TEST_F(ChainUndoTest, RollbackOfAFailedIncrementalSolveIsExact) {
  const Snapshot before = Take(*rooms_);
  ChainFaultsForTesting().fail_factorization_in = 2;
  ChainSolveResult result;
  std::string error;
  EXPECT_EQ(rooms_->Incremental(Eager(), true, &result, &error), IncrementalOutcome::kFailed);
  EXPECT_GT(result.relinearized, 0) << "the case under test: samples had moved";
  EXPECT_EQ(rooms_->undo.state(), ChainUndo::State::kNothing);
  ExpectSame(before, Take(*rooms_), kSamples);
}

// Revert undoes once: a second one must not swap the linearizations back
// again (which would bring the solve's result back) nor touch the states.
TEST_F(ChainUndoTest, RevertTwiceIsANoOpTheSecondTime) {
  for (bool incremental : {false, true}) {
    SCOPED_TRACE(incremental ? "incremental" : "full");
    SetUp();
    ChainSolveResult result;
    std::string error;
    if (incremental) {
      ASSERT_EQ(rooms_->Incremental(Eager(), true, &result, &error), IncrementalOutcome::kSolved)
          << error;
    } else {
      ASSERT_TRUE(rooms_->FullSolve(5, true, &result, &error)) << error;
    }
    rooms_->undo.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
    const Snapshot once = Take(*rooms_);
    rooms_->undo.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
    EXPECT_EQ(rooms_->undo.state(), ChainUndo::State::kNothing);
    ExpectSame(once, Take(*rooms_));
  }
}

// After a marginalization (Clear) what the undo saved refers to a sample
// that has left: Revert must do nothing.
TEST_F(ChainUndoTest, ClearMakesRevertANoOp) {
  for (bool incremental : {false, true}) {
    SCOPED_TRACE(incremental ? "incremental" : "full");
    SetUp();
    ChainSolveResult result;
    std::string error;
    if (incremental) {
      ASSERT_EQ(rooms_->Incremental(Eager(), true, &result, &error), IncrementalOutcome::kSolved)
          << error;
    } else {
      ASSERT_TRUE(rooms_->FullSolve(5, true, &result, &error)) << error;
    }
    rooms_->undo.Clear();
    EXPECT_EQ(rooms_->undo.state(), ChainUndo::State::kNothing);
    const Snapshot solved = Take(*rooms_);
    rooms_->undo.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
    ExpectSame(solved, Take(*rooms_));
  }
}

}  // namespace
}  // namespace internal
}  // namespace cradle
