#include "cradle/log_estimator.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <algorithm>
#include <array>
#include <limits>
#include <utility>
#include <vector>

#include "cradle/direct_estimator.h"
#include "cradle/window_estimator.h"
#include "estimators/batch_estimator.h"
#include "estimators/motion_prior_tuner.h"
#include "estimators/offline_prior.h"
#include "model/time_unit.h"
#include "solver/chain_inputs.h"
#include "solver/chain_problem.h"
#include "util/csv.h"
#include "util/huge_pages.h"
#include "util/parallel_for.h"

namespace cradle {
namespace {

// Reports progress at most every 1 % of the rows.
class Progress {
 public:
  Progress(const ProgressCallback& callback, std::size_t total)
      : callback_(callback), total_(total), step_(std::max<std::size_t>(total / 100, 1)) {}
  void Done(std::size_t done) {
    if (callback_ && (done % step_ == 0 || done == total_)) callback_(done, total_);
  }

 private:
  const ProgressCallback& callback_;
  std::size_t total_;
  std::size_t step_;
};

void Count(const SolveSummary& summary, LogEstimationReport* report) {
  ++report->solves;
  report->iterations += summary.iterations;
  report->max_iterations = std::max(report->max_iterations, summary.iterations);
  if (summary.termination == SolveTermination::kIterationLimit) ++report->iteration_limit;
  if (summary.termination == SolveTermination::kNoDescent) ++report->no_descent;
  report->bounds_active = std::max(report->bounds_active, summary.bounds_active);
  report->incremental += summary.incremental ? 1 : 0;
  report->relinearized += summary.relinearized;
  report->depth_limited += summary.depth_limited ? 1 : 0;
  report->solve_seconds += 1e-6 * summary.solve_time_us;
  report->motion_prior = summary.motion_prior;
  report->motion_psd_at_limit = summary.motion_psd_at_limit;
}

std::string AtRow(const TactileLog& log, std::size_t k) {
  return "data row " + std::to_string(k + 1) + " (t = " +
         internal::FormatNumber(log.samples[k].t) + " s): ";
}

// Fixed-lag: each row is its sample's estimate when it leaves the window.
// `prior`: the motion prior chosen from the whole log; `fixed_psd_flags`:
// flags for every row that come with it. (Online runs EstimateOnlineStream.)
bool EstimateFixedLag(const Model& model, const TactileLog& log, const EstimatorOptions& given_options,
                      const MotionPrior& prior, const internal::ModelMixture& mixture,
                      std::uint32_t fixed_psd_flags,
                      StateTrajectory* estimate, LogEstimationReport* report, std::string* error,
                      Progress* progress, const RowStateObserver& observer) {
  // A derived window covers the chosen prior's memory at the log's mean
  // sample interval.
  EstimatorOptions options = given_options;
  const std::size_t n = log.samples.size();
  report->window_derived = options.window.size == 0;
  if (report->window_derived) {
    options.window.size = WindowForPrior(prior, internal::MeanSampleInterval(log));
  }
  report->window_samples = options.window.size;
  WindowEstimator estimator(model, options);
  estimator.FixMotionPrior(prior);
  estimator.set_report_leaving(true);
  internal::ReserveOnHugePages(log.samples.size(), &estimate->rows);
  if (mixture.active()) {
    // Each estimate's row by its time (rows with the same time: the first).
    std::vector<double> times;
    times.reserve(n);
    for (const TactileSample& s : log.samples) times.push_back(s.t);
    estimator.SetEstimateAdjustment(
        [&mixture, times](double t, StateVector* state, StateMatrix* covariance) {
          const auto row = std::lower_bound(times.begin(), times.end(), t) - times.begin();
          mixture.Apply(static_cast<std::size_t>(row), state, covariance);
        });
  }
  const auto add = [&](const SampleEstimate& sample) {
    if (observer) observer(estimate->rows.size(), sample.t, sample.state, sample.covariance);
    estimate->rows.push_back(sample.row);
    estimate->rows.back().flags |= fixed_psd_flags;
  };
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    if (!estimator.Update(log.samples[k], error)) {
      *error = AtRow(log, k) + *error;
      return false;
    }
    Count(estimator.summary(), report);
    for (const SampleEstimate& leaving : estimator.TakeLeavingEstimates()) add(leaving);
    progress->Done(k + 1);
  }
  // The samples still in the window leave it at the end of the log.
  for (std::size_t i = 0; i < estimator.window_samples(); ++i) {
    SampleEstimate smoothed;
    estimator.CalculateEstimate(i, &smoothed);
    add(smoothed);
  }
  return true;
}

}  // namespace

