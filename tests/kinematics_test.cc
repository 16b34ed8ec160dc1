#include "cradle/kinematics.h"

#include <cmath>
#include <string>

#include "ceres/autodiff_cost_function.h"
#include "ceres/numeric_diff_cost_function.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

constexpr double kRadius = 0.10;
const Eigen::Vector2d kOffset(-0.60, 0.0);

// Eq. 11 as a cost functor over (theta1, theta2, l1, l2).
struct PositionFunctor {
  template <typename T>
  bool operator()(const T* const theta, const T* const l, T* residual) const {
    const Vector2<T> r = PositionConstraint(theta[0], theta[1], l[0], l[1], kRadius,
                                            Vector2<T>(kOffset.cast<T>()));
    residual[0] = r(0);
    residual[1] = r(1);
    return true;
  }
};

// Eq. 17 as a cost functor over (theta, l, theta_dot, l_dot), arms moving.
struct VelocityFunctor {
  template <typename T>
  bool operator()(const T* const theta, const T* const l, const T* const theta_dot,
                  const T* const l_dot, T* residual) const {
    const Vector2<T> offset_dot(T(0.03), T(-0.02));
    const Vector2<T> r = VelocityConstraint(theta[0], theta[1], l[0], l[1], theta_dot[0],
                                            theta_dot[1], l_dot[0], l_dot[1], kRadius, offset_dot);
    residual[0] = r(0);
    residual[1] = r(1);
    return true;
  }
};

// Largest difference between the Jacobians of two cost functions at x.
double MaxJacobianDifference(const ceres::CostFunction& a, const ceres::CostFunction& b,
                             const std::vector<const double*>& x) {
  const auto& sizes = a.parameter_block_sizes();
  const int m = a.num_residuals();
  std::vector<std::vector<double>> ja(sizes.size()), jb(sizes.size());
  std::vector<double*> pa, pb;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    ja[i].resize(static_cast<std::size_t>(m * sizes[i]));
    jb[i].resize(ja[i].size());
    pa.push_back(ja[i].data());
    pb.push_back(jb[i].data());
  }
  std::vector<double> ra(static_cast<std::size_t>(m)), rb(ra.size());
  EXPECT_TRUE(a.Evaluate(x.data(), ra.data(), pa.data()));
  EXPECT_TRUE(b.Evaluate(x.data(), rb.data(), pb.data()));
  double worst = 0.0;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    for (std::size_t j = 0; j < ja[i].size(); ++j) {
      worst = std::max(worst, std::abs(ja[i][j] - jb[i][j]));
    }
  }
  return worst;
}

TEST(Kinematics, ResidualsVanishOnSimulatedTruth) {
  for (const char* name : {"paper_case1.yaml", "paper_case2.yaml", "paper_case3.yaml",
                           "paper_velocity.yaml", "sample.yaml", "sample_async.yaml"}) {
    Scenario scenario;
    const SimulationResult sim = testing::SimulateBundled(name, &scenario);
    ASSERT_FALSE(sim.truth.rows.empty()) << name;
    double worst_position = 0.0, worst_velocity = 0.0;
    for (std::size_t k = 0; k < sim.truth.rows.size(); ++k) {
      const auto& v = sim.truth.rows[k].value;
      const TactileSample& s = sim.log.samples[k];
      const Eigen::Vector2d offset = s.has_arm_offset() ? s.arm_offset : scenario.model.arm_offset;
      const double t = s.t;
      const Eigen::Vector2d offset_dot =
          scenario.arm_offset_moves
              ? Eigen::Vector2d(scenario.arm_offset_x_rate.Rate(t), scenario.arm_offset_y_rate.Rate(t))
              : Eigen::Vector2d::Zero();
      worst_position = std::max(
          worst_position, PositionConstraint(v[StateColumn::kTheta1], v[StateColumn::kTheta2], v[StateColumn::kL1], v[StateColumn::kL2], scenario.model.arm_radius, offset)
                              .cwiseAbs()
                              .maxCoeff());
      worst_velocity = std::max(
          worst_velocity,
          VelocityConstraint(v[StateColumn::kTheta1], v[StateColumn::kTheta2], v[StateColumn::kL1], v[StateColumn::kL2], v[StateColumn::kTheta1Dot], v[StateColumn::kTheta2Dot],
                             v[StateColumn::kL1Dot], v[StateColumn::kL2Dot], scenario.model.arm_radius, offset_dot)
              .cwiseAbs()
              .maxCoeff());
    }
    EXPECT_LT(worst_position, 1e-14) << name;
    EXPECT_LT(worst_velocity, 1e-13) << name;
  }
}

