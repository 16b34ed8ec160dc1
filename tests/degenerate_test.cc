// Degenerate and hard physics: the estimators stay finite, flag the affected
// rows, widen their uncertainty where information is lacking, and recover
// when good data returns.
#include <cmath>
#include <cstdio>
#include <initializer_list>

#include "cradle/evaluation.h"
#include "cradle/kinematics.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;
const EstimationMode kWindowModes[] = {EstimationMode::kOnline, EstimationMode::kFixedLag,
                                       EstimationMode::kBatch};

Scenario Substitute(double duration, double noise_deg) {
  Scenario s = testing::SubstituteScenario(duration, noise_deg * kDegree);
  s.theta1_rate.sines = {{0.35, 0.3, 3.14159}, {0.1, 0.9, 0.0}};
  s.theta2_rate.sines = {{0.4, 0.2, 0.0}, {0.1, 1.1, 1.0}};
  return s;
}

SimulationResult SimulateWithSeed3(const Scenario& s) {
  SimulationResult sim;
  std::string error;
  EXPECT_TRUE(Simulate(s, 3, &sim, &error)) << error;
  return sim;
}

StateTrajectory Estimate(const Model& model, const TactileLog& log, EstimationMode mode) {
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EXPECT_TRUE(EstimateLog(model, log, mode, EstimatorOptions(), &estimate, &report, &error))
      << EstimationModeName(mode) << ": " << error;
  return estimate;
}

void ExpectFinite(const StateTrajectory& estimate, const char* what) {
  for (const StateRow& row : estimate.rows) {
    for (int c = 0; c < kNumStateColumns; ++c) {
      ASSERT_TRUE(std::isfinite(row.value[c]) && std::isfinite(row.std[c]))
          << what << " t = " << row.t << " " << StateColumnName(c);
    }
  }
}

