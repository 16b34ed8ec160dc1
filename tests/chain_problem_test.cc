// The problem's linearization against Ceres evaluating the same residual
// blocks: every residual of the registry must be in the normal equations,
// and the blocks assembled from stored unary terms must be the same ones.
#include "solver/chain_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "chain_test_util.h"
#include "gtest/gtest.h"
#include "solver/arm_offset_rate.h"
#include "solver/chain.h"
#include "solver/sample_start.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

// A problem over the first n samples of the bundled sample (2 % outliers),
// both motion models, moving arms' rates, states scattered around the
// prediction (so every residual is non-zero and some readings are
// down-weighted), and a marginalization prior on the first sample.
void BuildProblem(std::size_t n, ChainProblem* problem) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  problem->SetMotionPrior(MixedPrior(scenario.model, 20.0, 0.3));
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  StateVector previous = StateVector::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const TactileSample& s = sim.log.samples[k];
    const std::array<double, 2> reading = {s.theta1, s.theta2};
    const Eigen::Vector2d offset = scenario.model.arm_offset;
    const Eigen::Vector2d guess = FirstAngleGuess(reading);
    StateVector x = k == 0 ? InitialState(scenario.model, guess, offset)
                           : PredictState(scenario.model, previous, s.t - sim.log.samples[k - 1].t,
                                          offset);
    for (int e = 0; e < kStateSize; ++e) x(e) += 0.01 * normal(random);
    problem->Append(s.t, reading, offset, k == 0, guess, x, false);
    problem->SetArmOffsetRate(k, Eigen::Vector2d(0.01 * normal(random), 0.01 * normal(random)));
    previous = x;
  }
  LinearPrior prior;
  const StateMatrix a = StateMatrix::Random();
  prior.information = a * a.transpose() + StateMatrix::Identity();
  prior.gradient = StateVector::Random();
  prior.linearization_point = problem->sample(0).x + 0.01 * StateVector::Random();
  problem->SetPrior(prior);
}

// |a_ij - b_ij| / sqrt(h_ii h_jj): the states' units span many orders of
// magnitude (slip in um, accelerations in rad/s^2).
double WorstScaledDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                             const Eigen::VectorXd& scale) {
  return (scale.asDiagonal() * (a - b) * scale.asDiagonal()).cwiseAbs().maxCoeff();
}

Eigen::MatrixXd DenseOf(const BlockTridiagonalSystem& system) {
  const int n = static_cast<int>(system.diagonal.size());
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(kStateSize * n, kStateSize * n);
  for (int k = 0; k < n; ++k) {
    h.block<kStateSize, kStateSize>(kStateSize * k, kStateSize * k) = system.diagonal[k];
    if (k + 1 < n) {
      h.block<kStateSize, kStateSize>(kStateSize * k, kStateSize * (k + 1)) = system.upper[k];
      h.block<kStateSize, kStateSize>(kStateSize * (k + 1), kStateSize * k) =
          system.upper[k].transpose();
    }
  }
  return h;
}

Eigen::VectorXd GradientOf(const BlockTridiagonalSystem& system) {
  Eigen::VectorXd g(kStateSize * system.gradient.size());
  for (std::size_t k = 0; k < system.gradient.size(); ++k) {
    g.segment<kStateSize>(kStateSize * static_cast<long>(k)) = system.gradient[k];
  }
  return g;
}

TEST(ChainProblem, LinearizeHoldsEveryResidualBlockOfTheRegistry) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;  // Huber 3 sigma
  ChainProblem problem(scenario.model, options);
  BuildProblem(80, &problem);
  BlockTridiagonalSystem system;
  const double cost = problem.Linearize(&system);
  int outliers = 0;
  for (std::size_t k = 0; k < problem.size(); ++k) {
    outliers += problem.sample(k).outlier[0] + problem.sample(k).outlier[1];
  }
  EXPECT_GE(outliers, 1) << "the problem must exercise the robust loss";

  const Eigen::MatrixXd expected = DenseInformation(problem, options.residuals.huber_width);
  const Eigen::VectorXd scale = expected.diagonal().cwiseSqrt().cwiseInverse();
  EXPECT_LT(WorstScaledDifference(DenseOf(system), expected, scale), 1e-9);
  const Eigen::VectorXd expected_gradient = DenseGradient(problem, options.residuals.huber_width);
  EXPECT_LT((scale.asDiagonal() * (GradientOf(system) - expected_gradient)).cwiseAbs().maxCoeff(),
            1e-9 * std::max(1.0, (scale.asDiagonal() * expected_gradient).cwiseAbs().maxCoeff()));
  const LinearPrior& prior = problem.prior();
  const StateVector delta = problem.sample(0).x - prior.linearization_point;
  const double expected_cost = CeresCost(problem, options.residuals.huber_width) +
                               prior.gradient.dot(delta) +
                               0.5 * delta.dot(prior.information * delta);
  EXPECT_NEAR(cost, expected_cost, 1e-10 * expected_cost);
}