namespace {

std::string SilentSensorError(const std::array<int, 2>& readings, std::size_t rows) {
  for (int j = 0; j < 2; ++j) {
    if (readings[j] == 0) {
      return std::string("sensor theta") + (j == 0 ? "1" : "2") + " gives no reading in any of the " +
             std::to_string(rows) +
             " rows: eq. 11 needs both contact angles, so the configuration cannot be estimated";
    }
  }
  return "";
}

std::string TimeUnitError(const std::vector<TactileSample>& samples) {
  std::vector<double> steps_s;
  for (std::size_t k = 1; k < samples.size() && steps_s.size() < internal::kTimeUnitSteps;
       ++k) {
    steps_s.push_back(samples[k].t - samples[k - 1].t);
  }
  return internal::TimeUnitError(std::move(steps_s));
}

}  // namespace

bool EstimateOnlineStream(const Model& model, const EstimatorOptions& options,
                          const SampleSource& next, const RowSink& row,
                          LogEstimationReport* report, std::string* error,
                          const RowStateObserver& observer) {
  *report = LogEstimationReport();
  std::string problem;
  if (!model.IsEstimable(error)) return false;
  if (!model.IsValid(&problem) || !options.IsValid(&problem)) {
    *error = "invalid settings: " + problem;
    return false;
  }
  // The estimator chooses the prior causally (or keeps options.prior.motion_psd).
  WindowEstimator estimator(model, options);
  report->window_default = options.window.size == 0;
  report->window_samples =
      report->window_default ? EstimatorOptions::Window::kOnlineSamples : options.window.size;
  std::size_t rows = 0;
  // The estimator judges the time unit at the row that completes the steps
  // it looks at; a stream that ends before is judged on the steps it has.
  std::vector<double> first_steps_s;
  double previous_t = 0;
  while (true) {
    TactileSample sample;
    bool end = false;
    if (!next(&sample, &end, error)) return false;
    if (end) break;
    report->readings[0] += sample.has_theta1();
    report->readings[1] += sample.has_theta2();
    if (rows > 0 && first_steps_s.size() < internal::kTimeUnitSteps) {
      first_steps_s.push_back(sample.t - previous_t);
    }
    previous_t = sample.t;
    if (!estimator.Update(sample, error)) {
      *error = "data row " + std::to_string(rows + 1) + " (t = " +
               internal::FormatNumber(sample.t) + " s): " + *error;
      return false;
    }
    ++rows;
    Count(estimator.summary(), report);
    SampleEstimate newest;
    estimator.CalculateEstimate(&newest);
    if (observer) observer(rows - 1, newest.t, newest.state, newest.covariance);
    if (!row(newest.row, error)) return false;
  }
  if (rows == 0) {
    *error = "the log has no rows";
    return false;
  }
  if (first_steps_s.size() < internal::kTimeUnitSteps) {
    *error = internal::TimeUnitError(first_steps_s);
    if (!error->empty()) return false;
  }
  const std::string silent = SilentSensorError(report->readings, rows);
  if (!silent.empty()) {
    *error = silent;
    return false;
  }
  report->theta_std_warnings = ThetaStdWarnings(model, options, report->motion_prior);
  return true;
}

const char* EstimationModeName(EstimationMode mode) {
  switch (mode) {
    case EstimationMode::kDirect:
      return "direct";
    case EstimationMode::kOnline:
      return "online";
    case EstimationMode::kFixedLag:
      return "fixed-lag";
    case EstimationMode::kBatch:
      return "batch";
  }
  return "?";
}

bool ParseEstimationMode(const std::string& name, EstimationMode* mode) {
  for (EstimationMode m : {EstimationMode::kDirect, EstimationMode::kOnline,
                           EstimationMode::kFixedLag, EstimationMode::kBatch}) {
    if (name == EstimationModeName(m)) {
      *mode = m;
      return true;
    }
  }
  return false;
}

