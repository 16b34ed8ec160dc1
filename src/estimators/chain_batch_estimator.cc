#include "estimators/chain_batch_estimator.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "ceres/ceres.h"
#include "ceres/jet.h"
#include "cradle/direct_estimator.h"
#include "cradle/state.h"
#include "estimators/offline_prior.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "estimators/chain_terms.h"
#include "solver/residuals.h"

namespace cradle {
namespace internal {

ChainMotionPrior ChooseChainMotionPrior(const Model& model, const TactileLog& log,
                                        const EstimatorOptions& options) {
  const int m = model.chain.contact_count();
  ChainMotionPrior out;
  out.model.resize(m);
  out.psd.resize(m);
  out.reading_std.resize(m);
  out.psd_at_limit.assign(m, false);
  // ChooseMotionPrior weighs each skin on its own readings (a bank of
  // filters per sensor): the paper's object's two skins at a time, each
  // pair's skins with their own std as the contacted pair's are
  // (ContactedPairModel). A third skin alone goes with a second that has no
  // reading (the starting prior, left out).
  for (int first = 0; first < m; first += 2) {
    const bool has_second = first + 1 < m;
    const ModelContact& a = model.chain.contacts[first];
    const ModelContact& b = model.chain.contacts[has_second ? first + 1 : first];
    Model pair = model;
    pair.chain = ModelChain();
    pair.arm_theta_std = Eigen::Vector2d(a.theta_std, b.theta_std);
    TactileLog two;
    two.samples.reserve(log.samples.size());
    for (const TactileSample& s : log.samples) {
      TactileSample row;
      row.t = s.t;
      row.theta1 = s.theta(first);
      row.theta2 = has_second ? s.theta(first + 1) : std::nan("");
      two.samples.push_back(row);
    }
    std::array<bool, 2> at_limit{};
    MotionPrior prior = ChooseMotionPrior(pair, two, options, &at_limit);
    if (!has_second) prior.reading_std(1) = pair.skin_theta_std(1);  // no warning
    for (int j = 0; j < 2 && first + j < m; ++j) {
      out.model[first + j] = prior.model[j];
      out.psd[first + j] = prior.psd(j);
      out.reading_std[first + j] = prior.reading_std(j);
      out.psd_at_limit[first + j] = at_limit[j];
    }
    for (std::string& warning : ThetaStdWarnings(pair, options, prior, first)) {
      out.theta_std_warnings.push_back(std::move(warning));
    }
  }
  return out;
}

namespace {


template <int M>
class ChainSmoother {
 public:
  static constexpr int kSize = StateSizeFor(M);

  ChainSmoother(const Model& model, const TactileLog& log, const EstimatorOptions& options,
                const ChainMotionPrior& prior)
      : model_(model),
        log_(log),
        options_(options),
        prior_(prior),
        geometry_(ChainGeometryOfModel(model)) {}

  bool Run(const ChainStateTrajectory& start, ChainStateTrajectory* estimate,
           LogEstimationReport* report, std::string* error) {
    const std::size_t n = log_.samples.size();
    const StateLayout& layout = start.layout;
    states_.assign(n, Eigen::Matrix<double, kSize, 1>::Zero());
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < M; ++c) {
        states_[i](Entry<M>(StateQuantity::kTheta, c)) = start.value[i][layout.theta_column(c)];
        states_[i](Entry<M>(StateQuantity::kL, c)) = start.value[i][layout.l_column(c)];
        states_[i](Entry<M>(StateQuantity::kSlip, c)) = start.value[i][layout.d_column(c)];
      }
    }
    ceres::Problem problem;
    BuildProblem(&problem);
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver_options.num_threads = 1;
    solver_options.max_num_iterations = kMaxChainBatchIterations;
    solver_options.function_tolerance = 1e-12;
    solver_options.gradient_tolerance = 1e-14;
    solver_options.parameter_tolerance = 1e-12;
    solver_options.logging_type = ceres::SILENT;
    solver_options.initial_trust_region_radius = 1e12;
    ceres::Solver::Summary summary;
    const auto begin = std::chrono::steady_clock::now();
    ceres::Solve(solver_options, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      *error = "the batch solve failed: " + summary.message;
      return false;
    }
    std::vector<Eigen::MatrixXd> covariance;
    if (!Covariances(&problem, &covariance)) {
      *error = "the batch solve's information is singular: no covariance";
      return false;
    }
    report->solve_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    report->solves = 1;
    report->iterations = report->max_iterations = static_cast<int>(summary.iterations.size()) - 1;
    report->iteration_limit = summary.termination_type == ceres::NO_CONVERGENCE ? 1 : 0;
    return Rows(layout, covariance, estimate, error);
  }