TEST(ChainProblem, BlocksAssembledFromStoredUnaryTermsAreTheLinearization) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  ChainProblem problem(scenario.model, EstimatorOptions());
  BuildProblem(40, &problem);
  BlockTridiagonalSystem linearized, assembled;
  RingDeque<UnaryTerms> unary;
  const double cost = problem.Linearize(&linearized, &unary);
  ASSERT_EQ(unary.size(), problem.size());
  assembled.Resize(problem.size());
  double assembled_cost = 0.0, block_cost = 0.0;
  for (std::size_t k = 0; k < problem.size(); ++k) {
    assembled_cost += problem.AssembleBlock(k, unary, &assembled);
    block_cost += problem.BlockCost(k, unary);
  }
  const Eigen::MatrixXd h = DenseOf(linearized);
  const Eigen::VectorXd scale = h.diagonal().cwiseSqrt().cwiseInverse();
  EXPECT_LT(WorstScaledDifference(DenseOf(assembled), h, scale), 1e-12);
  EXPECT_LT((scale.asDiagonal() * (GradientOf(assembled) - GradientOf(linearized)))
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
  EXPECT_NEAR(assembled_cost, cost, 1e-12 * cost);
  EXPECT_NEAR(block_cost, cost, 1e-12 * cost);
}

TEST(ChainProblem, WhatAMotionPriorChangeInvalidates) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  ChainProblem problem(scenario.model, EstimatorOptions());
  BuildProblem(10, &problem);
  const MotionPrior start = problem.motion_prior();
  const std::uint64_t version = problem.motion_version();
  EXPECT_FALSE(problem.SetMotionPrior(start));
  EXPECT_EQ(problem.motion_version(), version) << "the same prior changes nothing";

  MotionPrior psd = start;
  psd.psd *= 2.0;
  const PairBlocks* before = problem.sample(1).pair.get();
  EXPECT_FALSE(problem.SetMotionPrior(psd)) << "a PSD leaves the unary terms as they were";
  EXPECT_EQ(problem.motion_version(), version + 1);
  EXPECT_NE(problem.sample(1).pair.get(), before) << "the pair blocks are rebuilt";

  MotionPrior std_change = psd;
  std_change.reading_std *= 1.5;
  EXPECT_TRUE(problem.SetMotionPrior(std_change)) << "the readings' weights change";

  MotionPrior model_change = std_change;
  model_change.model[0] = MotionModel::kConstantVelocity;
  ASSERT_NE(problem.prior().information(StateIndex::kThetaDdot, StateIndex::kThetaDdot), 0.0);
  EXPECT_TRUE(problem.SetMotionPrior(model_change)) << "theta1's acceleration is now held";
  EXPECT_EQ(problem.prior().information.row(StateIndex::kThetaDdot).cwiseAbs().maxCoeff(), 0.0)
      << "the marginalization prior forgets the acceleration whose model changed";
}