std::string LogEstimationReport::BriefReport() const {
  char text[256];
  std::snprintf(text, sizeof(text),
                "%d solves, %.2f iterations per solve (at most %d), %d stopped at the iteration "
                "limit, %d without descent, %.3f s solving",
                solves, solves > 0 ? static_cast<double>(iterations) / solves : 0.0,
                max_iterations, iteration_limit, no_descent, solve_seconds);
  std::string report = text;
  report += "; " + DescribeMotionPrior(motion_prior);
  if (!further_skins_prior.empty()) report += "; " + further_skins_prior;
  if (incremental > 0) {
    char inc[160];
    std::snprintf(inc, sizeof(inc),
                  ", %d incremental (%.2f samples relinearized per update, %d at "
                  "max_relinearized_depth)",
                  incremental, static_cast<double>(relinearized) / incremental, depth_limited);
    report += inc;
  }
  if (batch_segments > 1) {
    char segments[192];
    std::snprintf(segments, sizeof(segments),
                  ", %d segments of %zu samples overlapping by %zu (joins agree to %.2g sigma)",
                  batch_segments, batch_segment_samples, batch_overlap, batch_join_sigmas);
    report += segments;
  }
  if (bounds_active > 0) {
    report += ", up to " + std::to_string(bounds_active) + " lengths held at a link end";
  }
  if (window_samples > 0) {
    report += ", window " + std::to_string(window_samples) + " samples" +
              (window_derived ? ", derived from the prior"
                              : window_default ? ", the online default" : "");
  }
  for (int j = 0; j < 2; ++j) {
    if (motion_psd_at_limit[j]) {
      report += std::string("; q of theta") + (j == 0 ? "1" : "2") +
                " is at the edge of its search grid (rows flagged 128)";
    }
  }
  return report;
}

bool WeighMotionModels(const MotionPriorTuner& tuner, int sensor, const std::vector<double>& times,
                       const std::vector<double>& readings, MotionModelWeights* weights) {
  const MotionModel models[2] = {MotionModel::kConstantVelocity,
                                 MotionModel::kConstantAcceleration};
  for (int m = 0; m < 2; ++m) {
    if (!tuner.BestFor(sensor, models[m], &weights->psd[m], &weights->reading_std[m],
                       &weights->at_edge[m])) {
      return false;
    }
  }
  // Constant velocity's rows, then constant acceleration's minus them in
  // their place: one row's worth of storage for the two smoothers.
  std::array<std::vector<double>, 2>& leave_one_out_log_density =
      weights->leave_one_out_log_density;
  for (int m = 0; m < 2; ++m) {
    if (!SmoothAngleInto(times, readings, models[m], weights->psd[m], weights->reading_std[m],
                         m == 1, &weights->difference, &leave_one_out_log_density[m])) {
      return false;
    }
  }
  weights->acceleration_weight = internal::StackingWeight(
      std::move(leave_one_out_log_density[0]), std::move(leave_one_out_log_density[1]));
  // The fair likelihood where the readings outlast its conditioning span;
  // else the whole log's (which favours constant velocity).
  double log_ratio = tuner.ConditionalLogLikelihood(sensor, models[1]) -
                     tuner.ConditionalLogLikelihood(sensor, models[0]);
  if (!std::isfinite(log_ratio)) {
    log_ratio = tuner.BestLogLikelihood(sensor, models[1]) -
                tuner.BestLogLikelihood(sensor, models[0]);
  }
  if (std::isnan(log_ratio)) return false;
  weights->acceleration_probability = 1.0 / (1.0 + std::exp(-log_ratio));
  return true;
}

