#include "cradle/window_estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "estimators/motion_prior_tuner.h"
#include "model/time_unit.h"
#include "solver/chain.h"
#include "solver/chain_inputs.h"
#include "solver/consider_covariance.h"
#include "solver/estimate_row.h"
#include "util/csv.h"

namespace cradle {

std::string SolveSummary::BriefReport() const {
  char text[256];
  std::snprintf(text, sizeof(text),
                "window %d samples, %d iterations, cost %.6g -> %.6g, %s, %.1f us",
                window_samples, iterations, initial_cost, final_cost,
                SolveTerminationName(termination), solve_time_us);
  std::string report = text;
  report += ", " + DescribeMotionPrior(motion_prior);
  if (incremental) {
    report += ", incremental (" + std::to_string(relinearized) + " relinearized" +
              (depth_limited ? ", older ones kept at max_relinearized_depth" : "") + ")";
  }
  if (bounds_active > 0) report += ", " + std::to_string(bounds_active) + " lengths held at a link end";
  for (int j = 0; j < 2; ++j) {
    const std::string sensor = j == 0 ? "theta1" : "theta2";
    if (readings[j] == 0) report += "; " + sensor + " has given no reading yet";
    if (motion_psd_at_limit[j]) report += "; q of " + sensor + " is at the edge of its search grid";
    if (restarted[j]) {
      report += "; " + sensor +
                (readings[j] == 1 ? " started from its first reading"
                                  : " restarted from its reading after a gap");
    }
  }
  return report;
}

int WindowForPrior(const MotionPrior& prior, double dt) {
  using Window = EstimatorOptions::Window;
  const double samples =
      Window::kMemoryTimeConstants * internal::PriorTimeConstantSamples(prior, dt);
  if (!(samples < Window::kMaxDerivedSamples)) return Window::kMaxDerivedSamples;
  return std::max(Window::kOnlineSamples, static_cast<int>(std::ceil(samples)));
}

namespace {

// Online, a derived window is kOnlineSamples: the prior is not known yet.
EstimatorOptions WithOnlineWindow(EstimatorOptions options) {
  if (options.window.size == 0) options.window.size = EstimatorOptions::Window::kOnlineSamples;
  return options;
}

}  // namespace

class WindowEstimator::Impl {
 public:
  Impl(const Model& model, const EstimatorOptions& given_options)
      : model_(model),
        options_(WithOnlineWindow(given_options)),
        chain_(model, options_),
        own_(model, options_.stuck_seconds),
        tuner_({model.skin_theta_std(0), model.skin_theta_std(1)}, internal::TunedModels(options_),
               options_.prior.estimate_theta_std, model.taxel_pitch / std::sqrt(12.0)) {
    chain_.set_incremental(options_.window.incremental);
    // Causal: q from the readings so far, at the upper end of its
    // likelihood interval (a rate std never far below its error while the
    // readings are few).
    tuner_.set_psd_upper_margin(MotionPriorTuner::kCausalPsdMarginNats);
    valid_ = model.IsEstimable(&invalid_reason_) && model.IsValid(&invalid_reason_) &&
             options_.IsValid(&invalid_reason_);
  }

