#include "solver/consider_covariance.h"

#include <cmath>
#include <string>
#include <vector>

#include "cradle/evaluation.h"
#include "cradle/log_estimator.h"
#include "cradle/motion_prior.h"
#include "cradle/simulator.h"
#include "cradle/window_estimator.h"
#include "gtest/gtest.h"
#include "solver/estimate_row.h"
#include "test_util.h"
#include "util/random.h"

namespace cradle {
namespace {

using internal::CalibrationSensitivity;
using internal::ConsiderCovariance;
using internal::StateOfRow;

constexpr EstimationMode kModes[] = {EstimationMode::kDirect, EstimationMode::kOnline,
                                     EstimationMode::kFixedLag, EstimationMode::kBatch};

// Both angles rolling, clear of the singular configuration: 1 s at 100 Hz.
Scenario Rolling(double theta_std) {
  Scenario s = testing::SubstituteScenario(1.0, theta_std);
  s.theta1_rate.constant = -0.3;
  s.theta2_rate.sines = {{0.4, 0.5, 0.0}};
  return s;
}

StateTrajectory Estimate(const Model& model, const TactileLog& log, EstimationMode mode) {
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EXPECT_TRUE(EstimateLog(model, log, mode, EstimatorOptions(), &estimate, &report, &error))
      << error;
  return estimate;
}

// The sensitivity is what the estimator itself does when the geometry or the
// skins' zero changes: estimating again with r_a + eps (or x_rl + eps,
// y_rl + eps), or on readings minus eps (the truth behind readings from a
// skin biased by eps), moves l, l_dot and d by S eps, signs included.
TEST(ConsiderCovariance, SensitivityIsTheEstimatorsOwnResponse) {
  const Scenario scenario = Rolling(1e-4);
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  const double eps = 1e-3;  // m or rad: well inside the linear range
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    const StateTrajectory base = Estimate(scenario.model, sim.log, mode);
    ASSERT_EQ(base.rows.size(), sim.log.samples.size());
    ConsiderCovariance tolerance(scenario.model);
    tolerance.SetOrigin(base.rows[0]);
    for (int parameter = 0; parameter < internal::kCalibrationParameterCount; ++parameter) {
      Model model = scenario.model;
      TactileLog log = sim.log;
      if (parameter == 0) model.arm_radius += eps;
      if (parameter == 1) model.arm_offset(0) += eps;
      if (parameter == 2) model.arm_offset(1) += eps;
      for (TactileSample& s : log.samples) {
        if (parameter == 3) s.theta1 -= eps;
        if (parameter == 4) s.theta2 -= eps;
      }
      const StateTrajectory moved = Estimate(model, log, mode);
      ASSERT_EQ(moved.rows.size(), base.rows.size());
      // Rows past the start, where the estimates have settled.
      for (std::size_t k = 20; k < base.rows.size(); k += 10) {
        const StateVector x = StateOfRow(base.rows[k]);
        CalibrationSensitivity s;
        ASSERT_TRUE(tolerance.Sensitivity(x, &s));
        const StateVector response = (StateOfRow(moved.rows[k]) - x) / eps;
        for (int i : {StateIndex::kTheta, StateIndex::kTheta + 1, StateIndex::kL,
                      StateIndex::kL + 1, StateIndex::kLDot, StateIndex::kLDot + 1,
                      StateIndex::kSlip, StateIndex::kSlip + 1}) {
          EXPECT_NEAR(response(i), s(i, parameter), 0.02 * std::abs(s(i, parameter)) + 2e-3)
              << EstimationModeName(mode) << ", parameter " << parameter << ", row " << k
              << ", state entry " << i;
        }
      }
    }
  }
}

// Tolerances widen the std and leave every estimate as it was; at d's
// origin, the log's first row, they add nothing to d.
TEST(ConsiderCovariance, WidensTheStdOnlyInEveryMode) {
  const Scenario scenario = Rolling(0.005);
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 2, &sim, &error)) << error;
  Model tolerant = scenario.model;
  tolerant.arm_radius_std = 0.002;
  tolerant.arm_offset_std = Eigen::Vector2d(0.005, 0.003);
  tolerant.theta_bias_std = 0.01;
  for (EstimationMode mode : kModes) {
    const StateTrajectory exact = Estimate(scenario.model, sim.log, mode);
    const StateTrajectory widened = Estimate(tolerant, sim.log, mode);
    ASSERT_EQ(exact.rows.size(), widened.rows.size());
    for (std::size_t k = 0; k < exact.rows.size(); ++k) {
      for (int c = 0; c < kNumStateColumns; ++c) {
        ASSERT_EQ(exact.rows[k].value[c], widened.rows[k].value[c])
            << EstimationModeName(mode) << " row " << k << " column " << StateColumnName(c);
        ASSERT_GE(widened.rows[k].std[c], exact.rows[k].std[c])
            << EstimationModeName(mode) << " row " << k << " column " << StateColumnName(c);
      }
      for (int c : {StateColumn::kTheta1, StateColumn::kTheta2}) {
        EXPECT_GE(widened.rows[k].std[c], tolerant.theta_bias_std);
      }
      if (k > 0) {
        // l's bias from 5 mm of offset is millimetres: far above its noise.
        EXPECT_GT(widened.rows[k].std[StateColumn::kL1], exact.rows[k].std[StateColumn::kL1] + 1e-3);
      }
    }
    if (mode != EstimationMode::kDirect) {
      for (int c : {StateColumn::kD1, StateColumn::kD2}) {
        EXPECT_EQ(widened.rows[0].std[c], exact.rows[0].std[c]) << EstimationModeName(mode);
      }
    }
  }
}

