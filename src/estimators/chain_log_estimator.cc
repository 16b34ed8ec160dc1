// An object of N links on M arms in every mode (EstimateChainLog,
// EstimateChainOnlineStream). Direct solves every layout on its own
// (chain_direct_estimator.cc). The window estimators take a layout whose
// contacted part is the paper's object: two adjacent links on two arms of
// one radius, contact 1 on the nearer link, both lengths to the joint they
// share (chain_geometry.h's rule gives exactly that for sides +1, -1). The
// hanging links never change the contact kinematics (multi-link design
// note), so that part's estimate is the object's: the state, its
// covariance and every flag are the paper's solve's, and the joints and
// hanging links are functions of (theta, l) with their std from the row's
// covariance.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "ceres/jet.h"
#include "cradle/chain_window_estimator.h"
#include "cradle/log_estimator.h"
#include "estimators/chain_batch_estimator.h"
#include "estimators/chain_window_smoother.h"
#include "estimators/contacted_pair.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "solver/consider_covariance.h"

namespace cradle {
namespace internal {

bool ContactedPairModel(const Model& model, Model* pair, std::string* why) {
  const ModelChain& chain = model.chain;
  const std::string name = "objects of " + std::to_string(chain.links()) + " links on " +
                           std::to_string(chain.contact_count()) + " arms";
  // Why not: the M-contact smoothers estimate these layouts.
  const std::string only = " are not the paper's object on their contacted part (two adjacent "
                           "contacted links";
  if (chain.contact_count() != 2) {
    *why = chain.where + name + only + ", each on its own arm)";
    return false;
  }
  const ModelContact& first = chain.contacts[0];
  const ModelContact& second = chain.contacts[1];
  if (second.link != first.link + 1 || first.side != 1 || second.side != -1) {
    *why = chain.where + name + " in this layout" + only +
           ", contact 1 with side +1 and contact 2 with side -1, as the paper's)";
    return false;
  }
  if (first.radius != second.radius) {
    *why = chain.where + "arms of different radii" + only + " on arms of one radius)";
    return false;
  }
  Model out = model;
  out.chain = ModelChain();
  out.arm_radius = first.radius;
  out.arm_offset = second.offset;
  out.link_lengths = Eigen::Vector2d(chain.link_lengths[first.link],
                                     chain.link_lengths[second.link]);
  out.arm_theta_std = Eigen::Vector2d(first.theta_std, second.theta_std);
  // Each arm's calibration tolerances: arm 2's offset is the paper's r_rl,
  // the radii and the skins' zeros each arm's own (independent).
  out.arm_offset_std = second.offset_std;
  out.arm_own_radius_std = Eigen::Vector2d(first.radius_std, second.radius_std);
  out.skin_own_theta_bias_std = Eigen::Vector2d(first.theta_bias_std, second.theta_bias_std);
  // The forces of an N-link object need its hanging links' loads
  // (ComputeChainForceRow): the pair carries no object.
  out.has_object = false;
  out.object = ObjectModel();
  *pair = std::move(out);
  return true;
}

}  // namespace internal

namespace {

using internal::ContactedPairModel;

using internal::ChainGeometry;

// The entries of the paper's state the joints and hanging links depend on.
constexpr int kConfigurationEntries = 4;  // theta1, theta2, l1, l2
using Jet = ceres::Jet<double, kConfigurationEntries>;
constexpr int kConfigurationIndex[kConfigurationEntries] = {
    StateIndex::kTheta, StateIndex::kTheta + 1, StateIndex::kL, StateIndex::kL + 1};

// The columns after the paper's twelve: every joint, then every hanging
// link's angle, their values and std at one row.
//
// Arm 1's own radius tolerance (contacts[0].radius_std, s_r1) moves the
// whole object along arm 1's normal n = (cos theta1, sin theta1) at fixed
// theta and l, and l through eq. 11 (s_q = dq/dr_1, the consider
// covariance's sensitivity, whose s_q s_q^T s_r1^2 the state covariance
// holds already): a joint's variance gains the rest of
// (g_r + g . s_q)^2 s_r1^2, i.e. (g_r^2 + 2 g_r g . s_q) s_r1^2.
class ChainColumns {
 public:
  ChainColumns(const Model& model, const Model& pair, const StateLayout& layout)
      : model_(model),
        geometry_(internal::ChainGeometryOfModel(model)),
        layout_(layout),
        radius1_std_(model.chain.contacts[0].radius_std),
        consider_(pair) {}

  int count() const { return layout_.columns() - first(); }
  int first() const { return layout_.joint_x_column(0); }

