#include "cradle/motion_prior.h"

#include <cstdio>

#include "cradle/estimator_options.h"

namespace cradle {

const char* MotionModelName(MotionModel model) {
  return model == MotionModel::kConstantAcceleration ? "constant-acceleration"
                                                     : "constant-velocity";
}

bool ParseMotionModel(const std::string& name, MotionModel* model) {
  for (MotionModel m : {MotionModel::kConstantVelocity, MotionModel::kConstantAcceleration}) {
    if (name == MotionModelName(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

std::string DescribeMotionPrior(const MotionPrior& prior) {
  std::string text;
  for (int j = 0; j < 2; ++j) {
    char part[128];
    const bool acceleration = prior.model[j] == MotionModel::kConstantAcceleration;
    std::snprintf(part, sizeof(part), "%stheta%d %s q = %.3g rad^2/s^%d", j ? ", " : "", j + 1,
                  MotionModelName(prior.model[j]), prior.psd(j), acceleration ? 5 : 3);
    text += part;
  }
  char std_part[96];
  std::snprintf(std_part, sizeof(std_part), ", reading std (%.3g, %.3g) rad",
                prior.reading_std(0), prior.reading_std(1));
  return text + std_part;
}

}  // namespace cradle