// The online window's retunes (set_new_prior_for_new_samples): a new PSD
// or model reaches the samples appended from then on, each older sample
// keeping its held accelerations and its pair blocks, so that nothing of
// the window's linearization changes; a new reading std still reaches every
// sample (their reading terms carry it).
TEST(ChainProblem, ANewPriorForNewSamplesLeavesTheWindowAsItWas) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  ChainProblem problem(scenario.model, EstimatorOptions());
  BuildProblem(10, &problem);
  problem.set_new_prior_for_new_samples(true);
  const MotionPrior start = problem.motion_prior();
  const std::uint64_t version = problem.motion_version();
  const LinearPrior marginal = problem.prior();
  std::vector<const PairBlocks*> pairs;
  for (std::size_t k = 1; k < problem.size(); ++k) pairs.push_back(problem.sample(k).pair.get());

  MotionPrior retuned = start;
  retuned.psd *= 2.0;
  retuned.model[0] = MotionModel::kConstantVelocity;  // was constant acceleration
  EXPECT_FALSE(problem.SetMotionPrior(retuned)) << "no sample's unary terms change";
  EXPECT_EQ(problem.motion_version(), version) << "no pair block changes";
  EXPECT_EQ(problem.motion_prior(), retuned);
  for (std::size_t k = 1; k < problem.size(); ++k) {
    EXPECT_EQ(problem.sample(k).pair.get(), pairs[k - 1]) << "sample " << k;
    EXPECT_EQ(problem.sample(k).motion_model, start.model) << "sample " << k;
  }
  EXPECT_EQ(problem.prior().information, marginal.information)
      << "the marginalization prior's sample keeps its model and what is said of it";

  // The next sample follows the new prior: its held acceleration and its
  // pair blocks are those of a problem that had it all along.
  const TactileSample& s = sim.log.samples[10];
  const std::array<double, 2> reading = {s.theta1, s.theta2};
  const StateVector x = problem.sample(9).x;
  problem.Append(s.t, reading, scenario.model.arm_offset, false, FirstAngleGuess(reading), x,
                 false);
  EXPECT_EQ(problem.sample(10).motion_model, retuned.model);
  ChainProblem fresh(scenario.model, EstimatorOptions());
  fresh.SetMotionPrior(retuned);
  fresh.Append(problem.sample(9).t, problem.sample(9).reading, scenario.model.arm_offset, false,
               FirstAngleGuess(reading), x, false);
  fresh.Append(s.t, reading, scenario.model.arm_offset, false, FirstAngleGuess(reading), x, false);
  EXPECT_EQ(problem.sample(10).pair->j_a, fresh.sample(1).pair->j_a);
  EXPECT_EQ(problem.sample(10).pair->j_b, fresh.sample(1).pair->j_b);
  UnaryTerms held, expected;
  problem.LinearizeUnary(&problem.sample(10), &held);
  fresh.LinearizeUnary(&fresh.sample(1), &expected);
  EXPECT_EQ(held.h, expected.h) << "theta1's acceleration held from the new sample on";

  MotionPrior std_change = retuned;
  std_change.reading_std *= 1.5;
  EXPECT_TRUE(problem.SetMotionPrior(std_change)) << "the readings' weights change";
  EXPECT_EQ(problem.motion_version(), version + 1);
  for (std::size_t k = 0; k < problem.size(); ++k) {
    EXPECT_EQ(problem.sample(k).motion_model, std_change.model) << "sample " << k;
  }
  EXPECT_NE(problem.sample(1).pair.get(), pairs[0]) << "every pair rebuilt";
}

// A new PSD with a reach (the online window's retunes): the pairs of the
// newest `reach` samples are rebuilt, older ones keep theirs, and
// PairsChangedSince says from which sample's time the blocks changed (what
// the incremental update re-eliminates from).
TEST(ChainProblem, ANewPsdReachesTheNewestPairsOnly) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  ChainProblem problem(scenario.model, EstimatorOptions());
  BuildProblem(10, &problem);
  constexpr std::size_t kReach = 3;
  problem.set_new_prior_for_new_samples(true, kReach);
  const std::uint64_t version = problem.motion_version();
  std::vector<const PairBlocks*> pairs;
  for (std::size_t k = 1; k < problem.size(); ++k) pairs.push_back(problem.sample(k).pair.get());
  MotionPrior psd = problem.motion_prior();
  psd.psd *= 2.0;
  EXPECT_EQ(problem.FirstRebuiltBy(psd), problem.size() - kReach);
  EXPECT_FALSE(problem.SetMotionPrior(psd));
  EXPECT_EQ(problem.motion_version(), version + 1);
  for (std::size_t k = 1; k < problem.size(); ++k) {
    const bool rebuilt = problem.sample(k).pair.get() != pairs[k - 1];
    EXPECT_EQ(rebuilt, k >= problem.size() - kReach) << "sample " << k;
  }
  EXPECT_EQ(problem.PairsChangedSince(version), problem.sample(problem.size() - kReach).t);
  EXPECT_EQ(problem.PairsChangedSince(version + 1), std::numeric_limits<double>::infinity());
  // Past the rebuilds it keeps, the first one is forgotten: from then on
  // every pair may have changed.
  for (int i = 0; i < 8; ++i) {
    psd.psd *= 2.0;
    problem.SetMotionPrior(psd);
  }
  EXPECT_EQ(problem.PairsChangedSince(version + 1), problem.sample(problem.size() - kReach).t);
  EXPECT_EQ(problem.PairsChangedSince(version), -std::numeric_limits<double>::infinity());
}

