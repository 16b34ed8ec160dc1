// Test helpers for objects of N links on M arms: the bundled scenarios with
// another noise section, their simulation and its log.
#ifndef CRADLE_TESTS_CHAIN_SCENARIO_UTIL_H_
#define CRADLE_TESTS_CHAIN_SCENARIO_UTIL_H_

#include <string>

#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace testing {

// The noise section of data/person.yaml and data/three_arms.yaml.
inline constexpr char kBundledChainNoise[] =
    "  noise:\n"
    "    theta_std: 0.01745\n"
    "    outlier_fraction: 0.02\n"
    "    outlier_amplitude: 0.2\n"
    "    dropout_fraction: 0.05\n";

// A bundled N-link scenario with its noise section replaced by `noise`.
inline Scenario ChainScenarioWithNoise(const std::string& name, const std::string& noise) {
  std::string text = ReadText(DataPath(name));
  const std::size_t at = text.find(kBundledChainNoise);
  EXPECT_NE(at, std::string::npos) << name;
  if (at != std::string::npos) text.replace(at, sizeof(kBundledChainNoise) - 1, noise);
  Scenario scenario;
  std::string error;
  EXPECT_TRUE(ParseScenarioText(text, name, &scenario, &error)) << error;
  return scenario;
}

inline ChainSimulationResult SimulatedChain(const Scenario& scenario, unsigned long long seed) {
  ChainSimulationResult result;
  std::string error;
  EXPECT_TRUE(SimulateChain(scenario, seed, &result, &error)) << error;
  return result;
}

// The paper's object (its links, arms and skins' std) written as two links
// on two arms.
inline Model PapersObjectAsChain(const Model& paper) {
  Model chain;
  chain.chain.link_lengths = {paper.link_lengths(0), paper.link_lengths(1)};
  ModelContact first, second;
  first.link = 0;
  first.side = 1;
  first.radius = paper.arm_radius;
  second.link = 1;
  second.side = -1;
  second.radius = paper.arm_radius;
  second.offset = paper.arm_offset;
  chain.chain.contacts = {first, second};
  chain.chain.joint_stiffness = {0.0};
  chain.chain.joint_rest_angle = {0.0};
  chain.theta_std = paper.theta_std;
  chain.min_abs_sin = paper.min_abs_sin;
  return chain;
}

// The simulation's readings as the log a user would read.
inline TactileLog ChainLogOf(const ChainSimulationResult& result) {
  TactileLog log;
  log.contacts = result.layout.contacts();
  for (std::size_t row = 0; row < result.t.size(); ++row) {
    TactileSample sample;
    sample.t = result.t[row];
    double* theta[] = {&sample.theta1, &sample.theta2, &sample.theta3, &sample.theta4};
    for (int k = 0; k < log.contacts; ++k) *theta[k] = result.theta[row][k];
    log.samples.push_back(sample);
  }
  return log;
}

}  // namespace testing
}  // namespace cradle

#endif  // CRADLE_TESTS_CHAIN_SCENARIO_UTIL_H_