TEST(Kinematics, AutodiffJacobiansMatchNumericDifferences) {
  ceres::AutoDiffCostFunction<PositionFunctor, 2, 2, 2> position_auto(new PositionFunctor);
  ceres::NumericDiffCostFunction<PositionFunctor, ceres::CENTRAL, 2, 2, 2> position_numeric(
      new PositionFunctor);
  ceres::AutoDiffCostFunction<VelocityFunctor, 2, 2, 2, 2, 2> velocity_auto(new VelocityFunctor);
  ceres::NumericDiffCostFunction<VelocityFunctor, ceres::CENTRAL, 2, 2, 2, 2, 2>
      velocity_numeric(new VelocityFunctor);
  // Points across the working range, away from the singularity.
  for (const Eigen::Vector2d& theta :
       {Eigen::Vector2d(2.356, 0.785), Eigen::Vector2d(1.9, 1.2), Eigen::Vector2d(2.8, 0.3)}) {
    const double l[2] = {0.3, 0.25}, theta_dot[2] = {-0.4, 0.7}, l_dot[2] = {0.05, -0.02};
    EXPECT_LT(MaxJacobianDifference(position_auto, position_numeric, {theta.data(), l}), 1e-8);
    EXPECT_LT(MaxJacobianDifference(velocity_auto, velocity_numeric,
                                    {theta.data(), l, theta_dot, l_dot}),
              1e-8);
  }
}

