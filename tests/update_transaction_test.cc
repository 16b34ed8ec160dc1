// UpdateTransaction: every way of undoing a solve puts the chain back bit
// for bit (the states and flags of every sample, the normal equations, the
// unary terms, the factorization and the solution's bookkeeping); a failed
// update leaves every output of the chain and of the window's own state as
// before; and each ends in the state its documentation names.
#include "solver/update_transaction.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "chain_test_util.h"
#include "gtest/gtest.h"
#include "solver/solver_faults.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

constexpr std::size_t kSamples = 30;

// What undoing a solve must restore, bit for bit.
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

class UpdateTransactionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sim_ = testing::SimulateBundled("sample.yaml", &scenario_);
    rooms_ = std::make_unique<ChainRooms>(scenario_.model, EstimatorOptions());
    // The solve under test sees a new sample, as the window's do.
    ASSERT_NO_FATAL_FAILURE(SolveThenAppendOne(scenario_.model, sim_.log, kSamples, rooms_.get()));
  }
  void TearDown() override { ChainFaultsForTesting() = ChainFaults(); }

  // Relinearizing every sample at every iteration: the update moves the
  // states and changes blocks far back, which Revert must all put back.
  static IncrementalSettings Eager() { return IncrementalSettings{2, 0.0, 1}; }

  // A committed solve of the new sample, incremental or full.
  void SolveAndCommit(bool incremental) {
    ChainSolveResult result;
    std::string error;
    if (incremental) {
      ASSERT_EQ(rooms_->Incremental(Eager(), &result, &error), IncrementalOutcome::kSolved)
          << error;
    } else {
      ASSERT_TRUE(rooms_->FullSolve(5, &result, &error)) << error;
    }
  }

  Scenario scenario_;
  SimulationResult sim_;
  std::unique_ptr<ChainRooms> rooms_;
};

// A full solve swaps its linearization in; Revert must swap the previous
// one back and put back every state (a missed swap, or states left where
// the solve took them, fails here).
TEST_F(UpdateTransactionTest, RevertAfterACommittedFullSolvePutsBackEverything) {
  const Snapshot before = Take(*rooms_);
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(rooms_->FullSolve(5, &result, &error)) << error;
  ASSERT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kFullSolveCommitted);
  ASSERT_TRUE(AnyStateMoved(before, *rooms_)) << "the case under test";
  rooms_->transaction.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
  EXPECT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kNothing);
  ExpectSame(before, Take(*rooms_));
}

// An incremental update changes the blocks from some sample on in place;
// Revert must copy back every one it saved (a tail saved from too late a
// sample, or a factorization tail not restored, fails here).
TEST_F(UpdateTransactionTest, RevertAfterACommittedIncrementalSolvePutsBackEverything) {
  ASSERT_TRUE(CanUpdateIncrementally(rooms_->problem, rooms_->solution));
  const Snapshot before = Take(*rooms_);
  ChainSolveResult result;
  std::string error;
  ASSERT_EQ(rooms_->Incremental(Eager(), &result, &error), IncrementalOutcome::kSolved)
      << error;
  ASSERT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kIncrementalCommitted);
  ASSERT_GT(result.relinearized, 0) << "the case under test";
  ASSERT_TRUE(AnyStateMoved(before, *rooms_, kSamples)) << "the case under test";
  rooms_->transaction.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
  EXPECT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kNothing);
  ExpectSame(before, Take(*rooms_), kSamples);
}

// A full solve that fails once its states have moved (its second
// factorization forced to fail) is rolled back: the states must be where
// they began, and the solution (untouched: the solve worked in the
// workspace) with its bookkeeping as it was.
TEST_F(UpdateTransactionTest, RollbackOfAFailedFullSolveIsExact) {
  const Snapshot before = Take(*rooms_);
  ChainFaultsForTesting().fail_factorization_in = 2;
  ChainSolveResult result;
  std::string error;
  EXPECT_FALSE(rooms_->FullSolve(5, &result, &error));
  EXPECT_EQ(ChainFaultsForTesting().fail_factorization_in, 0) << "the hook fired";
  EXPECT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kNothing);
  ExpectSame(before, Take(*rooms_));
}