// The online API's estimates and covariances carry the tolerances as the
// log estimator's rows do.
TEST(ConsiderCovariance, WindowEstimatorCovarianceIncludesThem) {
  const Scenario scenario = Rolling(0.005);
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  Model tolerant = scenario.model;
  tolerant.arm_offset_std = Eigen::Vector2d(0.005, 0.005);
  WindowEstimator exact(scenario.model, EstimatorOptions());
  WindowEstimator widened(tolerant, EstimatorOptions());
  for (const TactileSample& sample : sim.log.samples) {
    ASSERT_TRUE(exact.Update(sample, &error)) << error;
    ASSERT_TRUE(widened.Update(sample, &error)) << error;
    SampleEstimate a, b;
    ASSERT_TRUE(exact.CalculateEstimate(&a));
    ASSERT_TRUE(widened.CalculateEstimate(&b));
    ASSERT_EQ(a.state, b.state);
    const double added = b.covariance(StateIndex::kL, StateIndex::kL) -
                         a.covariance(StateIndex::kL, StateIndex::kL);
    EXPECT_GT(added, 1e-6);  // (1 mm)^2: l moves with x_rl about one for one
    EXPECT_NEAR(b.row.std[StateColumn::kL1], std::sqrt(b.covariance(StateIndex::kL, StateIndex::kL)),
                1e-12);
  }
}

// Monte Carlo over geometries drawn from the tolerances: with them stated,
// l's and p3's std cover the errors (pooled NEES near 1); without, they do
// not. The bias is one draw per run, so the pooled NEES scatters like a
// mean of 60 chi-square(1) draws (std 0.18): [0.5, 1.6] is about three of
// those from 1 on the low side and beyond on the high side.
TEST(ConsiderCovariance, StdCoversGeometryDrawnFromTheTolerances) {
  Scenario scenario = Rolling(0.005);
  Model stated = scenario.model;
  stated.arm_radius_std = 0.002;
  stated.arm_offset_std = Eigen::Vector2d(0.005, 0.005);
  stated.theta_bias_std = 0.005;
  constexpr int kRuns = 60;
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    double nees_stated[2] = {0.0, 0.0}, nees_exact[2] = {0.0, 0.0};
    int count = 0;
    internal::Random random(17);
    for (int run = 1; run <= kRuns; ++run) {
      Scenario truth = scenario;
      truth.model.arm_radius += stated.arm_radius_std * random.Gaussian();
      truth.model.arm_offset(0) += stated.arm_offset_std(0) * random.Gaussian();
      truth.model.arm_offset(1) += stated.arm_offset_std(1) * random.Gaussian();
      const double bias[2] = {stated.theta_bias_std * random.Gaussian(),
                              stated.theta_bias_std * random.Gaussian()};
      SimulationResult sim;
      std::string error;
      ASSERT_TRUE(Simulate(truth, static_cast<unsigned long long>(run), &sim, &error)) << error;
      for (TactileSample& s : sim.log.samples) {
        s.theta1 += bias[0];
        s.theta2 += bias[1];
      }
      const StateTrajectory with = Estimate(stated, sim.log, mode);
      const StateTrajectory without = Estimate(scenario.model, sim.log, mode);
      for (std::size_t k = 0; k < sim.truth.rows.size(); ++k) {
        const int groups[2][2] = {{StateColumn::kL1, StateColumn::kL2},
                                  {StateColumn::kP3x, StateColumn::kP3y}};
        for (int g = 0; g < 2; ++g) {
          for (int c : groups[g]) {
            const double e = with.rows[k].value[c] - sim.truth.rows[k].value[c];
            nees_stated[g] += e * e / (with.rows[k].std[c] * with.rows[k].std[c]);
            nees_exact[g] += e * e / (without.rows[k].std[c] * without.rows[k].std[c]);
          }
        }
        count += 2;
      }
    }
    for (int g = 0; g < 2; ++g) {
      const char* group = g == 0 ? "l" : "p3";
      EXPECT_GT(nees_stated[g] / count, 0.5) << EstimationModeName(mode) << " " << group;
      EXPECT_LT(nees_stated[g] / count, 1.6) << EstimationModeName(mode) << " " << group;
      // The test can tell: without the tolerances the std is far too small.
      EXPECT_GT(nees_exact[g] / count, 4.0) << EstimationModeName(mode) << " " << group;
    }
  }
}