 private:
  using StateVectorM = Eigen::Matrix<double, kSize, 1>;

  void BuildProblem(ceres::Problem* problem) {
    const std::size_t n = log_.samples.size();
    const EstimatorOptions::Residuals& residuals = options_.residuals;
    for (std::size_t i = 0; i < n; ++i) {
      double* x = states_[i].data();
      problem->AddParameterBlock(x, kSize);
      for (int c = 0; c < M; ++c) {
        const double a = geometry_.link_lengths_m[geometry_.contacts[c].link];
        problem->SetParameterLowerBound(x, Entry<M>(StateQuantity::kL, c), 0.0);
        problem->SetParameterUpperBound(x, Entry<M>(StateQuantity::kL, c), a);
      }
      const TactileSample& s = log_.samples[i];
      for (int c = 0; c < M; ++c) {
        if (!s.has_theta(c)) continue;
        ceres::LossFunction* loss =
            residuals.huber_width > 0.0 ? new ceres::HuberLoss(residuals.huber_width) : nullptr;
        reading_blocks_.push_back({i, problem->AddResidualBlock(
                                             new ceres::AutoDiffCostFunction<ReadingTerm<M>, 1, kSize>(
                                                 new ReadingTerm<M>{c, s.theta(c),
                                                                    1.0 / prior_.reading_std[c]}),
                                             loss, x)});
      }
      for (int c = 0; c < M; ++c) {
        if (prior_.model[c] != MotionModel::kConstantVelocity) continue;
        Add(problem, i, new ceres::AutoDiffCostFunction<HeldAccelerationTerm<M>, 1, kSize>(
                            new HeldAccelerationTerm<M>{c}));
      }
      for (int k = 0; k + 1 < M; ++k) {
        Add(problem, i,
            new ceres::AutoDiffCostFunction<ClosureTerm<M>, ClosureTerm<M>::kRows, kSize>(
                new ClosureTerm<M>{&geometry_, k, 1.0 / residuals.position_constraint_std,
                                   1.0 / residuals.velocity_constraint_std}));
      }
      if (i == 0) {
        double angle_guess[M];
        for (int c = 0; c < M; ++c) angle_guess[c] = FirstReading(c);
        Add(problem, i,
            new ceres::AutoDiffCostFunction<FirstSampleTerm<M>, FirstSampleTerm<M>::kRows, kSize>(
                NewFirstSampleTerm<M>(geometry_, options_, angle_guess)));
      }
      if (i + 1 < n) {
        const double dt = log_.samples[i + 1].t - s.t;
        double* next = states_[i + 1].data();
        MotionTerm<M>* motion = NewMotionTerm<M>(dt, prior_, options_);
        pair_blocks_.push_back(
            {i, problem->AddResidualBlock(
                    new ceres::AutoDiffCostFunction<MotionTerm<M>, MotionTerm<M>::kRows, kSize,
                                                    kSize>(motion),
                    nullptr, x, next)});
        pair_blocks_.push_back(
            {i, problem->AddResidualBlock(
                    new ceres::AutoDiffCostFunction<SlipTerm<M>, M, kSize, kSize>(
                        new SlipTerm<M>{&geometry_, 1.0 / residuals.slip_increment_std}),
                    nullptr, x, next)});
      }
    }
  }