// The same for an incremental update that fails after it has moved and
// relinearized samples (the factorization after its first relinearization
// forced to fail).
TEST_F(UpdateTransactionTest, RollbackOfAFailedIncrementalSolveIsExact) {
  const Snapshot before = Take(*rooms_);
  ChainFaultsForTesting().fail_factorization_in = 2;
  ChainSolveResult result;
  std::string error;
  EXPECT_EQ(rooms_->Incremental(Eager(), &result, &error), IncrementalOutcome::kFailed);
  EXPECT_GT(result.relinearized, 0) << "the case under test: samples had moved";
  EXPECT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kNothing);
  ExpectSame(before, Take(*rooms_), kSamples);
}

// Revert undoes once: a second one must not swap the linearizations back
// again (which would bring the solve's result back) nor touch the states.
TEST_F(UpdateTransactionTest, RevertTwiceIsANoOpTheSecondTime) {
  for (bool incremental : {false, true}) {
    SCOPED_TRACE(incremental ? "incremental" : "full");
    SetUp();
    ASSERT_NO_FATAL_FAILURE(SolveAndCommit(incremental));
    rooms_->transaction.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
    const Snapshot once = Take(*rooms_);
    rooms_->transaction.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
    EXPECT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kNothing);
    ExpectSame(once, Take(*rooms_));
  }
}

// After a marginalization (Clear) what the transaction saved refers to a
// sample that has left: Revert must do nothing.
TEST_F(UpdateTransactionTest, ClearMakesRevertANoOp) {
  for (bool incremental : {false, true}) {
    SCOPED_TRACE(incremental ? "incremental" : "full");
    SetUp();
    ASSERT_NO_FATAL_FAILURE(SolveAndCommit(incremental));
    rooms_->transaction.Clear();
    EXPECT_EQ(rooms_->transaction.state(), UpdateTransaction::State::kNothing);
    const Snapshot solved = Take(*rooms_);
    rooms_->transaction.Revert(&rooms_->problem, &rooms_->solution, &rooms_->workspace);
    ExpectSame(solved, Take(*rooms_));
  }
}

// A window's update, as window_estimator.cc makes it: the transaction
// begun, then each thing it may change changed (the window's own state, a
// motion prior with another model, which also changes the marginalization
// prior, the sample appended with the arm offset rates it rebuilds), then
// solved. A failed solve or a failed step after it is rolled back, and the
// chain and the own state must then be as a twin's that never saw the
// update: bit for bit now and in every estimate after. Leaving any of
// those out of the transaction fails here.
class FailedUpdateTest : public ::testing::TestWithParam<bool> {
 protected:
  static constexpr std::size_t kWindow = 20;
  static constexpr std::size_t kFed = 40;  // samples before the failed update

  void SetUp() override {
    sim_ = testing::SimulateBundled("sample_async.yaml", &scenario_);
    scenario_.model.taxel_pitch = 0.0349;  // the consider covariance on
    for (auto* chain : {&chain_, &twin_}) {
      chain->reset(new Chain(scenario_.model, EstimatorOptions()));
      (*chain)->set_incremental(GetParam());
      (*chain)->SetMotionPrior(MixedPrior(scenario_.model, 30.0, 0.2));
      ASSERT_NO_FATAL_FAILURE(FeedLikeTheWindow(scenario_.model, sim_.log, kFed, kWindow, 3,
                                                chain->get(), GetParam()));
    }
    for (auto* own : {&own_, &twin_own_}) {
      own->reset(new WindowOwnState(scenario_.model, 2.0));
      (*own)->consider.SetOrigin(chain_->Estimate(0));
      for (std::size_t k = 0; k < kFed; ++k) (*own)->inputs.Add(sim_.log.samples[k]);
    }
    ASSERT_TRUE(chain_->has_prior()) << "the case under test";
  }
  void TearDown() override { ChainFaultsForTesting() = ChainFaults(); }