  // Transactional (update_transaction.h): every change is tentative until
  // the solve and the marginalization have both succeeded; on any failure
  // the update is rolled back, so a rejected sample leaves the estimator
  // exactly as it was.
  bool Update(const TactileSample& sample, std::string* error) {
    const auto start = std::chrono::steady_clock::now();
    if (!valid_) {
      *error = "invalid settings: " + invalid_reason_;
      return false;
    }
    if (!CheckSample(sample, error)) return false;
    // The time unit, judged by the first steps (internal::TimeUnitError): a
    // log in milliseconds is refused at the sample that completes them, or
    // at a failed solve before, rather than estimated as a very slow one.
    const bool judging_unit = started_ && first_steps_s_.size() < internal::kTimeUnitSteps;
    std::vector<double> steps_s;
    if (judging_unit) {
      steps_s = first_steps_s_;
      steps_s.push_back(sample.t - last_t_);
      if (steps_s.size() == internal::kTimeUnitSteps) {
        *error = internal::TimeUnitError(steps_s);
        if (!error->empty()) return false;
      }
    }
    const auto unit_or = [&](bool ok) {
      if (ok || !judging_unit) return ok;
      if (std::string unit = internal::TimeUnitError(steps_s); !unit.empty()) {
        *error = std::move(unit);
      }
      return false;
    };
    chain_.BeginUpdate(own_);
    RetunePrior();
    RestartReturningAngles(sample);
    AppendSample(sample);
    internal::ChainSolveResult result;
    if (!SolveWindow(&result, error)) return unit_or(RollBack());
    // d's origin is the log's first sample, re-estimated while it is in the
    // window: the row it is reported with gets no term for d.
    internal::ConsiderCovariance& consider = own_.consider;
    if (consider.enabled()) {
      if (chain_.sample(0).first_of_log) consider.SetOrigin(chain_.Estimate(0));
      consider.SetSmoothing(chain_.motion_prior(), own_.inputs.MeanReadingIntervals());
    }
    if (!MarginalizeLeaving(error)) return unit_or(RollBack());
    chain_.CommitUpdate();
    Accept(sample);
    if (judging_unit) first_steps_s_ = std::move(steps_s);
    Summarize(result, std::chrono::steady_clock::now() - start);
    return true;
  }

  bool Estimate(std::size_t i, SampleEstimate* estimate) const {
    if (i >= chain_.size() || !chain_.factorized()) return false;
    const internal::ChainSample& s = chain_.sample(i);
    estimate->t = s.t;
    estimate->state = chain_.Estimate(i);
    estimate->covariance =
        i + 1 == chain_.size() ? chain_.NewestCovariance() : chain_.Covariance(i);
    if (adjustment_) adjustment_(s.t, &estimate->state, &estimate->covariance);
    estimate->row = internal::MakeStateRow(s.t, estimate->state, estimate->covariance,
                                           model_.arm_radius);
    // The newest sample's estimate is the filter's; older ones are smoothed
    // (fully so by the time they leave a derived window).
    const bool newest = i + 1 == chain_.size();
    own_.consider.Add(estimate->state, newest, &estimate->covariance, &estimate->row);
    estimate->row.flags = internal::SampleFlags(s, estimate->state, model_);
    if (own_.psd_at_edge[0] || own_.psd_at_edge[1]) {
      estimate->row.flags |= StateFlag::kMotionPsdAtLimit;
    }
    return true;
  }

  const internal::Chain& chain() const { return chain_; }
  const Model& model() const { return model_; }
  const EstimatorOptions& options() const { return options_; }
  bool report_leaving() const { return report_leaving_; }
  void set_adjustment(WindowEstimator::EstimateAdjustment adjustment) {
    adjustment_ = std::move(adjustment);
  }

  void FixMotionPrior(const MotionPrior& prior) {
    prior_fixed_ = true;
    SetMotionPrior(prior);
  }
  bool started() const { return started_; }
  void set_report_leaving(bool on) { report_leaving_ = on; }
  std::vector<SampleEstimate> TakeLeaving() { return std::move(leaving_); }
  const SolveSummary& summary() const { return summary_; }