  void Add(ceres::Problem* problem, std::size_t i, ceres::CostFunction* cost) {
    unary_blocks_.push_back({i, problem->AddResidualBlock(cost, nullptr, states_[i].data())});
  }

  // Skin c's first reading (the angle guess of the first sample).
  double FirstReading(int c) const {
    for (const TactileSample& s : log_.samples) {
      if (s.has_theta(c)) return s.theta(c);
    }
    return 0.0;
  }

  // The Gauss-Newton information J^T J at the solution (the readings'
  // Jacobians corrected by their Huber loss: weight rho'), block
  // tridiagonal, an entry at its bound removed; its marginal blocks.
  bool Covariances(ceres::Problem* problem, std::vector<Eigen::MatrixXd>* covariance) const {
    const std::size_t n = states_.size();
    std::vector<Eigen::MatrixXd> d(n, Eigen::MatrixXd::Zero(kSize, kSize));
    std::vector<Eigen::MatrixXd> b(n > 0 ? n - 1 : 0, Eigen::MatrixXd::Zero(kSize, kSize));
    bool evaluated = true;
    for (const SampleBlock& block : unary_blocks_) {
      evaluated = AddBlockInformation<kSize>(*problem, block.id, &d[block.sample], nullptr) &&
                  evaluated;
    }
    for (const SampleBlock& block : reading_blocks_) {
      evaluated = AddBlockInformation<kSize>(*problem, block.id, &d[block.sample], nullptr) &&
                  evaluated;
    }
    for (const SampleBlock& block : pair_blocks_) {
      const std::size_t i = block.sample;
      evaluated = AddBlockInformation<kSize>(*problem, block.id, &d[i], nullptr, &d[i + 1], &b[i],
                                             nullptr) &&
                  evaluated;
    }
    std::vector<const double*> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = states_[i].data();
    return evaluated &&
           BoundedMarginalCovariances<M>(geometry_, x, std::move(d), std::move(b), covariance);
  }

  // The state file's rows (ChainRowWriter).
  bool Rows(const StateLayout& layout, const std::vector<Eigen::MatrixXd>& covariance,
            ChainStateTrajectory* estimate, std::string* error) const {
    const std::size_t n = states_.size();
    ChainStateTrajectory out;
    out.layout = layout;
    out.has_std = out.has_flags = true;
    bool psd_at_limit = false;
    for (bool at_limit : prior_.psd_at_limit) psd_at_limit = psd_at_limit || at_limit;
    ChainRowWriter<M> writer(model_, geometry_, layout, options_.residuals.huber_width);
    ChainStateRow row;
    std::string problem;
    for (std::size_t i = 0; i < n; ++i) {
      const TactileSample& s = log_.samples[i];
      if (!writer.Write(states_[i].data(), covariance[i], s, prior_.reading_std, psd_at_limit,
                        &row, &problem)) {
        *error = "row " + std::to_string(i + 1) + " (t = " + std::to_string(s.t) + " s): " + problem;
        return false;
      }
      out.t.push_back(row.t);
      out.value.push_back(std::move(row.value));
      out.std.push_back(std::move(row.std));
      out.flags.push_back(row.flags);
      out.theta_covariance.push_back(std::move(row.theta_covariance));
    }
    *estimate = std::move(out);
    return true;
  }

  const Model& model_;
  const TactileLog& log_;
  const EstimatorOptions& options_;
  const ChainMotionPrior& prior_;
  ChainGeometry geometry_;
  std::vector<StateVectorM, Eigen::aligned_allocator<StateVectorM>> states_;
  std::vector<SampleBlock> unary_blocks_;
  std::vector<SampleBlock> reading_blocks_;  // summed after the other unary terms
  std::vector<SampleBlock> pair_blocks_;
};

}  // namespace