  // Begins the update and changes everything it may change, as an update
  // of sample kFed would.
  void ChangeEverything() {
    chain_->BeginUpdate(*own_);
    EXPECT_EQ(chain_->transaction_state(), UpdateTransaction::State::kUpdateOpen);
    const TactileSample& s = sim_.log.samples[kFed];
    own_->psd_at_edge = {true, true};
    TactileSample moved = s;
    moved.arm_offset = Eigen::Vector2d(-0.5, 0.1);
    own_->inputs.Add(moved);
    MotionPrior other = MixedPrior(scenario_.model, 30.0, 0.2);
    other.model[0] = MotionModel::kConstantVelocity;
    other.psd(0) = 0.5;
    const LinearPrior marginal = chain_->prior();
    chain_->SetMotionPrior(other);
    ASSERT_FALSE(SameBits(marginal.information, chain_->prior().information))
        << "the case under test: the new model changes the marginalization prior";
    // A sensor's return after a gap (WindowEstimator): every state and the
    // marginalization prior move.
    const StateVector oldest = chain_->Estimate(0);
    chain_->RestartAngle(0, chain_->Estimate(chain_->size() - 1)(StateIndex::kTheta) + 0.3);
    ASSERT_FALSE(SameBits(oldest, chain_->Estimate(0))) << "the case under test: the restart";
    AppendLikeTheWindow(scenario_.model, sim_.log, kFed, chain_.get());
    chain_->SetArmOffsetRate(chain_->size() - 2, Eigen::Vector2d(0.5, -0.5));
    own_->consider.SetSmoothing(other, Eigen::Vector2d(0.01, 0.01));
    own_->consider.SetOrigin(chain_->Estimate(1));
  }

  // The chain and its own state agree with the twin's bit for bit, and go
  // on agreeing over the next samples.
  void ExpectAsTheTwin() {
    ASSERT_EQ(chain_->transaction_state(), UpdateTransaction::State::kNothing);
    ExpectChainsAgree();
    EXPECT_EQ(own_->psd_at_edge, twin_own_->psd_at_edge);
    EXPECT_EQ(own_->inputs.samples(), twin_own_->inputs.samples());
    EXPECT_EQ(own_->inputs.readings(), twin_own_->inputs.readings());
    EXPECT_TRUE(SameBits(own_->inputs.MeanReadingIntervals(),
                         twin_own_->inputs.MeanReadingIntervals()));
    // The consider covariance at the newest estimate, as a row would get it.
    const StateVector x = chain_->Estimate(chain_->size() - 1);
    StateMatrix a = chain_->NewestCovariance(), b = a;
    ASSERT_TRUE(own_->consider.Add(x, false, &a, nullptr));
    ASSERT_TRUE(twin_own_->consider.Add(x, false, &b, nullptr));
    EXPECT_TRUE(SameBits(a, b)) << "the consider covariance";
    // The inputs: the same readings held from here on (without an arm
    // offset) give the same offsets and rates, and flag a stuck sensor at
    // the same sample.
    TactileSample held = sim_.log.samples[kFed];
    held.arm_offset.setConstant(std::nan(""));
    const double from_t = held.t;
    for (double t = from_t; t < from_t + 3.0; t += 0.25) {
      held.t = t;
      const SampleInputs mine = own_->inputs.Add(held), twins = twin_own_->inputs.Add(held);
      ASSERT_EQ(mine.stuck, twins.stuck) << "t = " << t;
      ASSERT_TRUE(SameBits(mine.arm_offset, twins.arm_offset)) << "t = " << t;
      ASSERT_TRUE(SameBits(own_->inputs.PreviousArmOffsetRate(),
                           twin_own_->inputs.PreviousArmOffsetRate()))
          << "t = " << t;
    }
    for (auto* chain : {&chain_, &twin_}) {
      ASSERT_NO_FATAL_FAILURE(FeedLikeTheWindow(scenario_.model, sim_.log, kFed + 30, kWindow, 3,
                                                chain->get(), GetParam(), kFed));
    }
    ExpectChainsAgree();
  }