MotionPrior ChooseMotionPrior(const Model& model, const TactileLog& log,
                              const EstimatorOptions& options, std::array<bool, 2>* at_limit,
                              internal::ModelMixture* mixture) {
  const MotionPrior start = internal::StartingMotionPrior(model, options);
  if (at_limit != nullptr) *at_limit = {false, false};
  if (mixture != nullptr) *mixture = internal::ModelMixture();
  if (options.prior.motion_psd > 0.0 && !options.prior.estimate_theta_std) return start;
  MotionPriorTuner tuner({model.skin_theta_std(0), model.skin_theta_std(1)},
                         internal::TunedModels(options),
                         options.prior.estimate_theta_std, model.taxel_pitch / std::sqrt(12.0));
  tuner.set_rate_variance_averaging(true);
  const bool leave_one_out =
      options.prior.motion_model == MotionModelChoice::kLeaveOneOut && options.prior.motion_psd <= 0.0;
  const bool weigh_models =
      options.prior.motion_model == MotionModelChoice::kAuto && options.prior.motion_psd <= 0.0;
  if (weigh_models) tuner.set_conditioning_span(kModelConditioningSpan);
  // With leave-one-out the model is chosen by the smoothed readings'
  // leave-one-out error, each model with its most likely q and std.
  struct LeaveOneOutChoice {
    bool found = false;
    MotionModel model = MotionModel::kConstantVelocity;
    double psd = 0.0, reading_std = 0.0;
    bool at_edge = false;
  };
  std::array<LeaveOneOutChoice, 2> by_leave_one_out;
  std::array<MotionModelWeights, 2> weights;
  std::array<bool, 2> weighed = {false, false};
  std::vector<double> times;
  // Each sensor's readings by row and its smoothers' densities: allocated
  // here, on the calling thread, so that once freed their memory serves the
  // solve's per-row inputs that follow on it (a sensor's thread would keep
  // freed memory to itself: at 10^6 rows, 30 MB more resident after the
  // choice).
  std::array<std::vector<double>, 2> values;
  if (weigh_models) {
    times.reserve(log.samples.size());
    for (const TactileSample& s : log.samples) times.push_back(s.t);
    for (int j = 0; j < 2; ++j) {
      values[j].reserve(log.samples.size());
      for (std::vector<double>& density : weights[j].leave_one_out_log_density) {
        density.reserve(log.samples.size());
      }
    }
  }
  // A sensor's filters, its smoothers and its leave-one-out scores read only
  // its own readings (and BestFor only its own filters): one thread per
  // sensor.
  const auto run_sensor = [&](int j) {
    for (const TactileSample& s : log.samples) {
      const double reading = j == 0 ? s.theta1 : s.theta2;
      if (!std::isnan(reading)) tuner.Add(j, s.t, reading);
    }
    if (tuner.readings(j) < kOfflinePsdMinReadings) return;
    if (weigh_models) {
      for (const TactileSample& s : log.samples) {
        values[j].push_back(j == 0 ? s.theta1 : s.theta2);
      }
      weighed[j] = WeighMotionModels(tuner, j, times, values[j], &weights[j]);
      return;
    }
    if (!leave_one_out) return;
    std::vector<std::pair<double, double>> readings;
    readings.reserve(static_cast<std::size_t>(tuner.readings(j)));
    for (const TactileSample& s : log.samples) {
      const double r = j == 0 ? s.theta1 : s.theta2;
      if (!std::isnan(r)) readings.emplace_back(s.t, r);
    }
    double best_error = std::numeric_limits<double>::infinity();
    for (const MotionModel m : {MotionModel::kConstantVelocity, MotionModel::kConstantAcceleration}) {
      double psd = 0.0, reading_std = 0.0;
      bool edge = false;
      if (!tuner.BestFor(j, m, &psd, &reading_std, &edge)) continue;
      const double error =
          LeaveOneOutError(readings, m, psd, reading_std, model.skin_theta_std(j));
      if (error < best_error) {
        best_error = error;
        by_leave_one_out[j] = {true, m, psd, reading_std, edge};
      }
    }
  };
  internal::ParallelFor(2, internal::ThreadCount(options.batch.threads, 2),
                        [&](std::size_t j) { run_sensor(static_cast<int>(j)); });
  MotionPrior best =
      tuner.Choose(start, options.prior.motion_psd > 0.0, kOfflinePsdMinReadings, at_limit);
  for (int j = 0; j < 2; ++j) {
    const LeaveOneOutChoice& c = by_leave_one_out[j];
    if (!c.found) continue;
    best.model[j] = c.model;
    best.psd(j) = c.psd;
    best.reading_std(j) = c.reading_std;
    if (at_limit != nullptr) (*at_limit)[j] = c.at_edge;
  }
  for (int j = 0; j < 2; ++j) {
    if (!weighed[j]) continue;
    MotionModelWeights& w = weights[j];
    // The solve's model: the one of higher stacking weight.
    const int chosen = w.acceleration_weight > 0.5 ? 1 : 0;
    best.model[j] = chosen == 1 ? MotionModel::kConstantAcceleration : MotionModel::kConstantVelocity;
    best.psd(j) = w.psd[chosen];
    best.reading_std(j) = w.reading_std[chosen];
    if (at_limit != nullptr) (*at_limit)[j] = w.at_edge[chosen];
    if (mixture == nullptr) continue;
    const auto of_other = [&](double acceleration_share) {
      return chosen == 1 ? 1.0 - acceleration_share : acceleration_share;
    };
    // The differences are constant acceleration's minus constant velocity's.
    mixture->SetAngle(j, of_other(w.acceleration_weight), of_other(w.acceleration_probability),
                      chosen == 1, std::move(w.difference));
  }
  return best;
}