// A sensor's return after a gap (RestartAngle): the prior's cost, as a
// function of the first sample's state, is the old one minimized over the
// restarted angle's entries and both lengths and their rates, plus the
// first sample's start prior on those (up to a constant), computed here by
// the dense Schur complement.
TEST(ChainProblem, ARestartedAngleKeepsThePriorOfTheRestOnly) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  const EstimatorOptions options;
  for (int j = 0; j < 2; ++j) {
    ChainProblem problem(scenario.model, options);
    BuildProblem(5, &problem);
    const LinearPrior before = problem.prior();
    ASSERT_TRUE(problem.RestartAngle(j));
    const LinearPrior after = problem.prior();
    const std::vector<int> dropped = {StateIndex::kTheta + j, StateIndex::kThetaDot + j,
                                      StateIndex::kThetaDdot + j, StateIndex::kL,
                                      StateIndex::kL + 1, StateIndex::kLDot, StateIndex::kLDot + 1};
    const auto cost = [](const LinearPrior& p, const StateVector& x) {
      const StateVector d = x - p.linearization_point;
      return p.gradient.dot(d) + 0.5 * d.dot(p.information * d);
    };
    // The old cost minimized over the dropped entries, at x's kept ones.
    const auto profiled = [&](const StateVector& x) {
      Eigen::Matrix<double, 7, 7> h_dd;
      Eigen::Matrix<double, 7, 1> g_d;
      const StateVector d = x - before.linearization_point;
      for (int a = 0; a < 7; ++a) {
        g_d(a) = before.gradient(dropped[a]);
        for (int e = 0; e < kStateSize; ++e) {
          if (std::find(dropped.begin(), dropped.end(), e) == dropped.end()) {
            g_d(a) += before.information(dropped[a], e) * d(e);
          }
        }
        for (int b = 0; b < 7; ++b) h_dd(a, b) = before.information(dropped[a], dropped[b]);
      }
      const Eigen::Matrix<double, 7, 1> step = -h_dd.ldlt().solve(g_d);
      StateVector y = x;
      for (int a = 0; a < 7; ++a) y(dropped[a]) = before.linearization_point(dropped[a]) + step(a);
      return cost(before, y);
    };
    const EstimatorOptions::Prior& start = options.prior;
    const auto start_cost = [&](const StateVector& x) {
      const auto term = [](double e, double sigma) { return 0.5 * e * e / (sigma * sigma); };
      double c = term(x(StateIndex::kThetaDot + j), start.initial_rate_std);
      if (problem.sample(0).motion_model[j] == MotionModel::kConstantAcceleration) {
        c += term(x(StateIndex::kThetaDdot + j), start.initial_acceleration_std);
      }
      c += term(x(StateIndex::kTheta + j) - problem.sample(0).x(StateIndex::kTheta + j),
                start.initial_angle_std);
      for (int i = 0; i < 2; ++i) {
        const double half = 0.5 * scenario.model.link_lengths(i);
        c += term(x(StateIndex::kL + i) - half, half);
        c += term(x(StateIndex::kLDot + i), start.initial_rate_std * 2.0 * half);
      }
      return c;
    };
    const StateVector x0 = problem.sample(0).x;
    const double offset = cost(after, x0) - profiled(x0) - start_cost(x0);
    for (int trial = 0; trial < 20; ++trial) {
      const StateVector x = x0 + 0.05 * StateVector::Random();
      const double expected = profiled(x) + start_cost(x) + offset;
      EXPECT_NEAR(cost(after, x), expected, 1e-9 * (1.0 + std::abs(expected)))
          << "angle " << j << ", trial " << trial;
    }
  }
}

TEST(ChainProblem, TheOldestSampleLeavesAndComesBack) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  ChainProblem problem(scenario.model, EstimatorOptions());
  BuildProblem(5, &problem);
  const double t0 = problem.sample(0).t, t1 = problem.sample(1).t;
  ChainSample leaving = problem.PopOldest();
  EXPECT_EQ(leaving.t, t0);
  ASSERT_EQ(problem.size(), 4u);
  EXPECT_EQ(problem.sample(0).t, t1);
  EXPECT_TRUE(problem.sample(0).pair) << "kept until DropFirstPair";
  problem.PushOldest(std::move(leaving));
  EXPECT_EQ(problem.sample(0).t, t0);
  EXPECT_TRUE(problem.sample(1).pair);
  problem.PopOldest();
  problem.DropFirstPair();
  EXPECT_FALSE(problem.sample(0).pair);
  const auto pair_residuals = [&problem](std::size_t k) {
    int count = 0;
    for (const RegisteredResidual& residual : problem.Residuals(k)) count += residual.on_pair;
    return count;
  };
  EXPECT_EQ(pair_residuals(0), 0);
  EXPECT_EQ(pair_residuals(1), 2) << "the motion prior and eq. 12";
}

}  // namespace
}  // namespace internal
}  // namespace cradle