// Batch hands the observer its rows from several segments and threads; with
// tolerances each row's covariance needs row 0's state (d's origin), so rows
// seen before it wait. Every row still arrives once, with the tolerances'
// term in it: the covariance's l variance is the state file's l std squared.
TEST(ConsiderCovariance, BatchObserverGetsEveryRowOnceWithTheTerm) {
  Scenario scenario = testing::SubstituteScenario(3.0, 0.005);
  scenario.theta1_rate.sines = {{0.35, 0.3, 3.14159}, {0.1, 0.9, 0.0}};
  scenario.theta2_rate.sines = {{0.4, 0.2, 0.0}, {0.1, 1.1, 1.0}};
  scenario.sensor1.rate_hz = scenario.sensor2.rate_hz = 1000.0;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 4, &sim, &error)) << error;
  Model tolerant = scenario.model;
  tolerant.arm_offset_std = Eigen::Vector2d(0.005, 0.005);
  tolerant.theta_bias_std = 0.005;
  EstimatorOptions options;
  options.batch.segment_samples = 1000;  // 3001 rows: several segments
  options.batch.threads = 2;
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kDirect}) {
    std::vector<int> seen(sim.log.samples.size(), 0);
    std::vector<double> l_variance(sim.log.samples.size(), 0.0);
    const RowStateObserver observer = [&](std::size_t row, double, const StateVector&,
                                          const StateMatrix& covariance) {
      ++seen[row];  // one thread per row: no lock needed
      l_variance[row] = covariance(StateIndex::kL, StateIndex::kL);
    };
    StateTrajectory estimate;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateLog(tolerant, sim.log, mode, options, &estimate, &report, &error,
                            ProgressCallback(), observer))
        << error;
    for (std::size_t k = 0; k < seen.size(); ++k) {
      ASSERT_EQ(seen[k], 1) << EstimationModeName(mode) << " row " << k;
      const double l_std = estimate.rows[k].std[StateColumn::kL1];
      EXPECT_NEAR(std::sqrt(l_variance[k]), l_std, 1e-9 + 1e-6 * l_std)
          << EstimationModeName(mode) << " row " << k;
    }
  }
}

// The part of the quantization error smoothing keeps: p^2 / 12 at rest
// without dither, less with dither (the rounding of noisy angles
// decorrelates), less the faster the angle sweeps the taxels; none before
// the smoothing is known (the direct estimate).
TEST(ConsiderCovariance, QuantizationVarianceFollowsDitherAndMotion) {
  Model model = Rolling(0.001).model;
  model.taxel_pitch = 0.0349;  // 2 degrees
  model.theta_std = std::hypot(0.0017, model.taxel_pitch / std::sqrt(12.0));
  ConsiderCovariance consider(model);
  EXPECT_TRUE(consider.enabled());
  EXPECT_EQ(consider.QuantizationVariance(0, 0.0), 0.0) << "no smoothing set yet";
  MotionPrior prior;
  prior.psd = Eigen::Vector2d(0.05, 0.05);
  prior.reading_std = Eigen::Vector2d::Constant(model.theta_std);
  consider.SetSmoothing(prior, Eigen::Vector2d(0.01, 0.01));
  const double at_rest = consider.QuantizationVariance(0, 0.0);
  const double full = model.taxel_pitch * model.taxel_pitch / 12.0;
  // Dither s_n = 0.0017 rad, p = 0.0349: harmonic k keeps
  // exp(-4 pi^2 k^2 (s_n / p)^2) of its share 6 / (pi^2 k^2): 0.91 of the
  // first's 0.61, 0.69 of the second's 0.15, ...: 0.70 in all.
  EXPECT_LT(at_rest, 0.72 * full);
  EXPECT_GT(at_rest, 0.68 * full);
  // Without dither, the sawtooth's whole variance (sum 1 / k^2 = pi^2 / 6).
  Model undithered = model;
  undithered.theta_std = model.taxel_pitch / std::sqrt(12.0);
  ConsiderCovariance bare(undithered);
  bare.SetSmoothing(prior, Eigen::Vector2d(0.01, 0.01));
  EXPECT_NEAR(bare.QuantizationVariance(0, 0.0), full, 0.02 * full);
  // A filter passes more than a smoother near its cutoff, never less.
  for (double rate : {0.003, 0.01, 0.03}) {
    EXPECT_GT(consider.QuantizationVariance(0, rate, true), consider.QuantizationVariance(0, rate))
        << rate;
  }
  double previous = at_rest;
  for (double rate : {0.01, 0.03, 0.1, 0.3, 1.0}) {
    const double v = consider.QuantizationVariance(0, rate);
    EXPECT_LT(v, previous) << rate;
    previous = v;
  }
  EXPECT_LT(previous, 0.01 * full) << "sweeping 30 taxels a second averages it out";
  // Heavy dither (s_n = p / 2) leaves almost nothing even at rest.
  model.theta_std = std::hypot(model.taxel_pitch / 2.0, model.taxel_pitch / std::sqrt(12.0));
  ConsiderCovariance dithered(model);
  dithered.SetSmoothing(prior, Eigen::Vector2d(0.01, 0.01));
  EXPECT_LT(dithered.QuantizationVariance(0, 0.0), 1e-4 * full);
}