  void ExpectChainsAgree() {
    ASSERT_EQ(chain_->size(), twin_->size());
    EXPECT_EQ(chain_->motion_prior(), twin_->motion_prior());
    ASSERT_EQ(chain_->has_prior(), twin_->has_prior());
    EXPECT_TRUE(SameBits(chain_->prior().information, twin_->prior().information));
    EXPECT_TRUE(SameBits(chain_->prior().gradient, twin_->prior().gradient));
    EXPECT_TRUE(SameBits(chain_->prior().linearization_point,
                         twin_->prior().linearization_point));
    for (std::size_t k = 0; k < chain_->size(); ++k) {
      const ChainSample &a = chain_->sample(k), &b = twin_->sample(k);
      EXPECT_TRUE(SameBits(a.arm_offset_dot, b.arm_offset_dot)) << "sample " << k;
      EXPECT_TRUE(SameBits(chain_->Estimate(k), twin_->Estimate(k))) << "sample " << k;
      EXPECT_TRUE(SameBits(chain_->Covariance(k), twin_->Covariance(k))) << "sample " << k;
      EXPECT_EQ(a.outlier, b.outlier) << "sample " << k;
      EXPECT_EQ(a.at_bound, b.at_bound) << "sample " << k;
      EXPECT_EQ(a.motion_model, b.motion_model) << "sample " << k;
      ASSERT_EQ(a.pair == nullptr, b.pair == nullptr) << "sample " << k;
      if (a.pair) {
        EXPECT_TRUE(SameBits(a.pair->h_bb, b.pair->h_bb)) << "sample " << k;
      }
    }
  }

  Scenario scenario_;
  SimulationResult sim_;
  std::unique_ptr<Chain> chain_, twin_;
  std::unique_ptr<WindowOwnState> own_, twin_own_;
};

// The solve fails once it has moved the states (its second factorization).
TEST_P(FailedUpdateTest, AFailedSolveIsRolledBackWithTheUpdate) {
  ASSERT_NO_FATAL_FAILURE(ChangeEverything());
  ChainFaultsForTesting().fail_factorization_in = 2;
  ChainSolveResult result;
  std::string error;
  EXPECT_FALSE(chain_->SolveIncremental({3, 0.05, 10}, &result, &error));
  ASSERT_EQ(ChainFaultsForTesting().fail_factorization_in, 0) << "the hook fired";
  EXPECT_EQ(chain_->transaction_state(), UpdateTransaction::State::kUpdateOpen);
  chain_->RollbackUpdate(own_.get());
  ExpectAsTheTwin();
}

// The solve succeeds and the marginalization after it fails: the committed
// solve is undone with the rest.
TEST_P(FailedUpdateTest, AFailedStepAfterTheSolveUndoesTheSolveToo) {
  ASSERT_NO_FATAL_FAILURE(ChangeEverything());
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(chain_->SolveIncremental({3, 0.05, 10}, &result, &error)) << error;
  EXPECT_NE(chain_->transaction_state(), UpdateTransaction::State::kUpdateOpen);
  ChainFaultsForTesting().fail_marginalization_in = 1;
  EXPECT_FALSE(chain_->MarginalizeOldest(&error));
  ASSERT_EQ(ChainFaultsForTesting().fail_marginalization_in, 0) << "the hook fired";
  chain_->RollbackUpdate(own_.get());
  ExpectAsTheTwin();
}

// A committed update is not undone: a rollback after it changes nothing.
TEST_P(FailedUpdateTest, ACommittedUpdateStays) {
  ASSERT_NO_FATAL_FAILURE(ChangeEverything());
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(chain_->SolveIncremental({3, 0.05, 10}, &result, &error)) << error;
  chain_->CommitUpdate();
  EXPECT_EQ(chain_->transaction_state(), UpdateTransaction::State::kNothing);
  const std::size_t size = chain_->size();
  const std::array<bool, 2> edge = own_->psd_at_edge;
  chain_->RollbackUpdate(own_.get());
  EXPECT_EQ(chain_->size(), size);
  EXPECT_EQ(own_->psd_at_edge, edge);
}

