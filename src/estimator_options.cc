#include "cradle/estimator_options.h"

#include <cmath>
#include <sstream>

namespace cradle {

bool EstimatorOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (window.size != 0 && (window.size < 2 || window.size > 100000)) {
    why << "estimator.window_size must be 0 (derived) or in [2, 100000], got " << window.size;
  } else if (!std::isfinite(prior.motion_psd)) {
    why << "estimator.motion_psd must be finite (<= 0 chooses it from the data)";
  } else if (!positive(prior.initial_motion_psd) || !positive(prior.link_motion_psd)) {
    why << "estimator.initial_motion_psd and estimator.link_motion_psd must be positive";
  } else if (!std::isfinite(stuck_seconds) || stuck_seconds <= 0.0) {
    why << "estimator.stuck_seconds must be positive";
  } else if (!std::isfinite(residuals.huber_width) || residuals.huber_width < 0.0) {
    why << "estimator.huber_width must be >= 0 (0: no robust loss)";
  } else if (!positive(residuals.position_constraint_std) || !positive(residuals.velocity_constraint_std) ||
             !positive(residuals.slip_increment_std)) {
    why << "estimator constraint stds must be positive";
  } else if (!positive(prior.initial_rate_std) || !positive(prior.initial_angle_std) ||
             !positive(prior.initial_acceleration_std)) {
    why << "estimator.initial_rate_std, initial_angle_std and initial_acceleration_std must be "
           "positive";
  } else if (!std::isfinite(prior.theta_std_warning_factor) || prior.theta_std_warning_factor < 1.5) {
    why << "estimator.theta_std_warning_factor must be >= 1.5 (a ratio either way; an "
           "estimate within 1.5 times the stated std keeps the stated one)";
  } else if (!std::isfinite(window.relinearize_threshold) || window.relinearize_threshold < 0.0 ||
             window.relinearize_skip < 1 || window.relinearize_skip > 1000000) {
    why << "estimator.relinearize_threshold must be >= 0 (sigmas) and relinearize_skip >= 1";
  } else if (solver.max_iterations < 1 || window.max_iterations_per_update < 1 ||
             !std::isfinite(solver.step_tolerance) || solver.step_tolerance < 0.0 ||
             !std::isfinite(solver.function_tolerance) || solver.function_tolerance < 0.0) {
    why << "estimator.max_iterations and max_iterations_per_update must be >= 1, "
           "step_tolerance and function_tolerance >= 0";
  } else if (batch.segment_samples < 0 || (batch.segment_samples > 0 && batch.segment_samples < 1000) ||
             batch.threads < 0 || batch.threads > 1024) {
    why << "estimator.batch_segment_samples must be 0 (one solve) or >= 1000, got "
        << batch.segment_samples << ", and batch_threads in [0, 1024] (0: one per core), got "
        << batch.threads;
  } else {
    return true;
  }
  if (error != nullptr) *error = why.str();
  return false;
}

const char* SolveTerminationName(SolveTermination termination) {
  switch (termination) {
    case SolveTermination::kConverged:
      return "converged";
    case SolveTermination::kIterationLimit:
      return "iteration limit";
    case SolveTermination::kNoDescent:
      return "no descent";
  }
  return "?";
}

const char* MotionModelChoiceName(MotionModelChoice choice) {
  switch (choice) {
    case MotionModelChoice::kAuto:
      return "auto";
    case MotionModelChoice::kConstantVelocity:
      return "constant-velocity";
    case MotionModelChoice::kConstantAcceleration:
      return "constant-acceleration";
    case MotionModelChoice::kLeaveOneOut:
      return "leave-one-out";
  }
  return "?";
}

bool ParseMotionModelChoice(const std::string& name, MotionModelChoice* choice) {
  for (MotionModelChoice c : {MotionModelChoice::kAuto, MotionModelChoice::kConstantVelocity,
                              MotionModelChoice::kConstantAcceleration,
                              MotionModelChoice::kLeaveOneOut}) {
    if (name == MotionModelChoiceName(c)) {
      *choice = c;
      return true;
    }
  }
  return false;
}

}  // namespace cradle
