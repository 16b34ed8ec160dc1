// The chain's problem evaluated independently of its own linearization:
// every residual block of the registry (ChainSample) handed to Ceres. For
// Chain and ChainProblem alike (sample(k), size(), has_prior(), prior()).
#ifndef CRADLE_TESTS_CHAIN_TEST_UTIL_H_
#define CRADLE_TESTS_CHAIN_TEST_UTIL_H_

#include <array>
#include <cstring>
#include <utility>
#include <functional>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "cradle/tactile_log.h"
#include "gtest/gtest.h"
#include "solver/chain.h"
#include "solver/chain_inputs.h"
#include "solver/chain_problem.h"
#include "solver/chain_solution.h"
#include "solver/gauss_newton.h"
#include "solver/incremental_smoother.h"
#include "solver/sample_start.h"
#include "solver/update_transaction.h"

namespace cradle {
namespace internal {

// Whether two values hold the same bits (NaN readings included, which ==
// would call different).
template <typename T>
bool SameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// The newest sample's estimate, which the window predicts the next one
// from: its state, plus its pending step in a Chain.
inline StateVector NewestEstimate(const Chain& chain) { return chain.Estimate(chain.size() - 1); }
inline StateVector NewestEstimate(const ChainProblem& problem) {
  return problem.sample(problem.size() - 1).x;
}

// Appends sample k of a log to a chain (Chain or ChainProblem) the way the
// online window does (AppendOnline, its inputs from the log's samples up to
// k).
template <typename ChainLike>
void AppendLikeTheWindow(const Model& model, const TactileLog& log, std::size_t k,
                         ChainLike* chain) {
  InputBuilder inputs(model.arm_offset, EstimatorOptions().stuck_seconds);
  for (std::size_t i = 0; i < k; ++i) inputs.Add(log.samples[i]);
  const SampleInputs in = inputs.Add(log.samples[k]);
  const StateVector newest = chain->size() == 0 ? StateVector::Zero() : NewestEstimate(*chain);
  AppendOnline(model, in, inputs, newest, chain);
}

// Feeds samples [from, n) of a log to a chain the way the online window
// does (AppendLikeTheWindow, a few Gauss-Newton steps per sample),
// marginalizing beyond `window` samples.
// `after_solve`, when given, sees each solve's result before the oldest
// sample leaves.
inline void FeedLikeTheWindow(const Model& model, const TactileLog& log, std::size_t n,
                              std::size_t window, int iterations, Chain* chain,
                              bool incremental = false, std::size_t from = 0,
                              const std::function<void(const ChainSolveResult&)>& after_solve = {}) {
  std::string error;
  ChainSolveResult result;
  for (std::size_t k = from; k < n; ++k) {
    AppendLikeTheWindow(model, log, k, chain);
    if (incremental) {
      ASSERT_TRUE(chain->SolveIncremental({iterations, 0.05, 10}, &result, &error)) << error;
    } else {
      ASSERT_TRUE(chain->Solve(iterations, &result, &error)) << error;
    }
    if (after_solve) after_solve(result);
    if (chain->size() > window) {
      ASSERT_TRUE(chain->MarginalizeOldest(&error)) << error;
    }
  }
}

// The rooms of a chain (chain.h) driven one by one, by the solves Chain
// runs (SolveInTransaction, UpdateInTransaction), so that a test can look at
// the problem, the solution and the transaction between the steps.
struct ChainRooms {
  ChainRooms(const Model& model, const EstimatorOptions& options) : problem(model, options) {}

  // A full solve collecting the unary terms (as an incremental chain's),
  // committed when it succeeds, rolled back when it fails.
  bool FullSolve(int max_iterations, ChainSolveResult* result, std::string* error) {
    return SolveInTransaction(max_iterations, true, true, &problem, &solution, &workspace,
                              &transaction, result, error);
  }

  // An incremental update of the newest sample, committed when it solves,
  // rolled back otherwise.
  IncrementalOutcome Incremental(const IncrementalSettings& settings, ChainSolveResult* result,
                                 std::string* error) {
    return UpdateInTransaction(settings, &problem, &solution, &transaction, result, error);
  }

