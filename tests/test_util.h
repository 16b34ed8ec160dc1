// Helpers shared by the tests: scratch directories and small files.
#ifndef CRADLE_TESTS_TEST_UTIL_H_
#define CRADLE_TESTS_TEST_UTIL_H_

#include <string>
#include <utility>
#include <vector>

#include "cradle/scenario.h"
#include "cradle/simulator.h"

namespace cradle {
namespace testing {

// A fresh, empty directory for this test (removed by the next run).
std::string ScratchDir();

void WriteText(const std::string& path, const std::string& text);
std::string ReadText(const std::string& path);
bool FileExists(const std::string& path);

// Runs a shell command; returns its exit code (-1 if killed) and fills
// *output with what it printed on stdout.
int RunCommand(const std::string& command, std::string* output);

// `text` with each pair's first string replaced once by its second; a first
// string the text lacks fails the test.
std::string ReplacedOnce(std::string text,
                         const std::vector<std::pair<std::string, std::string>>& replacements);

// Path of a bundled file in data/.
std::string DataPath(const std::string& name);

// The substitute geometry of data/ (r_a = 0.1 m, r_rl = (-0.6, 0) m,
// a = 0.8 m, theta(0) = (135, 45) deg) and no motion; the model's sensor std
// and the simulated Gaussian noise are both theta_std (rad).
Scenario SubstituteScenario(double duration, double theta_std);

// Both angles moving as white-noise-acceleration processes of PSD q
// (rad^2/s^3), what the motion prior assumes: 1.5 s at 200 Hz.
Scenario RandomMotionScenario(double q, double theta_std);

// Loads data/<name> and simulates it with its own seed; fails the test on error.
SimulationResult SimulateBundled(const std::string& name, Scenario* scenario = nullptr);

}  // namespace testing
}  // namespace cradle

#endif  // CRADLE_TESTS_TEST_UTIL_H_