  // From the contacted part's theta and l (`q`) and their covariance: values
  // and std (count() each). `start`: the previous row's hanging angles, or
  // empty (hanging straight down); set to this row's.
  bool Compute(const Eigen::Vector4d& q, const Eigen::Matrix4d& covariance,
               const Eigen::Vector4d& by_radius1, std::vector<double>* start, double* value,
               double* std, std::string* problem) const {
    const std::vector<double> theta = {q(0), q(1)}, l = {q(2), q(3)};
    Eigen::MatrixXd by_theta, by_l;
    if (!internal::HangingAngles(model_, geometry_, layout_, theta, l, start, problem) ||
        !internal::HangingAngleDerivatives(model_, geometry_, layout_, theta, l, *start,
                                           &by_theta, &by_l, problem)) {
      return false;
    }
    std::array<Jet, kConfigurationEntries> jets;
    for (int i = 0; i < kConfigurationEntries; ++i) jets[i] = Jet(q(i), i);
    const Jet theta_jets[2] = {jets[0], jets[1]}, l_jets[2] = {jets[2], jets[3]};
    std::vector<Jet> hanging(start->size(), Jet(0.0));
    for (std::size_t h = 0; h < hanging.size(); ++h) {
      const Eigen::Index row = static_cast<Eigen::Index>(h);
      hanging[h].a = (*start)[h];
      hanging[h].v << by_theta(row, 0), by_theta(row, 1), by_l(row, 0), by_l(row, 1);
    }
    const std::vector<Vector2<Jet>> joints =
        internal::JointsFromState<Jet>(geometry_, theta_jets, l_jets, hanging.data());
    std::vector<Jet> columns;
    for (const Vector2<Jet>& joint : joints) {
      columns.push_back(joint(0));
      columns.push_back(joint(1));
    }
    columns.insert(columns.end(), hanging.begin(), hanging.end());
    const std::size_t joint_columns = 2 * joints.size();
    for (std::size_t c = 0; c < columns.size(); ++c) {
      value[c] = columns[c].a;
      const Eigen::Vector4d g = columns[c].v;
      double variance = g.dot(covariance * g);
      if (radius1_std_ > 0.0 && c < joint_columns) {
        const double g_r = c % 2 == 0 ? std::cos(q(0)) : std::sin(q(0));
        variance += (g_r * g_r + 2.0 * g_r * g.dot(by_radius1)) * radius1_std_ * radius1_std_;
      }
      std[c] = std::sqrt(std::max(0.0, variance));
    }
    return true;
  }

  // theta and l of the paper's state, their covariance and their
  // sensitivity to arm 1's own radius (zero without its tolerance).
  void Configuration(const StateVector& x, const StateMatrix& covariance, Eigen::Vector4d* q,
                     Eigen::Matrix4d* block, Eigen::Vector4d* by_radius1) const {
    by_radius1->setZero();
    internal::CalibrationSensitivity s;
    const bool sensitive = radius1_std_ > 0.0 && consider_.Sensitivity(x, &s);
    for (int i = 0; i < kConfigurationEntries; ++i) {
      (*q)(i) = x(kConfigurationIndex[i]);
      if (sensitive) (*by_radius1)(i) = s(kConfigurationIndex[i], internal::kArmOwnRadius1);
      for (int j = 0; j < kConfigurationEntries; ++j) {
        (*block)(i, j) = covariance(kConfigurationIndex[i], kConfigurationIndex[j]);
      }
    }
  }

