// Helpers shared by the tests: scratch directories and small files.
#ifndef CRADLE_TESTS_TEST_UTIL_H_
#define CRADLE_TESTS_TEST_UTIL_H_

#include <string>

#include "cradle/scenario.h"
#include "cradle/simulator.h"

namespace cradle {
namespace testing {

// A fresh, empty directory for this test (removed by the next run).
std::string ScratchDir();

void WriteText(const std::string& path, const std::string& text);
std::string ReadText(const std::string& path);
bool FileExists(const std::string& path);

// Path of a bundled file in data/.
std::string DataPath(const std::string& name);

// Loads data/<name> and simulates it with its own seed; fails the test on error.
SimulationResult SimulateBundled(const std::string& name, Scenario* scenario = nullptr);

}  // namespace testing
}  // namespace cradle

#endif  // CRADLE_TESTS_TEST_UTIL_H_