// Each skin's dither is its own std's (sensor.arm_theta_std): skin 2's
// quantization term is that of a model whose stated std is skin 2's, skin
// 1's that of the stated one.
TEST(ConsiderCovariance, EachSkinsDitherIsItsOwnStds) {
  Model model = Rolling(0.001).model;
  model.taxel_pitch = 0.0349;
  model.theta_std = std::hypot(0.0017, model.taxel_pitch / std::sqrt(12.0));
  Model noisier = model;
  noisier.theta_std = std::hypot(0.006, model.taxel_pitch / std::sqrt(12.0));
  Model both = model;
  both.arm_theta_std = Eigen::Vector2d(0.0, noisier.theta_std);
  MotionPrior prior;
  prior.psd = Eigen::Vector2d(0.05, 0.05);
  prior.reading_std = Eigen::Vector2d::Constant(model.theta_std);
  ConsiderCovariance per_skin(both), one(model), other(noisier);
  for (ConsiderCovariance* c : {&per_skin, &one, &other}) {
    c->SetSmoothing(prior, Eigen::Vector2d(0.01, 0.01));
  }
  for (double rate : {0.0, 0.01, 0.1}) {
    EXPECT_EQ(per_skin.QuantizationVariance(0, rate), one.QuantizationVariance(0, rate)) << rate;
    EXPECT_EQ(per_skin.QuantizationVariance(1, rate), other.QuantizationVariance(1, rate)) << rate;
  }
  EXPECT_LT(per_skin.QuantizationVariance(1, 0.0), 0.5 * per_skin.QuantizationVariance(0, 0.0));
}

// On coarse taxels (2 degrees, 0.1 degree of noise: no dither) the
// quantization error is correlated in time and a white-noise std claimed
// about half of l's and d's error (NEES 2.3 and 3.3 over 20 runs of this
// scenario); with the quantization term the std covers them.
TEST(ConsiderCovariance, CoarseTaxelStdCoversTheError) {
  const double degree = 3.14159265358979323846 / 180.0;
  Scenario scenario = testing::SubstituteScenario(5.0, 0.1 * degree);
  scenario.theta1_rate.sines = {{0.35, 0.3, 3.14159}, {0.1, 0.9, 0.0}};
  scenario.theta2_rate.sines = {{0.4, 0.2, 0.0}, {0.1, 1.1, 1.0}};
  scenario.noise.taxel_pitch = scenario.model.taxel_pitch = 2.0 * degree;
  scenario.model.theta_std = std::hypot(0.1 * degree, 2.0 * degree / std::sqrt(12.0));
  constexpr int kRuns = 20;
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    StateTrajectory estimates, truths;
    for (int run = 1; run <= kRuns; ++run) {
      SimulationResult sim;
      std::string error;
      ASSERT_TRUE(Simulate(scenario, static_cast<unsigned long long>(run), &sim, &error)) << error;
      const StateTrajectory estimate = Estimate(scenario.model, sim.log, mode);
      // Runs one after another, 10 s apart, for one evaluation.
      for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
        StateRow e = estimate.rows[k], t = sim.truth.rows[k];
        e.t = t.t = 10.0 * run + t.t;
        estimates.rows.push_back(e);
        truths.rows.push_back(t);
      }
      estimates.has_std = estimate.has_std;
      estimates.has_flags = estimate.has_flags;
    }
    EvaluationReport report;
    std::string error;
    ASSERT_TRUE(Evaluate(truths, estimates, &report, &error)) << error;
    for (const ErrorMetrics& g : report.groups) {
      if (g.name != "l" && g.name != "d" && g.name != "p3") continue;
      EXPECT_LE(g.mean_nees, 1.33) << EstimationModeName(mode) << " " << g.name;
      EXPECT_GE(g.coverage_2sigma, 0.92) << EstimationModeName(mode) << " " << g.name;
    }
  }
}

}  // namespace
}  // namespace cradle
