#include "estimators/batch_estimator.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <mutex>
#include <utility>
#include <vector>

#include "cradle/state.h"
#include "solver/chain.h"
#include "solver/chain_inputs.h"
#include "solver/consider_covariance.h"
#include "solver/estimate_row.h"
#include "util/huge_pages.h"
#include "util/parallel_for.h"

namespace cradle {
namespace internal {
namespace {

using Clock = std::chrono::steady_clock;

// What every segment reads per log row (chain_inputs.h), with the model
// mixture applied to its rows.
struct BatchInputs : LogInputs {
  const ModelMixture* mixture = nullptr;  // (optional)
};

// Rows [begin, end) are solved; rows [keep_begin, keep_end) are kept.
struct Segment {
  std::size_t begin = 0, keep_begin = 0, keep_end = 0, end = 0;
};

std::vector<Segment> Split(std::size_t n, std::size_t kept, std::size_t overlap) {
  std::vector<Segment> segments;
  for (std::size_t keep_begin = 0; keep_begin < n; keep_begin += kept) {
    Segment s;
    s.keep_begin = keep_begin;
    s.keep_end = std::min(n, keep_begin + kept);
    s.begin = keep_begin > overlap ? keep_begin - overlap : 0;
    s.end = std::min(n, s.keep_end + overlap);
    segments.push_back(s);
  }
  // A remainder no longer than the overlap joins the segment before it: a
  // log of m * kept + 1 samples (t = 0 to T inclusive) would otherwise
  // solve a whole overlap for its one last row.
  if (segments.size() >= 2 && segments.back().keep_end - segments.back().keep_begin <= overlap) {
    segments.pop_back();
    segments.back().keep_end = n;
    segments.back().end = n;
  }
  return segments;
}

struct SegmentOutcome {
  bool ok = false;
  std::string error;
  ChainSolveResult result;
  // Row keep_end (the next segment's first kept row) as this one estimates it.
  bool has_join_row = false;
  StateRow join_row;
  // The first segment: row 0's state and covariance, the slip's origin.
  StateVector origin_x = StateVector::Zero();
  StateMatrix origin_covariance = StateMatrix::Zero();
};

// d = S x: Slip(l, theta) of eq. 12 as a row operator on the state.
Eigen::Matrix<double, 2, kStateSize> SlipOperator(double arm_radius) {
  Eigen::Matrix<double, 2, kStateSize> s = Eigen::Matrix<double, 2, kStateSize>::Zero();
  s(0, StateIndex::kL) = 1.0;
  s(0, StateIndex::kTheta) = arm_radius;
  s(1, StateIndex::kL + 1) = 1.0;
  s(1, StateIndex::kTheta + 1) = -arm_radius;
  return s;
}

// A later segment's row k: d and its covariance from l and theta alone,
// d = S x (the origin's share is added when the segments are joined), with
// the k + 1 slip terms' model error (the log's first sample and k increments).
void SlipFromStates(const Model& model, const EstimatorOptions& options, std::size_t k,
                    StateVector* x, StateMatrix* covariance) {
  const Eigen::Matrix<double, 2, kStateSize> s = SlipOperator(model.arm_radius);
  const Eigen::Matrix<double, 2, kStateSize> s_sigma = s * *covariance;
  const Eigen::Matrix2d slip_covariance =
      s_sigma * s.transpose() + static_cast<double>(k + 1) * options.residuals.slip_increment_std *
                                    options.residuals.slip_increment_std * Eigen::Matrix2d::Identity();
  x->segment<2>(StateIndex::kSlip) = s * *x;
  covariance->block<2, kStateSize>(StateIndex::kSlip, 0) = s_sigma;
  covariance->block<kStateSize, 2>(0, StateIndex::kSlip) = s_sigma.transpose();
  covariance->block<2, 2>(StateIndex::kSlip, StateIndex::kSlip) = slip_covariance;
}

// Solves one segment; writes its kept rows into `rows` (indexed by log row).
void SolveSegment(const Model& model, const EstimatorOptions& options, const MotionPrior& prior,
                  const TactileLog& log, const BatchInputs& in, const Segment& segment,
                  std::uint32_t psd_flags, const RowStateObserver& observer,
                  std::vector<StateRow>* rows, SegmentOutcome* outcome) {
  EstimatorOptions segment_options = options;
  if (segment.begin > 0 || segment.end < log.samples.size()) {
    // Converged 100 times tighter than one solve would be: the default
    // tolerance leaves the estimates up to ~0.007 sigma from the optimum,
    // most of the join check's 0.01, which is meant for the boundaries.
    segment_options.solver.function_tolerance *= 0.01;
  }
  Chain chain(model, segment_options);
  chain.set_keep_normal_equations(false);  // nothing is marginalized
  chain.Reserve(segment.end - segment.begin);
  chain.SetMotionPrior(prior);
  StateVector previous = StateVector::Zero();
  // The segment's first sample carries the initial prior (its weak bounds
  // and d = 0): its effect on the kept rows is what the overlap forgets.
  for (std::size_t k = segment.begin; k < segment.end; ++k) {
    const TactileSample& s = log.samples[k];
    const std::array<double, 2> reading = {s.theta1, s.theta2};
    Eigen::Vector2d guess;
    const StateVector x = BatchStart(model, in, k, k > segment.begin ? &previous : nullptr, &guess);
    chain.Append(s.t, reading, in.ArmOffset(k), k == segment.begin, guess, x, in.stuck[k] != 0);
    previous = x;
  }
  for (std::size_t k = segment.begin; k < segment.end; ++k) {
    chain.SetArmOffsetRate(k - segment.begin, in.ArmOffsetDot(k));
  }
  if (!chain.Solve(&outcome->result, &outcome->error)) return;
  // Rows straight from the backward pass: no copy of every covariance.
  chain.ReleaseSolveMemory();
  const bool from_log_start = segment.begin == 0;
  outcome->has_join_row = segment.keep_end < segment.end;
  const auto kept_row = [&](std::size_t i, const StateMatrix& sample_covariance) {
    const std::size_t k = segment.begin + i;
    if (k == 0) {
      outcome->origin_x = chain.sample(i).x;
      outcome->origin_covariance = sample_covariance;
    }
    if (k < segment.keep_begin || k > segment.keep_end) return;
    if (k == segment.keep_end && !outcome->has_join_row) return;
    const ChainSample& s = chain.sample(i);
    StateVector x = s.x;
    StateMatrix covariance = sample_covariance;
    if (!from_log_start) SlipFromStates(model, options, k, &x, &covariance);
    if (in.mixture != nullptr) in.mixture->Apply(k, &x, &covariance);
    StateRow row = MakeStateRow(s.t, x, covariance, model.arm_radius);
    row.flags = SampleFlags(s, model) | psd_flags;
    if (k == segment.keep_end) {
      outcome->join_row = row;
    } else {
      (*rows)[k] = row;
      // Row k is kept by this segment alone: the observer's writes for it
      // come from one thread, and from the same solve whatever the threads.
      if (observer) observer(k, s.t, x, covariance);
    }
  };
  // Down to the first kept row (row 0, the slip's origin, in the first
  // segment): the leading overlap's covariances are not wanted.
  chain.VisitCovariances(kept_row, segment.keep_begin - segment.begin);
  outcome->ok = true;
}

// Adds the slip's origin (row 0) to a later segment's row: d -= S x_0,
// var(d) += S Sigma_0 S^T.
void AddSlipOrigin(const Eigen::Vector2d& origin_slip, const Eigen::Vector2d& origin_variance,
                   StateRow* row) {
  const int column[2] = {StateColumn::kD1, StateColumn::kD2};
  for (int i = 0; i < 2; ++i) {
    row->value[column[i]] -= origin_slip(i);
    row->std[column[i]] =
        std::sqrt(row->std[column[i]] * row->std[column[i]] + origin_variance(i));
  }
}

// The largest disagreement of two estimates of one row, in their std.
double JoinDifference(const StateRow& a, const StateRow& b) {
  double worst = 0.0;
  for (int c = 0; c < kNumStateColumns; ++c) {
    const double std = std::max(a.std[c], b.std[c]);
    if (!(std > 0.0)) continue;  // both held at a bound
    worst = std::max({worst, std::abs(a.value[c] - b.value[c]) / std,
                      std::abs(a.std[c] - b.std[c]) / std});
  }
  return worst;
}

// The samples over which a segment boundary's effect on the estimates
// decays to about 1e-3 of its size, from the prior: the smoother's slowest
// decay (the complex poles' real part) is about twice its time constant
// (PriorTimeConstantSamples), so 18 time constants leave about 1e-3 of a
// boundary error of a few sigma. (Measured: 1000 samples left 0.007 sigma
// on a 1 kHz constant-acceleration angle whose time constant is 75
// samples.)
std::size_t PriorOverlap(const MotionPrior& prior, double dt) {
  const double samples = 18.0 * PriorTimeConstantSamples(prior, dt);
  if (!(samples < 1e9)) return std::numeric_limits<std::size_t>::max();
  return std::max(kInitialSegmentOverlap, static_cast<std::size_t>(std::ceil(samples)));
}

// Solves every segment, on up to internal::ThreadCount threads; `progress`
// (rows of this attempt done) is called on this thread as segments finish.
// After a failure, segments above the lowest failed one are skipped, so the
// lowest failing segment is always solved and reported, whatever the
// timing. An exception in a worker (out of memory) or in `progress` is
// rethrown here once every worker has stopped (ParallelFor's policy).
void SolveSegments(const Model& model, const EstimatorOptions& options, const MotionPrior& prior,
                   const TactileLog& log, const BatchInputs& in,
                   const std::vector<Segment>& segments, std::uint32_t psd_flags,
                   const RowStateObserver& observer, std::vector<StateRow>* rows,
                   std::vector<SegmentOutcome>* outcomes,
                   const std::function<void(std::size_t)>& progress) {
  outcomes->assign(segments.size(), SegmentOutcome());
  std::atomic<std::size_t> lowest_failed{std::numeric_limits<std::size_t>::max()};
  const auto solve = [&](std::size_t i) {
    if (i > lowest_failed) return;
    SolveSegment(model, options, prior, log, in, segments[i], psd_flags, observer, rows,
                 &(*outcomes)[i]);
    if (!(*outcomes)[i].ok) {
      std::size_t current = lowest_failed;
      while (i < current && !lowest_failed.compare_exchange_weak(current, i)) {
      }
    }
  };
  std::size_t rows_done = 0;  // of the segments finished, skipped ones too
  const auto finished = [&](std::size_t i) {
    rows_done += segments[i].keep_end - segments[i].keep_begin;
    if (progress) progress(rows_done);
  };
  ParallelFor(segments.size(), ThreadCount(options.batch.threads, segments.size()), solve,
              finished);
}

// Joins the segments' rows: the slip's origin (row 0, in the first segment)
// into the later segments' rows and join rows. Returns how far apart
// neighbouring segments' estimates of their join rows are, in their std.
double JoinSegments(const Model& model, const std::vector<Segment>& segments,
                    std::vector<SegmentOutcome>* outcomes, std::vector<StateRow>* rows) {
  const Eigen::Matrix<double, 2, kStateSize> s = SlipOperator(model.arm_radius);
  const Eigen::Vector2d origin_slip = s * (*outcomes)[0].origin_x;
  const Eigen::Vector2d origin_variance =
      (s * (*outcomes)[0].origin_covariance * s.transpose()).diagonal();
  double join_sigmas = 0.0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (segments[i].begin == 0) continue;
    for (std::size_t k = segments[i].keep_begin; k < segments[i].keep_end; ++k) {
      AddSlipOrigin(origin_slip, origin_variance, &(*rows)[k]);
    }
    if ((*outcomes)[i].has_join_row) {
      AddSlipOrigin(origin_slip, origin_variance, &(*outcomes)[i].join_row);
    }
  }
  for (std::size_t i = 1; i < segments.size(); ++i) {
    join_sigmas = std::max(join_sigmas, JoinDifference((*outcomes)[i - 1].join_row,
                                                       (*rows)[segments[i].keep_begin]));
  }
  return join_sigmas;
}

// The report's counts of the segments' solves, and how they were joined.
void ReportSegments(const std::vector<Segment>& segments,
                    const std::vector<SegmentOutcome>& outcomes, std::size_t n,
                    std::size_t overlap, double join_sigmas, LogEstimationReport* report) {
  report->solves = static_cast<int>(segments.size());
  for (const SegmentOutcome& o : outcomes) {
    report->iterations += o.result.iterations;
    report->max_iterations = std::max(report->max_iterations, o.result.iterations);
    report->iteration_limit += o.result.termination == SolveTermination::kIterationLimit ? 1 : 0;
    report->no_descent += o.result.termination == SolveTermination::kNoDescent ? 1 : 0;
    report->bounds_active = std::max(report->bounds_active, o.result.bounds_active);
  }
  if (join_sigmas > kSegmentJoinTolerance) {
    char text[320];
    std::snprintf(text, sizeof(text),
                  "the batch segments' estimates of their join rows differ by up to %.3g of "
                  "their std (more than the %.2g the overlap of %zu samples was to reach): the "
                  "rows near the joins may differ from one whole-log solve by as much; set "
                  "estimator.batch_segment_samples larger, or 0 for one solve",
                  join_sigmas, kSegmentJoinTolerance, overlap);
    report->warnings.push_back(text);
  }
  report->batch_segments = static_cast<int>(segments.size());
  report->batch_segment_samples = segments.size() > 1 ? segments[0].keep_end : n;
  report->batch_overlap = segments.size() > 1 ? overlap : 0;
  report->batch_join_sigmas = join_sigmas;
}

// The observer with the consider covariance added (consider_covariance.h).
// A row's term for d needs row 0's state (d's origin), which the first
// segment gives last (its covariances are visited backwards) while other
// segments' rows may already be coming on other threads: rows before it
// wait, at most the segments in flight.
class ObserverWithConsider {
 public:
  ObserverWithConsider(const ConsiderCovariance& consider, RowStateObserver observer)
      : consider_(consider), observer_(std::move(observer)) {}