TEST(Kinematics, SolvesRecoverTheConfiguration) {
  // The substitute geometry of data/ at (135, 45) deg: l1 = l2 = (0.6 - 0.1 sqrt2) / sqrt2.
  Eigen::Vector2d l;
  std::string error;
  ASSERT_TRUE(SolveLinkLengths(2.356194490192345, 0.7853981633974483, kRadius, kOffset,
                               kDefaultMinAbsSin, &l, &error))
      << error;
  EXPECT_NEAR(l(0), (0.6 - 0.1 * std::sqrt(2.0)) / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(l(1), (0.6 - 0.1 * std::sqrt(2.0)) / std::sqrt(2.0), 1e-15);
  // Both branches (eqs. 7 and 8) reach the same joint.
  const Eigen::Vector2d p_right = JointFromRightArm(2.356194490192345, l(0), kRadius);
  const Eigen::Vector2d p_left = JointFromLeftArm(0.7853981633974483, l(1), kRadius, kOffset);
  EXPECT_LT((p_right - p_left).norm(), 1e-15);
  // A velocity solve satisfies eq. 17.
  Eigen::Vector2d l_dot;
  ASSERT_TRUE(SolveLinkVelocities(2.2, 0.9, 0.3, 0.35, -0.5, 0.4, kRadius,
                                  Eigen::Vector2d(0.01, 0.02), kDefaultMinAbsSin, &l_dot));
  EXPECT_LT(VelocityConstraint(2.2, 0.9, 0.3, 0.35, -0.5, 0.4, l_dot(0), l_dot(1), kRadius,
                               Eigen::Vector2d(0.01, 0.02))
                .cwiseAbs()
                .maxCoeff(),
            1e-15);
}

TEST(Kinematics, SingularGeometryIsReportedNotReturned) {
  Eigen::Vector2d l(7.0, 7.0), l_dot(7.0, 7.0);
  std::string error;
  // Parallel links: theta2 = theta1 and theta2 = theta1 + pi.
  for (const double theta2 : {1.0, 1.0 + 3.14159265358979, 1.0 + 0.5 * kDefaultMinAbsSin}) {
    EXPECT_FALSE(SolveLinkLengths(1.0, theta2, kRadius, kOffset, kDefaultMinAbsSin, &l, &error));
    EXPECT_NE(error.find("singular"), std::string::npos) << error;
    EXPECT_FALSE(SolveLinkVelocities(1.0, theta2, 0.3, 0.3, 0.1, 0.1, kRadius,
                                     Eigen::Vector2d(0.0, 0.0), kDefaultMinAbsSin, &l_dot));
  }
  EXPECT_EQ(l, Eigen::Vector2d(7.0, 7.0));  // untouched, no inf/NaN written
  EXPECT_EQ(l_dot, Eigen::Vector2d(7.0, 7.0));
  EXPECT_FALSE(SolveLinkLengths(std::nan(""), 1.0, kRadius, kOffset, kDefaultMinAbsSin, &l, &error));
  EXPECT_NE(error.find("not finite"), std::string::npos);
}

TEST(Kinematics, ObjectPoseHasTheLinkLengths) {
  const Eigen::Vector2d links(0.8, 0.7);
  Eigen::Vector2d l;
  ASSERT_TRUE(SolveLinkLengths(2.2, 0.9, kRadius, kOffset, kDefaultMinAbsSin, &l, nullptr));
  const ObjectPose pose = ComputeObjectPose(2.2, 0.9, l(0), l(1), kRadius, kOffset, links);
  EXPECT_NEAR((pose.joint - pose.free_end1).norm(), links(0), 1e-14);
  EXPECT_NEAR((pose.joint - pose.free_end2).norm(), links(1), 1e-14);
  EXPECT_NEAR((pose.joint - pose.contact1).norm(), l(0), 1e-14);
  EXPECT_NEAR((pose.joint - pose.contact2).norm(), l(1), 1e-14);
  EXPECT_NEAR(pose.contact1.norm(), kRadius, 1e-15);
  EXPECT_NEAR((pose.contact2 - kOffset).norm(), kRadius, 1e-15);
  // Each link is tangent to its arm at the contact.
  EXPECT_NEAR((pose.joint - pose.contact1).dot(pose.contact1), 0.0, 1e-14);
  EXPECT_NEAR((pose.joint - pose.contact2).dot(pose.contact2 - kOffset), 0.0, 1e-14);
}

TEST(Kinematics, SlipFollowsEquations12And18) {
  const Eigen::Vector2d d = Slip<double>(Eigen::Vector2d(0.02, -0.01), Eigen::Vector2d(0.3, 0.2), kRadius);
  EXPECT_DOUBLE_EQ(d(0), 0.02 + kRadius * 0.3);
  EXPECT_DOUBLE_EQ(d(1), -0.01 - kRadius * 0.2);
  // Pure rolling (eq. 4): dl = -r_a dtheta on link 1 gives no slip.
  // (Not exactly 0 where the compiler fuses the multiply-add.)
  EXPECT_NEAR(Slip<double>(Eigen::Vector2d(-kRadius * 0.3, 0.0), Eigen::Vector2d(0.3, 0.0), kRadius)(0), 0.0, 1e-17);
  const Eigen::Vector2d d_dot = SlipRate<double>(Eigen::Vector2d(0.1, 0.2), Eigen::Vector2d(-1.0, 2.0), kRadius);
  EXPECT_DOUBLE_EQ(d_dot(0), 0.1 - kRadius);
  EXPECT_DOUBLE_EQ(d_dot(1), 0.2 - 2.0 * kRadius);
}

}  // namespace
}  // namespace cradle