 private:
  bool CheckSample(const TactileSample& sample, std::string* error) const {
    const auto number = [](double v) { return internal::FormatNumber(v); };
    if (!std::isfinite(sample.t)) {
      *error = "time " + number(sample.t) + " is not finite";
    } else if (started_ && !(sample.t > last_t_)) {
      *error = "time " + number(sample.t) + (sample.t == last_t_ ? " repeats" : " is before") +
               " the previous sample's " + number(last_t_) + "; times must increase";
    } else if (std::isinf(sample.theta1) || std::isinf(sample.theta2) ||
               std::abs(sample.theta1) > kMaxAbsTheta || std::abs(sample.theta2) > kMaxAbsTheta) {
      *error = "at t = " + number(sample.t) +
               ": contact angles must be finite radians within +-4 pi";
    } else if (std::isnan(sample.arm_offset(0)) != std::isnan(sample.arm_offset(1)) ||
               (sample.has_arm_offset() &&
                (!sample.arm_offset.allFinite() || sample.arm_offset.norm() > 20.0))) {
      *error = "at t = " + number(sample.t) +
               ": the arm offset must be two finite lengths within 20 m";
    } else {
      return true;
    }
    return false;
  }

  // Puts back what the update changed; returns false (the update's result).
  bool RollBack() {
    chain_.RollbackUpdate(&own_);
    return false;
  }

  // Whether the motion prior is chosen from the readings (not fixed).
  bool tuned() const {
    return !prior_fixed_ && (options_.prior.motion_psd <= 0.0 || options_.prior.estimate_theta_std);
  }
  // The prior is chosen from the readings before this sample (which the
  // tuner takes once the sample is accepted: nothing to undo), revisited
  // every kPriorCheckInterval accepted samples, and set at the update after
  // the one that chose it (own_.pending_prior), so that no update both
  // chooses and re-eliminates.
  void RetunePrior() {
    if (!tuned()) return;
    if (own_.pending_prior) {
      SetMotionPrior(*own_.pending_prior);
      own_.pending_prior.reset();
      return;
    }
    if (accepted_ % kPriorCheckInterval != 0) return;
    const MotionPrior best = tuner_.Choose(starting_prior_, options_.prior.motion_psd > 0.0,
                                           kOnlinePsdMinReadings, &own_.psd_at_edge);
    if (NoticeablyDifferent(best, chain_.motion_prior())) own_.pending_prior = best;
  }

  // max_relinearized_depth, derived (0: the whole window): online
  // kOnlineRelinearizedDepth, where the leaving estimates are taken the
  // whole window (they are the oldest samples).
  int RelinearizedDepth() const {
    const int depth = options_.window.max_relinearized_depth;
    if (depth > 0) return depth;
    return report_leaving_ ? 0 : EstimatorOptions::Window::kOnlineRelinearizedDepth;
  }

  // A new prior reaches the samples appended from then on, and a new PSD
  // the pairs of the newest RelinearizedDepth() (ChainProblem::
  // set_new_prior_for_new_samples): a retune costs what a relinearization
  // of those does.
  void SetMotionPrior(const MotionPrior& prior) {
    chain_.set_new_prior_for_new_samples(true, static_cast<std::size_t>(RelinearizedDepth()));
    chain_.SetMotionPrior(prior);
  }

  // A sensor that reads again after a gap: a silence longer than the window
  // and than kGapIntervals of its mean reading interval, over which the
  // motion prior alone lets its angle wander more than huber_width reading
  // stds (a reading of the truth would be taken for an outlier). Every
  // estimate of that angle held is then an extrapolation, linearized at
  // angles the reading contradicts (or held at a link end it drove the
  // length to, with no variance), and the rate the window would fit to the
  // jump is not the motion's. The angle restarts from the reading
  // (Chain::RestartAngle), as at a track's start.
  void RestartReturningAngles(const TactileSample& sample) {
    if (chain_.size() == 0 || !chain_.has_prior()) return;
    const std::array<double, 2> reading{sample.theta1, sample.theta2};
    restarted_ = {false, false};
    const MotionPrior& prior = chain_.motion_prior();
    const internal::InputBuilder& inputs = own_.inputs;  // the samples before this one
    for (int j = 0; j < 2; ++j) {
      const double last_t = inputs.LastReadingTime(j);
      if (std::isnan(reading[j]) || !(last_t < chain_.sample(0).t)) continue;
      // A sensor with fewer than two readings has no interval of its own
      // (its first reading once the window has left the log's start, or
      // its second after a silence: the wander alone decides).
      const double silence = sample.t - last_t;
      if (inputs.readings()[j] >= 2 &&
          !(silence > kGapIntervals * inputs.MeanReadingIntervals()(j))) {
        continue;
      }
      // The angle's variance after `silence` from a known state: q s^3 / 3
      // (white-noise acceleration), q s^5 / 20 (white-noise jerk).
      const double wander_variance =
          prior.model[j] == MotionModel::kConstantAcceleration
              ? prior.psd(j) * std::pow(silence, 5) / 20.0
              : prior.psd(j) * std::pow(silence, 3) / 3.0;
      const double outlier_std = options_.residuals.huber_width * prior.reading_std(j);
      if (wander_variance > outlier_std * outlier_std) {
        chain_.RestartAngle(j, reading[j]);
        restarted_[j] = true;
      }
    }
  }
  static constexpr double kGapIntervals = 5.0;