void ReportChainMotionPrior(const ChainMotionPrior& chosen, LogEstimationReport* report) {
  for (int j = 0; j < 2; ++j) {
    report->motion_prior.model[j] = chosen.model[j];
    report->motion_prior.psd(j) = chosen.psd[j];
    report->motion_prior.reading_std(j) = chosen.reading_std[j];
    report->motion_psd_at_limit[j] = chosen.psd_at_limit.size() > static_cast<std::size_t>(j) &&
                                     chosen.psd_at_limit[j];
  }
  report->theta_std_warnings = chosen.theta_std_warnings;
  report->further_skins_prior.clear();
  for (std::size_t j = 2; j < chosen.model.size(); ++j) {
    report->further_skins_prior += (j > 2 ? ", " : "") +
                                   DescribeSkinPrior(j, chosen.model[j], chosen.psd[j],
                                                     chosen.reading_std[j]);
  }
}

std::string DescribeSkinPrior(std::size_t skin, MotionModel model, double psd,
                              double reading_std) {
  const bool acceleration = model == MotionModel::kConstantAcceleration;
  char text[160];
  std::snprintf(text, sizeof(text), "theta%zu %s q = %.3g rad^2/s^%d, reading std %.3g rad",
                skin + 1, MotionModelName(model), psd, acceleration ? 5 : 3, reading_std);
  return text;
}

bool CheckChainSmootherInput(const Model& model, const TactileLog& log,
                             const EstimatorOptions& options, const std::string& mode,
                             std::string* error) {
  if (!model.is_chain()) {
    *error = "the M-contact smoother takes an object of N links on M arms (a model with "
             "'contacts:')";
    return false;
  }
  std::string problem;
  if (!options.IsValid(&problem)) {
    *error = "invalid settings: " + problem;
    return false;
  }
  if (model.has_calibration_tolerance()) {
    *error = model.chain.where +
             "the contacts' calibration tolerances (radius_std, offset_std, theta_bias_std) are "
             "not taken for this layout yet (leave them out, or 0)";
    return false;
  }
  if (log.has_arm_offset_columns) {
    *error = "the log has arm offset columns (x_rl, y_rl); " + mode +
             " mode for this layout takes the arms' centres from the model only, for now (on "
             "two arms --mode direct takes them)";
    return false;
  }
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    const double t = log.samples[k].t;
    if (!std::isfinite(t) || (k > 0 && !(t > log.samples[k - 1].t))) {
      *error = "row " + std::to_string(k + 1) + ": t = " + std::to_string(t) +
               " s is not finite or does not increase";
      return false;
    }
  }
  return true;
}

bool EstimateChainBatch(const Model& model, const TactileLog& log, const EstimatorOptions& options,
                        const ChainMotionPrior* prior, ChainStateTrajectory* estimate,
                        LogEstimationReport* report, std::string* error) {
  if (log.samples.size() > kMaxChainBatchRows) {
    *error = "the log has " + std::to_string(log.samples.size()) +
             " rows; batch mode for this layout solves a log whole and takes at most " +
             std::to_string(kMaxChainBatchRows) + " rows for now (split the log, or use --mode "
             "direct)";
    return false;
  }
  if (!CheckChainSmootherInput(model, log, options, "batch", error)) return false;
  // The direct estimate is the solve's start (and checks the log's
  // readings, its time unit and a solvable row).
  ChainStateTrajectory start;
  if (!EstimateChainDirect(model, log, &start, error)) return false;
  const ChainMotionPrior chosen =
      prior != nullptr ? *prior : ChooseChainMotionPrior(model, log, options);
  *report = LogEstimationReport();
  ReportChainMotionPrior(chosen, report);
  switch (model.chain.contact_count()) {
    case 2:
      return ChainSmoother<2>(model, log, options, chosen).Run(start, estimate, report, error);
    case 3:
      return ChainSmoother<3>(model, log, options, chosen).Run(start, estimate, report, error);
    case 4:
      return ChainSmoother<4>(model, log, options, chosen).Run(start, estimate, report, error);
    default:
      *error = "an object on " + std::to_string(model.chain.contact_count()) + " arms";
      return false;
  }
}

}  // namespace internal
}  // namespace cradle