 private:
  const Model& model_;
  ChainGeometry geometry_;
  const StateLayout& layout_;
  double radius1_std_;
  internal::ConsiderCovariance consider_;  // the contacted pair's
};

// A chain row from the paper's row (its twelve columns, in the layout's
// order for two contacts) and the chain's own columns.
void ChainRowOf(const StateRow& row, const ChainColumns& columns, const double* value,
                const double* std, int layout_columns, const Eigen::Matrix4d& block,
                ChainStateRow* out) {
  out->t = row.t;
  out->value.assign(row.value.begin(), row.value.end());
  out->std.assign(row.std.begin(), row.std.end());
  // p3 is joint 3 of the paper's numbering: the chain's own joints replace it.
  out->value.resize(columns.first());
  out->std.resize(columns.first());
  out->value.insert(out->value.end(), value, value + columns.count());
  out->std.insert(out->std.end(), std, std + columns.count());
  out->value.resize(layout_columns);
  out->std.resize(layout_columns);
  out->flags = row.flags;
  const double cross = 0.5 * (block(0, 1) + block(1, 0));
  out->theta_covariance = {block(0, 0), cross, cross, block(1, 1)};
}

bool Prepare(const Model& model, Model* pair, StateLayout* layout, std::string* error) {
  if (!model.is_chain()) {
    *error = "EstimateChainLog takes an object of N links on M arms (a model with "
             "'contacts:'); the paper's object is estimated by EstimateLog";
    return false;
  }
  std::string problem;
  if (!model.IsValid(&problem)) {
    *error = "invalid model: " + problem;
    return false;
  }
  return ContactedPairModel(model, pair, error) &&
         StateLayout::Create(model.topology(), layout, error);
}

}  // namespace

bool EstimateChainLog(const Model& model, const TactileLog& log, EstimationMode mode,
                      const EstimatorOptions& options, ChainStateTrajectory* estimate,
                      LogEstimationReport* report, std::string* error,
                      const ProgressCallback& progress, const RowStateObserver& pair_observer) {
  if (mode == EstimationMode::kDirect) {
    *report = LogEstimationReport();
    return EstimateChainDirect(model, log, estimate, error);
  }
  Model pair;
  StateLayout layout;
  std::string why;
  if (model.is_chain() && model.IsValid(&why) && !ContactedPairModel(model, &pair, &why)) {
    // A layout the paper's window solver does not hold: the M-contact
    // smoothers (chain_batch_estimator.h, chain_window_smoother.h).
    if (log.contacts != model.chain.contact_count()) {
      *error = "the log has the readings of " + std::to_string(log.contacts) +
               " arms; the model's object rests on " +
               std::to_string(model.chain.contact_count());
      return false;
    }
    switch (mode) {
      case EstimationMode::kBatch:
        return internal::EstimateChainBatch(model, log, options, nullptr, estimate, report,
                                            error);
      case EstimationMode::kFixedLag:
        return internal::EstimateChainFixedLag(model, log, options, estimate, report, error);
      default:
        break;
    }
    ChainStateTrajectory out;
    if (!StateLayout::Create(model.topology(), &out.layout, error)) return false;
    out.has_std = out.has_flags = true;
    std::size_t next_row = 0;
    const SampleSource next = [&](TactileSample* sample, bool* end, std::string*) {
      *end = next_row == log.samples.size();
      if (!*end) *sample = log.samples[next_row++];
      return true;
    };
    const ChainRowSink sink = [&](const ChainStateRow& row, std::string*) {
      out.t.push_back(row.t);
      out.value.push_back(row.value);
      out.std.push_back(row.std);
      out.flags.push_back(row.flags);
      out.theta_covariance.push_back(row.theta_covariance);
      return true;
    };
    if (!internal::EstimateChainOnline(model, options, next, sink, report, error)) return false;
    *estimate = std::move(out);
    return true;
  }
  if (!Prepare(model, &pair, &layout, error)) return false;
  if (log.contacts != 2) {
    *error = "the log has the readings of " + std::to_string(log.contacts) +
             " arms; the model's object rests on 2";
    return false;
  }
  const ChainColumns columns(model, pair, layout);
  const std::size_t n = log.samples.size();
  // Each row's theta, l and their covariance, in a slot per row (the
  // observer may run on several threads); the joints and hanging links
  // after the solve, in row order, each statics solve started from the
  // row before's: the same result for any number of threads.
  std::vector<Eigen::Vector4d> q(n), by_radius1(n);
  std::vector<Eigen::Matrix4d> block(n);
  const RowStateObserver observer = [&](std::size_t k, double t, const StateVector& x,
                                        const StateMatrix& covariance) {
    columns.Configuration(x, covariance, &q[k], &block[k], &by_radius1[k]);
    if (pair_observer) pair_observer(k, t, x, covariance);
  };
  StateTrajectory paper;
  if (!EstimateLog(pair, log, mode, options, &paper, report, error, progress, observer)) {
    return false;
  }
  ChainStateTrajectory out;
  out.layout = layout;
  out.has_std = out.has_flags = true;
  ChainStateRow row;
  std::vector<double> values(static_cast<std::size_t>(columns.count()));
  std::vector<double> stds(values.size()), start;
  std::string problem;
  for (std::size_t k = 0; k < n; ++k) {
    if (!columns.Compute(q[k], block[k], by_radius1[k], &start, values.data(), stds.data(),
                         &problem)) {
      *error = "row " + std::to_string(k + 1) + " (t = " + std::to_string(paper.rows[k].t) +
               " s): " + problem;
      return false;
    }
    ChainRowOf(paper.rows[k], columns, values.data(), stds.data(), layout.columns(), block[k],
               &row);
    out.t.push_back(row.t);
    out.value.push_back(row.value);
    out.std.push_back(row.std);
    out.flags.push_back(row.flags);
    out.theta_covariance.push_back(row.theta_covariance);
  }
  *estimate = std::move(out);
  return true;
}

bool EstimateChainOnlineStream(const Model& model, const EstimatorOptions& options,
                               const SampleSource& next, const ChainRowSink& sink,
                               StateLayout* layout_out, LogEstimationReport* report,
                               std::string* error, const RowStateObserver& pair_observer) {
  Model pair;
  StateLayout layout;
  std::string why;
  if (model.is_chain() && model.IsValid(&why) && !ContactedPairModel(model, &pair, &why)) {
    // The M-contact window smoother (chain_window_smoother.h); its state is
    // not the paper's, so `pair_observer` is not called.
    if (!StateLayout::Create(model.topology(), &layout, error)) return false;
    if (layout_out != nullptr) *layout_out = layout;
    return internal::EstimateChainOnline(model, options, next, sink, report, error);
  }
  if (!Prepare(model, &pair, &layout, error)) return false;
  if (layout_out != nullptr) *layout_out = layout;
  const ChainColumns columns(model, pair, layout);
  std::vector<double> values(static_cast<std::size_t>(columns.count()));
  std::vector<double> stds(values.size()), start;
  std::string problem;
  bool computed = false;
  Eigen::Matrix4d block;
  const RowStateObserver observer = [&](std::size_t k, double t, const StateVector& x,
                                        const StateMatrix& covariance) {
    Eigen::Vector4d q, by_radius1;
    columns.Configuration(x, covariance, &q, &block, &by_radius1);
    computed = columns.Compute(q, block, by_radius1, &start, values.data(), stds.data(), &problem);
    // A row refused below gets nothing observed either.
    if (computed && pair_observer) pair_observer(k, t, x, covariance);
  };
  ChainStateRow chain_row;
  const RowSink row_sink = [&](const StateRow& row, std::string* sink_error) {
    if (!computed) {
      *sink_error = "t = " + std::to_string(row.t) + " s: " + problem;
      return false;
    }
    ChainRowOf(row, columns, values.data(), stds.data(), layout.columns(), block, &chain_row);
    computed = false;
    return sink(chain_row, sink_error);
  };
  return EstimateOnlineStream(pair, options, next, row_sink, report, error, observer);
}

class ChainWindowEstimator::Impl {
 public:
  // A layout whose contacted part is the paper's object.
  Impl(const Model& chain_model, const Model& pair, const StateLayout& chain_layout,
       const EstimatorOptions& options)
      : model(chain_model),
        layout(chain_layout),
        columns(std::make_unique<ChainColumns>(model, pair, layout)),
        estimator(pair, options) {}
  // Any other: the M-contact window smoother; `estimator` holds no sample.
  Impl(const Model& chain_model, const StateLayout& chain_layout, const EstimatorOptions& options,
       std::unique_ptr<internal::ChainWindowSmoother> m_contacts)
      : model(chain_model),
        layout(chain_layout),
        estimator(Model(), options),
        smoother(std::move(m_contacts)) {}

