#include "cradle/estimator_options.h"

#include <cmath>
#include <sstream>
#include <utility>

#include "model/estimator_options_internal.h"

namespace cradle {

namespace internal {

bool FindEstimatorOptionsProblem(const EstimatorOptions& o, std::string* key,
                                 std::string* problem) {
  std::ostringstream why;
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const auto bad = [&](const char* name) {
    *key = std::string("estimator.") + name;
    why << *key;
  };
  const std::pair<const char*, double> positives[] = {
      {"initial_motion_psd", o.prior.initial_motion_psd},
      {"link_motion_psd", o.prior.link_motion_psd},
      {"stuck_seconds", o.stuck_seconds},
      {"position_constraint_std", o.residuals.position_constraint_std},
      {"velocity_constraint_std", o.residuals.velocity_constraint_std},
      {"slip_increment_std", o.residuals.slip_increment_std},
      {"initial_rate_std", o.prior.initial_rate_std},
      {"initial_angle_std", o.prior.initial_angle_std},
      {"initial_acceleration_std", o.prior.initial_acceleration_std}};
  const std::pair<const char*, double> non_negatives[] = {
      {"huber_width", o.residuals.huber_width},
      {"relinearize_threshold", o.window.relinearize_threshold},
      {"step_tolerance", o.solver.step_tolerance},
      {"function_tolerance", o.solver.function_tolerance}};
  if (o.window.size != 0 && (o.window.size < 2 || o.window.size > 100000)) {
    bad("window_size");
    why << " must be 0 (derived) or in [2, 100000], got " << o.window.size;
    *problem = why.str();
    return true;
  }
  if (!std::isfinite(o.prior.motion_psd)) {
    bad("motion_psd");
    why << " must be finite (<= 0 chooses it from the data)";
    *problem = why.str();
    return true;
  }
  for (const auto& [name, value] : positives) {
    if (positive(value)) continue;
    bad(name);
    why << " must be positive, got " << value;
    *problem = why.str();
    return true;
  }
  for (const auto& [name, value] : non_negatives) {
    if (non_negative(value)) continue;
    bad(name);
    why << " must be >= 0" << (name == std::string("huber_width") ? " (0: no robust loss)" : "")
        << ", got " << value;
    *problem = why.str();
    return true;
  }
  if (!std::isfinite(o.prior.theta_std_warning_factor) ||
      o.prior.theta_std_warning_factor < 1.5) {
    bad("theta_std_warning_factor");
    why << " must be >= 1.5 (a ratio either way; an estimate within 1.5 times the stated std "
           "keeps the stated one), got "
        << o.prior.theta_std_warning_factor;
  } else if (o.window.relinearize_skip < 1 || o.window.relinearize_skip > 1000000) {
    bad("relinearize_skip");
    why << " must be in [1, 1000000], got " << o.window.relinearize_skip;
  } else if (o.window.max_relinearized_depth < 0 || o.window.max_relinearized_depth > 1000000) {
    bad("max_relinearized_depth");
    why << " must be 0 (derived) or in [1, 1000000], got "
        << o.window.max_relinearized_depth;
  } else if (o.solver.max_iterations < 1) {
    bad("max_iterations");
    why << " must be >= 1, got " << o.solver.max_iterations;
  } else if (o.window.max_iterations_per_update < 1) {
    bad("max_iterations_per_update");
    why << " must be >= 1, got " << o.window.max_iterations_per_update;
  } else if (o.batch.segment_samples < 0 ||
             (o.batch.segment_samples > 0 && o.batch.segment_samples < 1000)) {
    bad("batch_segment_samples");
    why << " must be 0 (one solve over the whole log) or at least 1000, got "
        << o.batch.segment_samples;
  } else if (o.batch.threads < 0 || o.batch.threads > 1024) {
    bad("batch_threads");
    why << " must be in [0, 1024] (0: one per core), got " << o.batch.threads;
  } else {
    return false;
  }
  *problem = why.str();
  return true;
}

}  // namespace internal

bool EstimatorOptions::IsValid(std::string* error) const {
  return internal::HasNoProblem(*this, internal::FindEstimatorOptionsProblem, error);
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
