// Settings of cradle's window estimators (online, fixed-lag, batch). In a
// model file they are the optional `estimator:` section, same key names.
#ifndef CRADLE_ESTIMATOR_OPTIONS_H_
#define CRADLE_ESTIMATOR_OPTIONS_H_

#include <string>

#include "cradle/export.h"

namespace cradle {

// How a Gauss-Newton solve ended.
enum class SolveTermination {
  kConverged,       // the next step would lower the cost by less than the tolerances
  kIterationLimit,  // stopped after the allowed steps, each of which lowered the cost
  kNoDescent,       // no fraction of the last step lowered the cost: kept the previous states
};
// "converged", "iteration limit", "no descent".
CRADLE_EXPORT const char* SolveTerminationName(SolveTermination termination);

// What one solve did: a batch segment's, or a window update's (which
// SolveSummary extends with the window's state). LogEstimationReport adds
// these up over a log.
struct SolveResult {
  int iterations = 0;  // Gauss-Newton steps computed
  double initial_cost = 0.0;
  double final_cost = 0.0;
  SolveTermination termination = SolveTermination::kIterationLimit;
  int bounds_active = 0;     // link lengths held at a link end at the solution
  int relinearized = 0;      // incremental update: samples relinearized
  bool incremental = false;  // solved incrementally (false: a full solve)
  // Incremental update: a sample at the window's max_relinearized_depth had
  // moved, so older ones may have too and kept their linearization point.
  bool depth_limited = false;
};

// Which motion model the contact angles follow (cradle/motion_prior.h).
enum class MotionModelChoice {
  // Per angle. Offline (batch, fixed-lag): the mixture of both models, the
  // mean by the stacking weights of their smoothers' leave-one-out
  // densities, the covariance covering the models' probabilities by the
  // likelihood conditioned on the first 0.5 s (docs/design.md, "The model
  // offline"); online the model of higher marginal likelihood.
  kAuto,
  kConstantVelocity,      // white-noise acceleration
  kConstantAcceleration,  // white-noise jerk
  // Offline (batch, fixed-lag): per angle, the model whose smoother has the
  // lower leave-one-out error of the readings, each model with its most
  // likely q (LeaveOneOutError); online as kAuto. Smoother rates on smooth
  // motion than kAuto, but where the data cannot tell the models apart it
  // may pick constant acceleration for motion that is not, and then
  // understate the rates' std (docs/benchmarks.md, "The motion model rule").
  kLeaveOneOut,
};
// "auto", "constant-velocity", "constant-acceleration", "leave-one-out".
CRADLE_EXPORT const char* MotionModelChoiceName(MotionModelChoice choice);
CRADLE_EXPORT bool ParseMotionModelChoice(const std::string& name, MotionModelChoice* choice);

// The settings, in groups: the online / fixed-lag window, the motion prior
// and the first sample's prior, the residuals' stds, the Gauss-Newton
// solver, and the batch segments. The model file's `estimator:` section
// names them flat (window_size, motion_model, ..., batch_threads: the
// docs/configuration.md).
struct CRADLE_EXPORT EstimatorOptions {
  // The online / fixed-lag window and its incremental update.
  struct Window {
    // Samples kept in the window (`window_size`); older samples are
    // marginalized into a prior. 0 (the default): online keeps
    // kOnlineSamples (its newest estimate, the filter's, needs no more; the
    // update's cost does not grow with the window: max_relinearized_depth);
    // fixed-lag covers the smoother's memory, kMemoryTimeConstants
    // time constants lambda^(-1/(m+1)) of the chosen prior (lambda =
    // sqrt(q T^(2m+1)) / sigma, m = 1 constant velocity, 2 constant
    // acceleration), within [kOnlineSamples, kMaxDerivedSamples]
    // (WindowForPrior, window_estimator.h): at 1 kHz on slow motion about
    // 200 samples, where 50 would give rates 1.8 times batch's error.
    int size = 0;
    static constexpr int kOnlineSamples = 50;
    static constexpr double kMemoryTimeConstants = 4.0;
    static constexpr int kMaxDerivedSamples = 2000;
    // Gauss-Newton iterations per update (`max_iterations_per_update`).
    // Each update starts from the previous solution, so a couple of
    // iterations per new sample track the optimum (a real-time iteration
    // scheme) at a bounded cost.
    int max_iterations_per_update = 2;
    // Updates are incremental (iSAM2-style): the window's forward
    // factorization is kept between updates and extended by each new sample
    // (the newest estimate and covariance then cost O(1)), and an older
    // sample is relinearized only when its estimate has moved more than
    // relinearize_threshold standard deviations (of the newest sample) from
    // the point its residuals were evaluated at, in an entry a nonlinear
    // residual depends on (theta, theta_dot, l, l_dot; forward elimination
    // then reruns from it); older samples are checked every
    // relinearize_skip-th update, the newest at every one (as GTSAM's
    // ISAM2Params relinearizeThreshold and relinearizeSkip). The estimate is
    // that point plus the pending step. Up to max_iterations_per_update
    // rounds per update.
    // false: every update re-solves the whole window with
    // max_iterations_per_update checked Gauss-Newton steps (the reference
    // the incremental update is tested against).
    bool incremental = true;
    double relinearize_threshold = 0.05;  // sigmas
    int relinearize_skip = 10;            // updates
    // The newest samples one incremental update may relinearize
    // (`max_relinearized_depth`). Relinearizing the sample j from the
    // newest reruns forward elimination over j + 1 blocks, so this bounds an
    // update's work whatever the window: older samples keep the point they
    // were last linearized at (their estimates stay exact for it;
    // benchmarks/results/online_latency.md measures what that costs against
    // the full re-solve). SolveResult::depth_limited reports an update that
    // would have reached further. 0 (the default): derived,
    // kOnlineRelinearizedDepth for the newest estimate, the whole window
    // where the leaving samples' estimates are taken (fixed-lag: they are
    // the oldest, whose points the bound would leave stale, with their
    // robust weights).
    int max_relinearized_depth = 0;  // samples
    static constexpr int kOnlineRelinearizedDepth = 20;
  };

