// libFuzzer target: the YAML model and scenario loaders, and the simulator
// on any scenario that loads (when small enough to simulate quickly).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "cradle/model.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  cradle::Model model;
  if (cradle::ParseModelText(text, "fuzz.yaml", &model, &error)) {
    if (!model.IsValid(nullptr)) __builtin_trap();  // a loaded model is valid
  } else if (error.empty()) {
    __builtin_trap();
  }
  cradle::Scenario scenario;
  if (!cradle::ParseScenarioText(text, "fuzz.yaml", &scenario, &error)) {
    if (error.empty()) __builtin_trap();
    return 0;
  }
  const double samples =
      scenario.duration * (scenario.sensor1.rate_hz + scenario.sensor2.rate_hz);
  const double euler_steps = scenario.duration / scenario.euler_step;
  if (samples > 2e4 || euler_steps > 2e5) return 0;
  cradle::SimulationResult result;
  if (cradle::Simulate(scenario, 1, &result, &error)) {
    for (const cradle::StateRow& row : result.truth.rows) {
      for (double v : row.value) {
        if (!std::isfinite(v)) __builtin_trap();  // no NaN passed off as a number
      }
    }
  }
  return 0;
}
