// The accuracy benchmarks' truth-tuned references (accuracy_benchmark.cc
// describes them in full): per angle a Kalman filter (+ RTS smoother) of a
// constant-velocity or constant-acceleration model on the row timeline,
// mapped through eqs. 11, 12, 17, 18 and 7, the order and per-angle PSDs
// picked on the ground truth per group and run. Any two-link object on two
// arms of one radius: the paper's, or the contacted part of an object of N
// links (person_cells.cc).
#ifndef CRADLE_BENCHMARKS_TRUTH_REFERENCE_H_
#define CRADLE_BENCHMARKS_TRUTH_REFERENCE_H_

#include <array>
#include <vector>

#include "cradle/evaluation.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"

namespace cradle {
namespace benchmarks {

// The groups scored (cradle::Evaluate's names), in this order.
inline const char* const kGroups[] = {"l", "l_dot", "d", "d_dot", "theta_dot", "p3"};
inline constexpr int kNumGroups = 6;
inline constexpr int kThetaDotGroup = 4;

inline constexpr int kNumOrders = 2;
inline const char* const kOrderNames[kNumOrders] = {"CV", "CA"};
inline constexpr int kGridSize = 61;  // log-spaced, 6 points per decade

// Per group, the reference's smallest RMSE over order and per-angle PSDs and
// the order that reached it; per order its best RMSE and grid indices.
struct ReferenceResult {
  // theta_dot's NEES and coverage by the winning tracks' own std (the
  // model's claim of its error, as cradle's std is).
  cradle::ErrorMetrics theta_dot;
  std::array<double, kNumGroups> rmse;
  std::array<int, kNumGroups> order;
  std::array<std::array<double, kNumGroups>, kNumOrders> order_rmse;
  std::array<std::array<std::array<int, 2>, kNumGroups>, kNumOrders> index;
};

// [0]: the smoother, [1]: the filter, of `sim`'s log (theta1, theta2) scored
// against its truth, `scenario.model` the paper's object's geometry and
// `scenario.noise` the readings' noise. With `exhaustive` every pair of PSDs,
// else a coarse-to-fine search (accuracy_benchmark.cc).
std::array<ReferenceResult, 2> Reference(const cradle::Scenario& scenario,
                                         const cradle::SimulationResult& sim, bool exhaustive);

// One angle's truth-tuned RTS smoothers, for objects on any number of arms
// (three_arms_cells.cc): theta and theta_dot per row of the order and PSD
// (the grid above) with the smallest RMSE of theta against `truth_theta`
// (`by_theta`: for the positions) and of theta_dot against
// `truth_theta_dot` (`by_rate`: for the rates). `readings`: per row, NaN
// where none; `reading_variance` the noise the simulation drew.
struct AngleSmoothed {
  std::vector<double> theta, theta_dot;
};
void TruthTunedAngleSmoothers(const std::vector<double>& t, const std::vector<double>& readings,
                              double reading_variance, const std::vector<double>& truth_theta,
                              const std::vector<double>& truth_theta_dot, AngleSmoothed* by_theta,
                              AngleSmoothed* by_rate);

// The fast mapping of the search and the library's disagreeing so far (a
// bug when non-zero).
int FastMappingMismatches();

}  // namespace benchmarks
}  // namespace cradle

#endif  // CRADLE_BENCHMARKS_TRUTH_REFERENCE_H_