  Model model;
  StateLayout layout;
  std::unique_ptr<ChainColumns> columns;
  WindowEstimator estimator;
  std::unique_ptr<internal::ChainWindowSmoother> smoother;
  std::vector<double> start;  // the previous row's hanging angles
  std::vector<ChainStateRow> newest;
  double solve_time_us = 0.0;  // the smoother's last update
};

ChainWindowEstimator::ChainWindowEstimator() = default;
ChainWindowEstimator::~ChainWindowEstimator() = default;

bool ChainWindowEstimator::Create(const Model& model, const EstimatorOptions& options,
                                  std::unique_ptr<ChainWindowEstimator>* estimator,
                                  std::string* error) {
  std::string problem;
  if (!options.IsValid(&problem)) {
    *error = "invalid settings: " + problem;
    return false;
  }
  Model pair;
  StateLayout layout;
  std::unique_ptr<ChainWindowEstimator> out(new ChainWindowEstimator());
  if (model.is_chain() && model.IsValid(&problem) && !ContactedPairModel(model, &pair, &problem)) {
    if (!StateLayout::Create(model.topology(), &layout, error)) return false;
    const int window = options.window.size > 0 ? options.window.size
                                               : EstimatorOptions::Window::kOnlineSamples;
    std::unique_ptr<internal::ChainWindowSmoother> smoother;
    if (!internal::ChainWindowSmoother::Create(model, options, window,
                                               internal::ChainWindowSmoother::Output::kNewest,
                                               nullptr, nullptr, &smoother, error)) {
      return false;
    }
    out->impl_ = std::make_unique<Impl>(model, layout, options, std::move(smoother));
    *estimator = std::move(out);
    return true;
  }
  if (!Prepare(model, &pair, &layout, error)) return false;
  out->impl_ = std::make_unique<Impl>(model, pair, layout, options);
  *estimator = std::move(out);
  return true;
}

bool ChainWindowEstimator::Update(const TactileSample& sample, std::string* error) {
  if (impl_->smoother) {
    const auto begin = std::chrono::steady_clock::now();
    if (!impl_->smoother->Update(sample, error)) return false;
    impl_->solve_time_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - begin)
            .count();
    impl_->newest.clear();  // the new sample's row, at the next CalculateEstimate
    return true;
  }
  return impl_->estimator.Update(sample, error);
}