  // The sample into the chain (chain_inputs.h): started from the
  // prediction of the newest estimate (the log's first from its readings),
  // with the arm offset rates it changes.
  void AppendSample(const TactileSample& sample) {
    const internal::SampleInputs in = own_.inputs.Add(sample);
    const StateVector newest =
        chain_.size() == 0 ? StateVector::Zero() : chain_.Estimate(chain_.size() - 1);
    internal::AppendOnline(model_, in, own_.inputs, newest, &chain_);
  }

  // The start (a window still filling, estimates far from their basin) is
  // solved in full, with checked steps; the incremental update after.
  bool SolveWindow(internal::ChainSolveResult* result, std::string* error) {
    const bool incremental =
        options_.window.incremental && chain_.size() > static_cast<std::size_t>(options_.window.size);
    const EstimatorOptions::Window& w = options_.window;
    const internal::IncrementalSettings settings{w.max_iterations_per_update,
                                                 w.relinearize_threshold, w.relinearize_skip,
                                                 RelinearizedDepth()};
    return incremental ? chain_.SolveIncremental(settings, result, error)
                       : chain_.Solve(w.max_iterations_per_update, result, error);
  }

  // A fixed window size lets at most one sample leave per update; its
  // smoothed estimate is recorded first when report_leaving_ is set.
  bool MarginalizeLeaving(std::string* error) {
    if (chain_.size() <= static_cast<std::size_t>(options_.window.size)) return true;
    SampleEstimate leaving;
    if (report_leaving_) Estimate(0, &leaving);
    if (!chain_.MarginalizeOldest(error)) return false;
    if (report_leaving_) leaving_.push_back(leaving);
    return true;
  }

  // The update succeeded: the tuner takes the readings, the counts move on.
  void Accept(const TactileSample& sample) {
    if (tuned()) {
      if (sample.has_theta1()) tuner_.Add(0, sample.t, sample.theta1);
      if (sample.has_theta2()) tuner_.Add(1, sample.t, sample.theta2);
    }
    ++accepted_;
    started_ = true;
    last_t_ = sample.t;
  }

  void Summarize(const internal::ChainSolveResult& result,
                 std::chrono::steady_clock::duration elapsed) {
    static_cast<SolveResult&>(summary_) = result;
    summary_.window_samples = static_cast<int>(chain_.size());
    summary_.motion_prior = chain_.motion_prior();
    summary_.motion_psd_at_limit = own_.psd_at_edge;
    summary_.readings = own_.inputs.readings();
    summary_.restarted = restarted_;
    summary_.solve_time_us = std::chrono::duration<double, std::micro>(elapsed).count();
  }

  // Rebuilding the motion residuals (and, for a new reading std, every
  // sample's reading terms) costs a full relinearization: only when the
  // data's choice has moved noticeably.
  static bool NoticeablyDifferent(const MotionPrior& a, const MotionPrior& b) {
    return a.model != b.model ||
           ((a.psd - b.psd).array().abs() > 0.1 * b.psd.array()).any() ||
           ((a.reading_std - b.reading_std).array().abs() > 0.05 * b.reading_std.array()).any();
  }