std::vector<std::string> ThetaStdWarnings(const Model& model, const EstimatorOptions& options,
                                          const MotionPrior& prior, int first_skin) {
  std::vector<std::string> warnings;
  if (!options.prior.estimate_theta_std) return warnings;
  const double factor = options.prior.theta_std_warning_factor;
  for (int j = 0; j < 2; ++j) {
    const double stated = model.skin_theta_std(j);
    const double ratio = prior.reading_std(j) / stated;
    if (ratio > factor || ratio < 1.0 / factor) {
      char text[320];
      std::snprintf(text, sizeof(text),
                    "the readings of theta%d scatter with std %.3g rad, %.2f times the model's "
                    "%s %.3g rad (beyond the warning factor %.3g); the estimate uses %.3g rad",
                    first_skin + j + 1, prior.reading_std(j), ratio,
                    model.arm_theta_std(j) > 0.0 ? "std of that skin" : "sensor.theta_std",
                    stated, factor, prior.reading_std(j));
      warnings.push_back(text);
    }
  }
  return warnings;
}

bool EstimateLog(const Model& model, const TactileLog& log, EstimationMode mode,
                 const EstimatorOptions& options, StateTrajectory* estimate,
                 LogEstimationReport* report, std::string* error,
                 const ProgressCallback& progress, const RowStateObserver& observer) {
  *report = LogEstimationReport();
  std::string problem;
  if (!model.IsEstimable(error)) return false;
  if (!model.IsValid(&problem) || !options.IsValid(&problem)) {
    *error = "invalid settings: " + problem;
    return false;
  }
  if (log.samples.empty()) {
    *error = "the log has no rows";
    return false;
  }
  if (const std::string unit = TimeUnitError(log.samples); !unit.empty()) {
    *error = unit;
    return false;
  }
  std::array<int, 2> readings{};
  for (const TactileSample& s : log.samples) {
    readings[0] += s.has_theta1();
    readings[1] += s.has_theta2();
  }
  report->readings = readings;
  const std::string silent = SilentSensorError(readings, log.samples.size());
  if (!silent.empty()) {
    *error = silent;
    return false;
  }
  if (mode == EstimationMode::kDirect) {
    return EstimateDirect(model, log, options.batch.threads, estimate, error, observer);
  }
  if (mode == EstimationMode::kOnline) {
    // The streaming path, fed from memory: one code path for both.
    StateTrajectory out;
    out.has_std = true;
    out.has_flags = true;
    out.rows.reserve(log.samples.size());
    Progress tracker(progress, log.samples.size());
    std::size_t next_row = 0;
    const SampleSource source = [&](TactileSample* sample, bool* end, std::string*) {
      *end = next_row == log.samples.size();
      if (!*end) *sample = log.samples[next_row++];
      return true;
    };
    const RowSink sink = [&](const StateRow& row, std::string*) {
      out.rows.push_back(row);
      tracker.Done(out.rows.size());
      return true;
    };
    if (!EstimateOnlineStream(model, options, source, sink, report, error, observer)) return false;
    *estimate = std::move(out);
    return true;
  }
  StateTrajectory out;
  out.has_std = true;
  out.has_flags = true;
  Progress tracker(progress, log.samples.size());
  // Offline, the prior is chosen from the whole log; online, as the
  // readings come.
  std::array<bool, 2> psd_at_limit{};
  internal::ModelMixture mixture;
  const MotionPrior prior = ChooseMotionPrior(model, log, options, &psd_at_limit, &mixture);
  const std::uint32_t psd_flags =
      psd_at_limit[0] || psd_at_limit[1] ? StateFlag::kMotionPsdAtLimit : 0u;
  const bool ok =
      mode == EstimationMode::kBatch
          ? internal::EstimateBatch(model, log, options, prior, &mixture, psd_flags, &out, report,
                                    error,
                                    progress, observer)
          : EstimateFixedLag(model, log, options, prior, mixture, psd_flags, &out, report, error,
                             &tracker, observer);
  if (!ok) return false;
  report->motion_prior = prior;
  report->motion_psd_at_limit = psd_at_limit;
  report->theta_std_warnings = ThetaStdWarnings(model, options, prior);
  *estimate = std::move(out);
  return true;
}

}  // namespace cradle