  // The contact angles' motion prior, the readings' std, and the prior on
  // the log's first sample.
  struct Prior {
    // White-noise acceleration (constant velocity, PSD in rad^2/s^3) or
    // white-noise jerk (constant acceleration, rad^2/s^5). kAuto: per angle,
    // offline both models mixed, online the model whose maximum marginal
    // likelihood of the readings so far is higher; kLeaveOneOut: see
    // MotionModelChoice.
    MotionModelChoice motion_model = MotionModelChoice::kAuto;
    // PSD q of that model (constant velocity when motion_model is kAuto or
    // kLeaveOneOut). <= 0: chosen from the data per sensor, from its
    // marginal likelihood: offline the q whose smoothed-rate variance is
    // the mean over q's posterior (MotionPriorTuner's rate-variance
    // averaging: a short or barely moving log gets the rate std of the q's
    // it leaves open), online the most likely q (the upper end of its
    // likelihood interval while the readings cannot bound it from below).
    double motion_psd = 0.0;
    // The q used online until a sensor has given 100 readings, and offline
    // for a sensor with fewer than 20 in the whole log: in rad^2/s^3 for the
    // constant-velocity start (kAuto, kLeaveOneOut, kConstantVelocity), in
    // rad^2/s^5 when motion_model is kConstantAcceleration.
    double initial_motion_psd = 1.0;
    // Estimate each sensor's reading std from the data, jointly with the
    // motion prior (maximum marginal likelihood), starting from the model's
    // sensor.theta_std (which is used until there are enough readings, as
    // for q). false: sensor.theta_std as stated.
    bool estimate_theta_std = true;
    // Warn (in the report) when the estimated reading std differs from the
    // model's theta_std by more than this factor either way (>= 1.5: within
    // 1.5 times the stated std is kept).
    double theta_std_warning_factor = 2.0;
    // PSD of the link lengths' own white-noise-acceleration prior (m^2/s^3),
    // a weak regularizer that matters only near the singular configuration,
    // where eq. 11 leaves l undetermined.
    double link_motion_psd = 10.0;
    // Prior std at the log's first sample of the angular accelerations
    // (rad/s^2; the constant-acceleration model's start), of the rolling
    // rates (rad/s) and of the angles (rad). The angle prior is centred on
    // the first reading, or for a sensor that has not read yet on the other
    // angle -+ pi/2.
    double initial_acceleration_std = 30.0;
    double initial_rate_std = 3.0;
    double initial_angle_std = 1.0;
  };

  // The residuals' robust loss and model-error stds.
  struct Residuals {
    // Huber loss on the angle readings, in sigmas; 0 turns it off.
    double huber_width = 3.0;
    // Model-error std of eq. 11 (m) and eq. 17 (m/s): near-hard constraints.
    double position_constraint_std = 1e-4;
    double velocity_constraint_std = 1e-3;
    // Model-error std of eq. 12 between consecutive samples (m).
    double slip_increment_std = 1e-6;
  };

  // The Gauss-Newton solve (gauss_newton.h): at most max_iterations steps
  // per solve (batch; the window's updates take Window's); a solve has
  // converged when a step would lower the cost by less than
  // function_tolerance (relative, predicted by the Gauss-Newton model) or
  // move no state entry by more than step_tolerance. Every step taken is
  // checked not to raise the cost.
  struct Solver {
    int max_iterations = 10;
    double function_tolerance = 1e-6;
    double step_tolerance = 1e-9;
  };

  // Batch mode.
  struct Batch {
    // A log longer than this many samples (`batch_segment_samples`) is
    // solved in segments of this length (plus an overlap on each side, at
    // least 500 samples, doubled until neighbouring segments agree on their
    // join row to 1 % of its std; a remainder no longer than the overlap
    // joins the last segment), in parallel: memory then grows with the
    // segment, not the log. The rows equal the whole-log solve to within
    // that 1 % (where two doublings do not reach it, the report warns).
    // 0: one solve over the whole log.
    int segment_samples = 10000;
    // Threads (`batch_threads`) for the batch segments, direct's rows and
    // the formatting of the state file `cradle estimate` writes (at most 4
    // there), and offline for the two sensors' prior choice; 0: one per
    // core. The result does not depend on it.
    int threads = 0;
  };

  Window window;
  Prior prior;
  Residuals residuals;
  Solver solver;
  Batch batch;
  // A sensor whose readings stay exactly equal this long (s) is flagged as
  // possibly stuck (StateFlag::kSensorStuck); the readings are still used.
  double stuck_seconds = 2.0;

  bool IsValid(std::string* error) const;
};

}  // namespace cradle

#endif  // CRADLE_ESTIMATOR_OPTIONS_H_