  Model model_;
  EstimatorOptions options_;
  bool valid_ = false;
  std::string invalid_reason_;
  internal::Chain chain_;
  internal::WindowOwnState own_;  // what an update changes besides the chain
  MotionPriorTuner tuner_;
  bool started_ = false;
  double last_t_ = 0.0;
  std::array<bool, 2> restarted_{};  // by the update under way (SolveSummary::restarted)
  std::vector<double> first_steps_s_;  // the first kTimeUnitSteps between accepted samples
  WindowEstimator::EstimateAdjustment adjustment_;  // (SetEstimateAdjustment)
  bool report_leaving_ = false;
  bool prior_fixed_ = false;
  long accepted_ = 0;  // samples accepted
  static constexpr long kPriorCheckInterval = 8;
  MotionPrior starting_prior_ = internal::StartingMotionPrior(model_, options_);
  std::vector<SampleEstimate> leaving_;
  SolveSummary summary_;
};

WindowEstimator::WindowEstimator(const Model& model, const EstimatorOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {}
WindowEstimator::~WindowEstimator() = default;
WindowEstimator::WindowEstimator(WindowEstimator&&) noexcept = default;
WindowEstimator& WindowEstimator::operator=(WindowEstimator&&) noexcept = default;

bool WindowEstimator::Update(const TactileSample& sample, std::string* error) {
  std::string ignored;
  return impl_->Update(sample, error != nullptr ? error : &ignored);
}

bool WindowEstimator::initialized() const { return impl_->started(); }

bool WindowEstimator::CalculateEstimate(SampleEstimate* estimate) const {
  const std::size_t n = impl_->chain().size();
  return n > 0 && impl_->Estimate(n - 1, estimate);
}

bool WindowEstimator::CalculateEstimate(std::size_t i, SampleEstimate* estimate) const {
  return impl_->Estimate(i, estimate);
}

bool WindowEstimator::CalculateEstimateAt(double t, SampleEstimate* estimate,
                                          double tolerance_s) const {
  if (!std::isfinite(t) || !std::isfinite(tolerance_s) || tolerance_s < 0) return false;
  // The window's times increase (Update rejects any other order): the first
  // sample at or after t - tolerance_s, then the nearest of those up to
  // t + tolerance_s.
  const internal::Chain& chain = impl_->chain();
  std::size_t lo = 0, hi = chain.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (chain.sample(mid).t < t - tolerance_s) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  std::size_t nearest = chain.size();
  for (std::size_t k = lo; k < chain.size() && chain.sample(k).t <= t + tolerance_s; ++k) {
    if (nearest == chain.size() ||
        std::abs(chain.sample(k).t - t) < std::abs(chain.sample(nearest).t - t)) {
      nearest = k;
    }
  }
  return nearest < chain.size() && impl_->Estimate(nearest, estimate);
}

std::size_t WindowEstimator::window_samples() const { return impl_->chain().size(); }

void WindowEstimator::set_report_leaving(bool report_leaving) {
  impl_->set_report_leaving(report_leaving);
}

std::vector<SampleEstimate> WindowEstimator::TakeLeavingEstimates() { return impl_->TakeLeaving(); }

void WindowEstimator::Reset() {
  // A fresh start from the same settings, keeping the leaving-report choice.
  const bool report_leaving = impl_->report_leaving();
  impl_ = std::make_unique<Impl>(impl_->model(), impl_->options());
  impl_->set_report_leaving(report_leaving);
}

void WindowEstimator::FixMotionPrior(const MotionPrior& prior) { impl_->FixMotionPrior(prior); }

void WindowEstimator::SetEstimateAdjustment(EstimateAdjustment adjustment) {
  impl_->set_adjustment(std::move(adjustment));
}

const SolveSummary& WindowEstimator::summary() const { return impl_->summary(); }

}  // namespace cradle
