#include "test_util.h"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "gtest/gtest.h"

namespace cradle {
namespace testing {

std::string ScratchDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  // One directory per process: two test runs on one machine (a second
  // build's, a sanitizer build's) must not share files.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("cradle_tests_" + std::to_string(static_cast<long>(getpid()))) /
      (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

bool FileExists(const std::string& path) { return std::filesystem::exists(path); }

std::string ReplacedOnce(std::string text,
                         const std::vector<std::pair<std::string, std::string>>& replacements) {
  for (const auto& [from, to] : replacements) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  return text;
}

std::string DataPath(const std::string& name) { return std::string(CRADLE_DATA_DIR) + "/" + name; }

Scenario SubstituteScenario(double duration, double theta_std) {
  Scenario s;
  s.model.arm_radius = 0.10;
  s.model.arm_offset = Eigen::Vector2d(-0.60, 0.0);
  s.model.link_lengths = Eigen::Vector2d(0.80, 0.80);
  s.model.theta_std = theta_std;
  s.duration = duration;
  s.initial_theta = Eigen::Vector2d(2.356194490192345, 0.7853981633974483);
  s.noise.theta_std = theta_std;
  return s;
}

Scenario RandomMotionScenario(double q, double theta_std) {
  Scenario s = SubstituteScenario(1.5, theta_std);
  s.theta1_rate.random_psd = q;
  s.theta2_rate.random_psd = q;
  s.sensor1.rate_hz = s.sensor2.rate_hz = 200.0;
  return s;
}

SimulationResult SimulateBundled(const std::string& name, Scenario* scenario_out) {
  Scenario scenario;
  std::string error;
  EXPECT_TRUE(LoadScenario(DataPath(name), &scenario, &error)) << error;
  SimulationResult result;
  EXPECT_TRUE(Simulate(scenario, scenario.seed, &result, &error)) << error;
  if (scenario_out != nullptr) *scenario_out = scenario;
  return result;
}

int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer;
  output->clear();
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output->append(buffer.data(), n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace testing
}  // namespace cradle
