// The contact angles' motion prior: which random-motion model each angle
// follows between samples, how strong it is, and the reading noise it is
// weighed against. Chosen from the data (MotionPriorTuner, internal) or fixed
// by the user.
#ifndef CRADLE_MOTION_PRIOR_H_
#define CRADLE_MOTION_PRIOR_H_

#include <array>
#include <string>

#include "Eigen/Core"
#include "cradle/export.h"

namespace cradle {

enum class MotionModel {
  // White-noise acceleration: theta_dot is a random walk; PSD q in rad^2/s^3.
  kConstantVelocity,
  // White-noise jerk: theta_ddot is a random walk; PSD q in rad^2/s^5.
  kConstantAcceleration,
};

// "constant-velocity", "constant-acceleration".
CRADLE_EXPORT const char* MotionModelName(MotionModel model);
CRADLE_EXPORT bool ParseMotionModel(const std::string& name, MotionModel* model);

struct MotionPrior {
  std::array<MotionModel, 2> model{MotionModel::kConstantVelocity,
                                   MotionModel::kConstantVelocity};
  // PSD of each angle's model, in that model's units.
  Eigen::Vector2d psd = Eigen::Vector2d::Ones();
  // Std of each sensor's readings (rad) the prior is weighed against.
  Eigen::Vector2d reading_std = Eigen::Vector2d::Constant(0.01);

  bool operator==(const MotionPrior& other) const {
    return model == other.model && psd == other.psd && reading_std == other.reading_std;
  }
  bool operator!=(const MotionPrior& other) const { return !(*this == other); }
};

// "theta1 constant-acceleration q = 12.5 rad^2/s^5, theta2 ..., reading std
// (0.0174, 0.0175) rad".
CRADLE_EXPORT std::string DescribeMotionPrior(const MotionPrior& prior);

}  // namespace cradle

#endif  // CRADLE_MOTION_PRIOR_H_
