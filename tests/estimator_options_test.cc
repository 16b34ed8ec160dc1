#include "cradle/estimator_options.h"

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"

namespace cradle {
namespace {

TEST(EstimatorOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(EstimatorOptions().IsValid(&error)) << error;
}

// One bad value in each group is refused, and the message names the model
// file's key for it.
TEST(EstimatorOptions, EachGroupsBadValueIsRefusedByItsKey) {
  const std::vector<std::pair<std::function<void(EstimatorOptions*)>, std::string>> cases = {
      {[](EstimatorOptions* o) { o->window.size = 1; }, "window_size"},
      {[](EstimatorOptions* o) { o->window.relinearize_skip = 0; }, "relinearize_skip"},
      {[](EstimatorOptions* o) { o->window.max_iterations_per_update = 0; },
       "max_iterations_per_update"},
      {[](EstimatorOptions* o) { o->prior.initial_motion_psd = -1.0; }, "initial_motion_psd"},
      {[](EstimatorOptions* o) { o->prior.theta_std_warning_factor = 1.2; },
       "theta_std_warning_factor"},
      {[](EstimatorOptions* o) { o->prior.initial_angle_std = 0.0; }, "initial_angle_std"},
      {[](EstimatorOptions* o) { o->residuals.huber_width = -1.0; }, "huber_width"},
      {[](EstimatorOptions* o) { o->residuals.slip_increment_std = 0.0; }, "slip_increment_std"},
      {[](EstimatorOptions* o) { o->solver.step_tolerance = -1.0; }, "step_tolerance"},
      {[](EstimatorOptions* o) { o->batch.segment_samples = 999; }, "batch_segment_samples"},
      {[](EstimatorOptions* o) { o->batch.threads = -1; }, "batch_threads"},
      {[](EstimatorOptions* o) { o->stuck_seconds = 0.0; }, "stuck_seconds"},
  };
  for (const auto& [spoil, key] : cases) {
    EstimatorOptions options;
    spoil(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << key;
    EXPECT_NE(error.find(key), std::string::npos) << error;
  }
}

TEST(EstimatorOptions, NamesReadBack) {
  for (MotionModelChoice c : {MotionModelChoice::kAuto, MotionModelChoice::kConstantVelocity,
                              MotionModelChoice::kConstantAcceleration,
                              MotionModelChoice::kLeaveOneOut}) {
    MotionModelChoice read = MotionModelChoice::kAuto;
    ASSERT_TRUE(ParseMotionModelChoice(MotionModelChoiceName(c), &read));
    EXPECT_EQ(read, c);
  }
  MotionModelChoice unchanged = MotionModelChoice::kConstantVelocity;
  EXPECT_FALSE(ParseMotionModelChoice("jerk", &unchanged));
  EXPECT_EQ(unchanged, MotionModelChoice::kConstantVelocity);
  EXPECT_STREQ(SolveTerminationName(SolveTermination::kNoDescent), "no descent");
}

}  // namespace
}  // namespace cradle