// RMS error of `columns` over rows with t in [from, to).
double RmsError(const StateTrajectory& estimate, const StateTrajectory& truth,
                std::initializer_list<int> columns, double from, double to) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    if (truth.rows[k].t < from || truth.rows[k].t >= to) continue;
    for (int c : columns) {
      const double e = estimate.rows[k].value[c] - truth.rows[k].value[c];
      sum += e * e;
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

// RMS of l's error over rows with t in [from, to).
double LError(const StateTrajectory& estimate, const StateTrajectory& truth, double from,
              double to) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    if (truth.rows[k].t < from || truth.rows[k].t >= to) continue;
    for (int c : {StateColumn::kL1, StateColumn::kL2}) {
      const double e = estimate.rows[k].value[c] - truth.rows[k].value[c];
      sum += e * e;
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

double MeanStd(const StateTrajectory& estimate, int column, double from, double to) {
  double sum = 0.0;
  int count = 0;
  for (const StateRow& row : estimate.rows) {
    if (row.t >= from && row.t < to) {
      sum += row.std[column];
      ++count;
    }
  }
  return sum / count;
}

double MaxStd(const StateTrajectory& estimate, int column, double from, double to) {
  double worst = 0.0;
  for (const StateRow& row : estimate.rows) {
    if (row.t >= from && row.t < to) worst = std::max(worst, row.std[column]);
  }
  return worst;
}

TEST(Degenerate, PassingThroughParallelLinks) {
  // Both contacts roll over the tops of the arms: the links pass through the
  // flat configuration, sin(theta2 - theta1) = 0, at t = 2.5 s.
  Scenario s = Substitute(5.0, 0.5);
  s.model.min_abs_sin = 1e-9;  // the truth exists on every row
  // Symmetric, so that l1 = l2 on every row; the samples straddle t = 2.5 s.
  s.initial_theta = Eigen::Vector2d(100.0 * kDegree, 80.0 * kDegree);
  s.sensor1.time_offset = s.sensor2.time_offset = 0.005;
  s.theta1_rate = RateProfile();
  s.theta2_rate = RateProfile();
  s.theta1_rate.constant = -4.0 * kDegree;
  s.theta2_rate.constant = 4.0 * kDegree;
  const SimulationResult sim = SimulateWithSeed3(s);
  Model model = s.model;
  model.min_abs_sin = kDefaultMinAbsSin;
  for (EstimationMode mode : kWindowModes) {
    const StateTrajectory estimate = Estimate(model, sim.log, mode);
    ExpectFinite(estimate, EstimationModeName(mode));
    int flagged = 0;
    for (const StateRow& row : estimate.rows) flagged += (row.flags & StateFlag::kSingular) ? 1 : 0;
    EXPECT_GT(flagged, 0) << EstimationModeName(mode);
    // Less is known about l at the singularity than away from it ...
    EXPECT_GT(MaxStd(estimate, StateColumn::kL1, 2.45, 2.55), 2.0 * MeanStd(estimate, StateColumn::kL1, 4.0, 4.5))
        << EstimationModeName(mode);
    // ... and the estimate recovers once the links are apart again.
    EXPECT_LT(LError(estimate, sim.truth, 4.0, 5.0), 3.0 * LError(estimate, sim.truth, 0.5, 1.5))
        << EstimationModeName(mode);
  }
}

TEST(Degenerate, ContactsAtTheLinkEndsAreHeldAndFlagged) {
  const Scenario s = Substitute(5.0, 1.0);
  const SimulationResult sim = SimulateWithSeed3(s);
  Model short_links = s.model;
  short_links.link_lengths = Eigen::Vector2d(0.35, 0.35);  // l2 reaches 0.47 in the truth
  for (EstimationMode mode : kWindowModes) {
    const StateTrajectory estimate = Estimate(short_links, sim.log, mode);
    ExpectFinite(estimate, EstimationModeName(mode));
    int flagged = 0, held = 0;
    double worst_eq11 = 0.0;
    for (const StateRow& row : estimate.rows) {
      const auto& v = row.value;
      EXPECT_LE(v[StateColumn::kL2], 0.35);
      flagged += (row.flags & StateFlag::kLinkEnd) ? 1 : 0;
      // Held at the bound by the active set (the constrained problem knows
      // l2 exactly) or just released from it.
      if (row.std[StateColumn::kL2] == 0.0) {
        ++held;
        EXPECT_EQ(v[StateColumn::kL2], 0.35) << "t = " << row.t;
      }
      if (v[StateColumn::kL2] < 0.35) continue;
      // At the bound eq. 11 still holds (the angles moved instead; a clamp
      // after the step would break it by the clamped amount).
      EXPECT_TRUE(row.flags & StateFlag::kLinkEnd) << "t = " << row.t;
      worst_eq11 = std::max(
          worst_eq11, PositionConstraint(v[StateColumn::kTheta1], v[StateColumn::kTheta2],
                                         v[StateColumn::kL1], v[StateColumn::kL2],
                                         short_links.arm_radius, short_links.arm_offset)
                          .cwiseAbs()
                          .maxCoeff());
    }
    EXPECT_GT(flagged, 20) << EstimationModeName(mode);
    EXPECT_GT(held, 20) << EstimationModeName(mode);
    // position_constraint_std is 1e-4 m; the true l2 is up to 0.12 m beyond the link.
    EXPECT_LT(worst_eq11, 1e-3) << EstimationModeName(mode);
  }
  // The direct solve does not bound l but flags the rows beyond the links.
  StateTrajectory direct = Estimate(short_links, sim.log, EstimationMode::kDirect);
  int flagged = 0;
  for (const StateRow& row : direct.rows) flagged += (row.flags & StateFlag::kLinkEnd) ? 1 : 0;
  EXPECT_GT(flagged, 20);
}

TEST(Degenerate, NoReadingsForHalfASecond) {
  const Scenario s = Substitute(5.0, 1.0);
  SimulationResult sim = SimulateWithSeed3(s);
  for (TactileSample& sample : sim.log.samples) {
    if (sample.t >= 2.0 && sample.t < 2.5) sample.theta1 = sample.theta2 = std::nan("");
  }
  for (EstimationMode mode : kWindowModes) {
    const StateTrajectory estimate = Estimate(s.model, sim.log, mode);
    ExpectFinite(estimate, EstimationModeName(mode));
    const double before = MaxStd(estimate, StateColumn::kTheta1, 1.0, 1.9);
    EXPECT_GT(MaxStd(estimate, StateColumn::kTheta1, 2.0, 2.5), 3.0 * before) << EstimationModeName(mode);
    EXPECT_LT(MaxStd(estimate, StateColumn::kTheta1, 3.0, 4.0), 2.0 * before) << EstimationModeName(mode);
    EXPECT_LT(LError(estimate, sim.truth, 3.0, 5.0), 3.0 * LError(estimate, sim.truth, 0.5, 2.0))
        << EstimationModeName(mode);
  }
}

TEST(Degenerate, BurstOfOutliers) {
  const Scenario s = Substitute(5.0, 1.0);
  SimulationResult sim = SimulateWithSeed3(s);
  int burst = 0;
  for (TactileSample& sample : sim.log.samples) {
    if (sample.t >= 2.0 && sample.t < 2.15) {
      sample.theta1 += 0.3;
      ++burst;
    }
  }
  for (EstimationMode mode : kWindowModes) {
    const StateTrajectory estimate = Estimate(s.model, sim.log, mode);
    ExpectFinite(estimate, EstimationModeName(mode));
    int flagged = 0;
    for (const StateRow& row : estimate.rows) {
      if (row.t >= 2.0 && row.t < 2.15) flagged += (row.flags & StateFlag::kOutlierTheta1) ? 1 : 0;
    }
    EXPECT_GE(flagged, burst / 2) << EstimationModeName(mode);
    EXPECT_LT(LError(estimate, sim.truth, 3.0, 5.0), 3.0 * LError(estimate, sim.truth, 0.5, 2.0))
        << EstimationModeName(mode);
    // During the burst itself: 15 readings in a row moved by 0.3 rad look
    // like a step of theta1, which the estimates follow in part (online
    // most: it cannot see the return). Their RMS error over the burst,
    // today (printed below) and without the robust loss (huber_width 0),
    // theta1 / l:
    //   online     0.2296 rad / 0.0424 m   without: 0.267 rad / 0.0495 m
    //   fixed-lag  0.0934 rad / 0.0216 m   without: 0.178 rad / 0.0367 m
    //   batch      0.0851 rad / 0.0199 m   without: 0.178 rad / 0.0367 m
    // Bounds about 9 % (online) and 16-18 % (offline) above today's: each
    // fails where the burst is taken in as readings.
    struct Bound {
      EstimationMode mode;
      double theta1, l;  // rad, m
    };
    const Bound bounds[] = {{EstimationMode::kOnline, 0.25, 0.046},
                            {EstimationMode::kFixedLag, 0.11, 0.025},
                            {EstimationMode::kBatch, 0.10, 0.023}};
    const double theta_in_burst = RmsError(estimate, sim.truth, {StateColumn::kTheta1}, 2.0, 2.15);
    const double l_in_burst = LError(estimate, sim.truth, 2.0, 2.15);
    const double l_before = LError(estimate, sim.truth, 0.5, 2.0);
    for (const Bound& bound : bounds) {
      if (bound.mode != mode) continue;
      EXPECT_LT(theta_in_burst, bound.theta1) << EstimationModeName(mode);
      EXPECT_LT(l_in_burst, bound.l) << EstimationModeName(mode);
    }
    std::printf("burst, %s: RMS error in the burst theta1 %.4g rad, l %.4g m (l before it "
                "%.3g m)\n",
                EstimationModeName(mode), theta_in_burst, l_in_burst, l_before);
  }
}

TEST(Degenerate, StuckSensorIsFlagged) {
  const Scenario s = Substitute(8.0, 1.0);
  SimulationResult sim = SimulateWithSeed3(s);
  double frozen = 0.0;
  for (TactileSample& sample : sim.log.samples) {
    if (sample.t < 2.0) frozen = sample.theta2;
    if (sample.t >= 2.0 && sample.t < 5.0) sample.theta2 = frozen;
  }
  for (EstimationMode mode : kWindowModes) {
    const StateTrajectory estimate = Estimate(s.model, sim.log, mode);
    ExpectFinite(estimate, EstimationModeName(mode));
    for (const StateRow& row : estimate.rows) {
      const bool expected = row.t >= 4.0 && row.t < 5.0;  // frozen for 2 s and more
      const bool clear = row.t < 3.9 || row.t >= 5.0;
      if (expected) {
        EXPECT_TRUE(row.flags & StateFlag::kSensorStuck) << row.t;
      }
      if (clear) {
        EXPECT_FALSE(row.flags & StateFlag::kSensorStuck) << row.t;
      }
    }
    EXPECT_LT(LError(estimate, sim.truth, 6.0, 8.0), 3.0 * LError(estimate, sim.truth, 0.5, 2.0))
        << EstimationModeName(mode);
  }
}

}  // namespace
}  // namespace cradle