  ChainProblem problem;
  ChainSolution solution;
  GaussNewtonWorkspace workspace;
  UpdateTransaction transaction;
};

// theta1 under the constant-acceleration prior (q_acceleration, rad^2/s^5),
// theta2 under the constant-velocity one (q_velocity, rad^2/s^3): every
// check below covers both models.
inline MotionPrior MixedPrior(const Model& model, double q_acceleration, double q_velocity) {
  MotionPrior prior;
  prior.model = {MotionModel::kConstantAcceleration, MotionModel::kConstantVelocity};
  prior.psd = Eigen::Vector2d(q_acceleration, q_velocity);
  prior.reading_std.setConstant(model.theta_std);
  return prior;
}

// `samples` samples of `log` under MixedPrior(model, 30, 0.2), solved in
// full and committed, then the next sample appended: what an incremental
// update starts from.
inline void SolveThenAppendOne(const Model& model, const TactileLog& log, std::size_t samples,
                               ChainRooms* rooms) {
  rooms->problem.SetMotionPrior(MixedPrior(model, 30.0, 0.2));
  for (std::size_t k = 0; k < samples; ++k) AppendLikeTheWindow(model, log, k, &rooms->problem);
  ChainSolveResult result;
  std::string error;
  ASSERT_TRUE(rooms->FullSolve(5, &result, &error)) << error;
  AppendLikeTheWindow(model, log, samples, &rooms->problem);
}

// Every residual block of a chain's window evaluated by Ceres at the current
// states: `visit(blocks, weight, r, jacobians)` with the Huber weight of a
// reading (as ceres::HuberLoss gives it), 1 otherwise.
using BlockJacobian = Eigen::Matrix<double, Eigen::Dynamic, kStateSize, Eigen::RowMajor>;
template <typename ChainLike>
void VisitResidualBlocks(
    const ChainLike& chain, double huber_width,
    const std::function<void(const std::vector<int>&, double, const Eigen::VectorXd&,
                             const std::vector<BlockJacobian>&)>& visit) {
  const auto add = [&](const ceres::CostFunction& f, const std::vector<int>& blocks,
                       bool robust) {
    std::vector<const double*> parameters;
    for (int b : blocks) parameters.push_back(chain.sample(b).x.data());
    const int m = f.num_residuals();
    Eigen::VectorXd r(m);
    std::vector<BlockJacobian> j(blocks.size(), BlockJacobian(m, kStateSize));
    std::vector<double*> jacobians;
    for (auto& block : j) jacobians.push_back(block.data());
    ASSERT_TRUE(f.Evaluate(parameters.data(), r.data(), jacobians.data()));
    double weight = 1.0;
    if (robust && huber_width > 0.0 && r.norm() > huber_width) weight = huber_width / r.norm();
    visit(blocks, weight, r, j);
  };
  const int n = static_cast<int>(chain.size());
  for (int k = 0; k < n; ++k) {
    for (const RegisteredResidual& residual : chain.Residuals(static_cast<std::size_t>(k))) {
      // The registry's loss is the one the caller expects of a reading.
      const bool robust = residual.huber_width > 0.0;
      if (robust) {
        EXPECT_EQ(residual.huber_width, huber_width);
      }
      ASSERT_TRUE(!residual.on_pair || k > 0) << "a pair residual on the first sample";
      add(*residual.cost_function, residual.on_pair ? std::vector<int>{k - 1, k} : std::vector<int>{k},
          robust);
    }
  }
}

// The normal equations' information of a chain's window built independently
// of the chain's own linearization (VisitResidualBlocks), with the
// marginalization prior's information, as one dense matrix.
template <typename ChainLike>
Eigen::MatrixXd DenseInformation(const ChainLike& chain, double huber_width) {
  const int n = static_cast<int>(chain.size());
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(kStateSize * n, kStateSize * n);
  VisitResidualBlocks(chain, huber_width,
                      [&](const std::vector<int>& blocks, double weight, const Eigen::VectorXd&,
                          const std::vector<BlockJacobian>& j) {
                        for (std::size_t a = 0; a < blocks.size(); ++a) {
                          for (std::size_t b = 0; b < blocks.size(); ++b) {
                            h.block<kStateSize, kStateSize>(kStateSize * blocks[a],
                                                            kStateSize * blocks[b]) +=
                                weight * j[a].transpose() * j[b];
                          }
                        }
                      });
  if (chain.has_prior()) h.topLeftCorner<kStateSize, kStateSize>() += chain.prior().information;
  return h;
}

// The gradient of the same problem at the current states, the prior's
// linear term included.
template <typename ChainLike>
Eigen::VectorXd DenseGradient(const ChainLike& chain, double huber_width) {
  const int n = static_cast<int>(chain.size());
  Eigen::VectorXd g = Eigen::VectorXd::Zero(kStateSize * n);
  VisitResidualBlocks(chain, huber_width,
                      [&](const std::vector<int>& blocks, double weight,
                          const Eigen::VectorXd& r, const std::vector<BlockJacobian>& j) {
                        for (std::size_t a = 0; a < blocks.size(); ++a) {
                          g.segment<kStateSize>(kStateSize * blocks[a]) +=
                              weight * j[a].transpose() * r;
                        }
                      });
  if (chain.has_prior()) {
    const LinearPrior& prior = chain.prior();
    g.head<kStateSize>() +=
        prior.gradient + prior.information * (chain.sample(0).x - prior.linearization_point);
  }
  return g;
}

// Every residual block of the registry added to `problem` over the states
// *x (one per sample; they start as the chain's), the readings with a
// ceres::HuberLoss when huber_width > 0. The problem owns them (built for
// it by the registry, ChainProblem::Residuals).
template <typename ChainLike>
void AddToCeresProblem(const ChainLike& chain, double huber_width, std::vector<StateVector>* x,
                       ceres::Problem* problem) {
  x->clear();
  for (std::size_t k = 0; k < chain.size(); ++k) x->push_back(chain.sample(k).x);
  for (std::size_t k = 0; k < chain.size(); ++k) {
    double* x_k = (*x)[k].data();
    for (RegisteredResidual& residual : chain.Residuals(k)) {
      if (residual.huber_width > 0.0) {
        EXPECT_EQ(residual.huber_width, huber_width);
      }
      ceres::LossFunction* loss =
          residual.huber_width > 0.0 ? new ceres::HuberLoss(huber_width) : nullptr;
      if (residual.on_pair) {
        problem->AddResidualBlock(residual.cost_function.release(), loss, (*x)[k - 1].data(), x_k);
      } else {
        problem->AddResidualBlock(residual.cost_function.release(), loss, x_k);
      }
    }
  }
}

// The Gauss-Newton cost of the chain's problem, evaluated by Ceres.
template <typename ChainLike>
double CeresCost(const ChainLike& chain, double huber_width) {
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  std::vector<StateVector> x;
  AddToCeresProblem(chain, huber_width, &x, &problem);
  double cost = 0.0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return cost;
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_TESTS_CHAIN_TEST_UTIL_H_