  void operator()(std::size_t row, double t, const StateVector& x, const StateMatrix& covariance) {
    std::vector<Waiting> ready;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!origin_seen_) {
        if (row != 0) {
          waiting_.push_back({row, t, x, covariance});
          return;
        }
        consider_.SetOrigin(x);
        origin_seen_ = true;  // consider_ is read-only from here on
        ready.swap(waiting_);
      }
    }
    Deliver({row, t, x, covariance});
    for (const Waiting& w : ready) Deliver(w);
  }

 private:
  struct Waiting {
    std::size_t row;
    double t;
    StateVector x;
    StateMatrix covariance;
  };
  void Deliver(Waiting w) const {
    consider_.AddToState(w.x, &w.covariance);
    observer_(w.row, w.t, w.x, w.covariance);
  }

  ConsiderCovariance consider_;  // d's origin set once row 0 is seen
  RowStateObserver observer_;
  std::mutex mutex_;
  bool origin_seen_ = false;
  std::vector<Waiting> waiting_;
};

}  // namespace

bool EstimateBatch(const Model& model, const TactileLog& log, const EstimatorOptions& options,
                   const MotionPrior& prior, const ModelMixture* mixture, std::uint32_t psd_flags,
                   StateTrajectory* estimate, LogEstimationReport* report, std::string* error,
                   const ProgressCallback& progress, const RowStateObserver& given_observer) {
  const auto start = Clock::now();
  BatchInputs in;
  static_cast<LogInputs&>(in) = BuildLogInputs(model, log, options.stuck_seconds);
  in.mixture = mixture;
  ConsiderCovariance consider(model);
  consider.SetSmoothing(prior, in.reading_intervals);
  ObserverWithConsider observer_with_consider(consider, given_observer);
  RowStateObserver observer = given_observer;
  if (consider.enabled() && given_observer) {
    observer = [&observer_with_consider](std::size_t row, double t, const StateVector& x,
                                         const StateMatrix& covariance) {
      observer_with_consider(row, t, x, covariance);
    };
  }
  const std::size_t n = log.samples.size();
  ReserveOnHugePages(n, &estimate->rows);
  estimate->rows.assign(n, StateRow());
  const std::size_t segment_samples =
      options.batch.segment_samples > 0 ? static_cast<std::size_t>(options.batch.segment_samples)
                                        : n;
  std::size_t overlap = std::min(PriorOverlap(prior, MeanSampleInterval(log)), segment_samples);
  std::vector<Segment> segments;
  std::vector<SegmentOutcome> outcomes;
  double join_sigmas = 0.0;
  // Progress never goes back (a longer overlap solves the log again) and
  // reaches the total only at the end.
  std::size_t reported = 0;
  const auto report_rows = [&](std::size_t done) {
    done = std::min(done, n - 1);
    if (progress && done > reported) {
      reported = done;
      progress(done, n);
    }
  };
  for (int attempt = 0;; ++attempt) {
    segments = segment_samples >= n ? std::vector<Segment>{{0, 0, n, n}}
                                    : Split(n, segment_samples, overlap);
    SolveSegments(model, options, prior, log, in, segments, psd_flags, observer, &estimate->rows,
                  &outcomes, report_rows);
    for (std::size_t i = 0; i < segments.size(); ++i) {
      if (!outcomes[i].ok) {
        char where[128];
        std::snprintf(where, sizeof(where), "batch solve failed (log rows %zu to %zu): ",
                      segments[i].begin + 1, segments[i].end);
        *error = where + outcomes[i].error;
        return false;
      }
    }
    join_sigmas = JoinSegments(model, segments, &outcomes, &estimate->rows);
    // The boundaries not forgotten yet: a longer overlap, up to twice, and
    // at most the segment's length (the report gives what was reached).
    if (join_sigmas <= kSegmentJoinTolerance || segments.size() == 1 ||
        attempt == kMaxOverlapDoublings || overlap >= segment_samples) {
      break;
    }
    overlap = std::min(2 * overlap, segment_samples);
  }
  consider.AddToRows(0, &estimate->rows);
  if (progress) progress(n, n);
  ReportSegments(segments, outcomes, n, overlap, join_sigmas, report);
  report->motion_prior = prior;
  report->solve_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return true;
}

}  // namespace internal
}  // namespace cradle