bool ChainWindowEstimator::CalculateEstimate(ChainStateRow* row, std::string* error) {
  if (impl_->smoother) {
    // The smoother's row of the newest sample, once per update.
    if (impl_->newest.empty() && !impl_->smoother->TakeRows(&impl_->newest, error)) return false;
    *row = impl_->newest.front();
    return true;
  }
  SampleEstimate newest;
  if (!impl_->estimator.CalculateEstimate(&newest)) {
    *error = "no estimate yet: no sample has been accepted";
    return false;
  }
  Eigen::Vector4d q, by_radius1;
  Eigen::Matrix4d block;
  impl_->columns->Configuration(newest.state, newest.covariance, &q, &block, &by_radius1);
  std::vector<double> values(static_cast<std::size_t>(impl_->columns->count()));
  std::vector<double> stds(values.size());
  std::vector<double> start = impl_->start;
  std::string problem;
  if (!impl_->columns->Compute(q, block, by_radius1, &start, values.data(), stds.data(),
                               &problem)) {
    *error = "t = " + std::to_string(newest.t) + " s: " + problem;
    return false;
  }
  impl_->start = std::move(start);
  ChainRowOf(newest.row, *impl_->columns, values.data(), stds.data(), impl_->layout.columns(),
             block, row);
  return true;
}

const StateLayout& ChainWindowEstimator::layout() const { return impl_->layout; }

bool ChainWindowEstimator::has_contacted_part() const { return !impl_->smoother; }

std::size_t ChainWindowEstimator::window_samples() const {
  return impl_->smoother ? impl_->smoother->window_samples() : impl_->estimator.window_samples();
}

bool ChainWindowEstimator::initialized() const {
  return impl_->smoother ? impl_->smoother->window_samples() > 0 : impl_->estimator.initialized();
}

const WindowEstimator& ChainWindowEstimator::contacted_part() const { return impl_->estimator; }

bool ChainWindowEstimator::summary(ChainWindowSummary* summary, std::string* error) const {
  if (!impl_->smoother) {
    *error = "the contacted part's summary is contacted_part().summary()";
    return false;
  }
  const internal::ChainWindowSmoother& smoother = *impl_->smoother;
  if (smoother.window_samples() == 0) {
    *error = "no update yet: no sample has been accepted";
    return false;
  }
  ChainWindowSummary out;
  out.iterations = smoother.last_iterations();
  out.termination = smoother.last_without_descent()       ? SolveTermination::kNoDescent
                    : smoother.last_hit_iteration_limit() ? SolveTermination::kIterationLimit
                                                          : SolveTermination::kConverged;
  out.solve_time_us = impl_->solve_time_us;
  out.window_samples = static_cast<int>(smoother.window_samples());
  const internal::ChainMotionPrior& prior = smoother.motion_prior();
  out.motion_model = prior.model;
  out.motion_psd = prior.psd;
  out.reading_std = prior.reading_std;
  out.motion_psd_at_limit = prior.psd_at_limit;
  out.motion_psd_at_limit.resize(out.motion_model.size(), false);
  *summary = std::move(out);
  return true;
}

std::string ChainWindowSummary::BriefReport() const {
  char text[160];
  std::snprintf(text, sizeof(text), "window %d samples, %d iterations, %s, %.1f us",
                window_samples, iterations, SolveTerminationName(termination), solve_time_us);
  std::string report = text;
  const std::size_t skins = std::min({motion_model.size(), motion_psd.size(), reading_std.size(),
                                      motion_psd_at_limit.size()});
  for (std::size_t j = 0; j < skins; ++j) {
    report += (j == 0 ? ", " : "; ") +
              internal::DescribeSkinPrior(j, motion_model[j], motion_psd[j], reading_std[j]) +
              (motion_psd_at_limit[j] ? " (q at the edge of its search grid)" : "");
  }
  return report;
}

}  // namespace cradle