// The online window's priors (set_new_prior_for_new_samples): a window of
// samples appended under two priors (theta1 constant acceleration, then
// constant velocity), then an update that sets a new reading std, which
// rebuilds every sample under one prior, and fails: the mix is put back,
// bit for bit. The rebuild forgets the marginalization prior's theta1
// acceleration, since the first sample's own model changes (the current
// prior's does not).
class FailedUpdateOfAMixedWindowTest : public FailedUpdateTest {
 protected:
  static constexpr std::size_t kLater = 10;  // of the kFed, under the second prior

  void SetUp() override {
    sim_ = testing::SimulateBundled("sample_async.yaml", &scenario_);
    scenario_.model.taxel_pitch = 0.0349;
    later_ = MixedPrior(scenario_.model, 30.0, 0.2);
    later_.model[0] = MotionModel::kConstantVelocity;
    later_.psd(0) = 0.5;
    for (auto* chain : {&chain_, &twin_}) {
      chain->reset(new Chain(scenario_.model, EstimatorOptions()));
      (*chain)->set_incremental(GetParam());
      (*chain)->set_new_prior_for_new_samples(true);
      (*chain)->SetMotionPrior(MixedPrior(scenario_.model, 30.0, 0.2));
      ASSERT_NO_FATAL_FAILURE(FeedLikeTheWindow(scenario_.model, sim_.log, kFed - kLater, kWindow,
                                                3, chain->get(), GetParam()));
      (*chain)->SetMotionPrior(later_);
      ASSERT_NO_FATAL_FAILURE(FeedLikeTheWindow(scenario_.model, sim_.log, kFed, kWindow, 3,
                                                chain->get(), GetParam(), kFed - kLater));
    }
    for (auto* own : {&own_, &twin_own_}) {
      own->reset(new WindowOwnState(scenario_.model, 2.0));
      (*own)->consider.SetOrigin(chain_->Estimate(0));
      for (std::size_t k = 0; k < kFed; ++k) (*own)->inputs.Add(sim_.log.samples[k]);
    }
    ASSERT_EQ(chain_->sample(0).motion_model[0], MotionModel::kConstantAcceleration)
        << "the case under test: the window mixes two priors";
    ASSERT_EQ(chain_->sample(chain_->size() - 1).motion_model[0],
              MotionModel::kConstantVelocity);
  }

  MotionPrior later_;
};

TEST_P(FailedUpdateOfAMixedWindowTest, ANewReadingStdIsRolledBackToTheMix) {
  chain_->BeginUpdate(*own_);
  MotionPrior new_std = later_;
  new_std.reading_std *= 1.5;
  ASSERT_NE(chain_->prior().information.row(StateIndex::kThetaDdot).cwiseAbs().maxCoeff(), 0.0);
  chain_->SetMotionPrior(new_std);
  EXPECT_EQ(chain_->prior().information.row(StateIndex::kThetaDdot).cwiseAbs().maxCoeff(), 0.0)
      << "the first sample's theta1 acceleration is held now: the prior forgets it";
  EXPECT_EQ(chain_->sample(0).motion_model, new_std.model);
  AppendLikeTheWindow(scenario_.model, sim_.log, kFed, chain_.get());
  ChainFaultsForTesting().fail_factorization_in = 2;
  ChainSolveResult result;
  std::string error;
  EXPECT_FALSE(chain_->SolveIncremental({3, 0.05, 10}, &result, &error));
  ASSERT_EQ(ChainFaultsForTesting().fail_factorization_in, 0) << "the hook fired";
  chain_->RollbackUpdate(own_.get());
  ExpectAsTheTwin();
}

INSTANTIATE_TEST_SUITE_P(FullAndIncremental, FailedUpdateOfAMixedWindowTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& param) {
                           return param.param ? "Incremental" : "Full";
                         });

INSTANTIATE_TEST_SUITE_P(FullAndIncremental, FailedUpdateTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& param) {
                           return param.param ? "Incremental" : "Full";
                         });

}  // namespace
}  // namespace internal
}  // namespace cradle
