#include "test_util.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "gtest/gtest.h"

namespace cradle {
namespace testing {

std::string ScratchDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "cradle_tests" /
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

std::string DataPath(const std::string& name) { return std::string(CRADLE_DATA_DIR) + "/" + name; }

SimulationResult SimulateBundled(const std::string& name, Scenario* scenario_out) {
  Scenario scenario;
  std::string error;
  EXPECT_TRUE(LoadScenario(DataPath(name), &scenario, &error)) << error;
  SimulationResult result;
  EXPECT_TRUE(Simulate(scenario, scenario.seed, &result, &error)) << error;
  if (scenario_out != nullptr) *scenario_out = scenario;
  return result;
}

}  // namespace testing
}  // namespace cradle
