// HangingAngles (model/chain_statics.h): where the links no arm touches hang.
#include <cmath>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "model/chain_statics.h"
#include "test_util.h"

namespace cradle {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The bundled person at rest: its contacted links' configuration from two
// angles, the shank (before the contacted links) and the head (after).
struct Person {
  Model model;
  internal::ChainGeometry geometry;
  StateLayout layout;
  std::vector<double> theta = {2.356194490192345, 0.7853981633974483}, l = {0.0, 0.0};
  Person() {
    std::string error;
    EXPECT_TRUE(LoadModel(testing::DataPath("person.yaml"), &model, &error)) << error;
    geometry = internal::ChainGeometryOfModel(model);
    EXPECT_TRUE(StateLayout::Create(model.topology(), &layout, &error)) << error;
    EXPECT_TRUE(internal::SolveContactLengths(geometry, theta.data(), 0.0, l.data(), &error))
        << error;
  }
};

// Frictionless joints leave a link along gravity: the shank, before the
// contacted links, points up from its free end to the knee; the head down.
TEST(ChainStatics, FrictionlessLinksHangAlongGravity) {
  Person person;
  person.model.chain.joint_stiffness.assign(3, 0.0);
  std::vector<double> angles;
  std::string error;
  ASSERT_TRUE(internal::HangingAngles(person.model, person.geometry, person.layout, person.theta,
                                      person.l, &angles, &error))
      << error;
  ASSERT_EQ(angles.size(), 2u);
  EXPECT_NEAR(angles[0], kPi / 2, 1e-15);
  EXPECT_NEAR(angles[1], -kPi / 2, 1e-15);
}

// A stiff neck holds the head where k (phi_head - phi_torso - rest) balances
// the head's weight about the neck: the moment, computed here, vanishes; a
// stiffer neck holds it nearer the torso's line.
TEST(ChainStatics, AStiffJointBalancesTheWeightBeyondIt) {
  Person person;
  const ModelChain& chain = person.model.chain;
  std::vector<double> angles;
  std::string error;
  ASSERT_TRUE(internal::HangingAngles(person.model, person.geometry, person.layout, person.theta,
                                      person.l, &angles, &error))
      << error;
  const std::vector<double> phi =
      internal::LinkAngles(person.geometry, person.theta.data(), angles.data());
  const double bend = internal::WrapAngle(phi[3] - phi[2] - chain.joint_rest_angle[2]);
  const Eigen::Vector2d com = chain.centers_of_mass[3] * internal::Normal(phi[3]);
  const double moment =
      -chain.joint_stiffness[2] * bend + internal::Cross<double>(com, chain.link_masses[3] * chain.gravity);
  EXPECT_NEAR(moment, 0.0, 1e-9);
  EXPECT_GT(std::abs(bend), 0.01);
  Person stiffer;
  stiffer.model.chain.joint_stiffness[2] *= 10.0;
  std::vector<double> stiffer_angles;
  ASSERT_TRUE(internal::HangingAngles(stiffer.model, stiffer.geometry, stiffer.layout,
                                      stiffer.theta, stiffer.l, &stiffer_angles, &error))
      << error;
  const double stiffer_bend = internal::WrapAngle(
      internal::LinkAngles(stiffer.geometry, stiffer.theta.data(), stiffer_angles.data())[3] -
      phi[2]);
  EXPECT_LT(std::abs(stiffer_bend), std::abs(bend));
}

}  // namespace
}  // namespace cradle
