#include "estimators/motion_prior_tuner.h"

#include <cmath>

#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <random>
#include <utility>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/LU"

#include "cradle/estimator_options.h"
#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "solver/white_noise.h"
#include "test_util.h"

namespace cradle {
namespace {

// Readings of a white-noise-acceleration angle with PSD q, noise sigma.
SimulationResult RandomMotion(double q, double sigma, double outliers, unsigned long long seed) {
  Scenario s = testing::RandomMotionScenario(q, sigma);
  s.noise.outlier_fraction = outliers;
  s.noise.outlier_amplitude = 0.2;
  SimulationResult result;
  std::string error;
  EXPECT_TRUE(Simulate(s, seed, &result, &error)) << error;
  return result;
}

MotionPrior Fallback() {
  MotionPrior prior;
  prior.psd.setConstant(0.7);
  prior.reading_std.setConstant(0.123);
  return prior;
}

// Geometric means over 10 seeds of the chosen q and reading std.
struct Means {
  double psd, reading_std;
};
Means MeanChoice(double q, double outliers, double stated_std, MotionModelChoice choice,
                 bool estimate_std) {
  double log_psd = 0.0, log_std = 0.0;
  int count = 0;
  for (unsigned long long seed = 1; seed <= 10; ++seed) {
    const SimulationResult sim = RandomMotion(q, 0.003, outliers, seed);
    MotionPriorTuner tuner(stated_std, choice, estimate_std);
    for (const TactileSample& s : sim.log.samples) {
      tuner.Add(0, s.t, s.theta1);
      tuner.Add(1, s.t, s.theta2);
    }
    const MotionPrior best = tuner.Best(Fallback(), kOfflinePsdMinReadings);
    for (int j = 0; j < 2; ++j) {
      log_psd += std::log(best.psd(j));
      log_std += std::log(best.reading_std(j));
      ++count;
    }
  }
  return {std::exp(log_psd / count), std::exp(log_std / count)};
}

TEST(MotionPriorTuner, FindsThePsdOfTheMotion) {
  // Over 10 seeds the maximum-likelihood q is near the truth (a single short
  // log pins it only to a factor of a few).
  for (const bool estimate_std : {false, true}) {
    SCOPED_TRACE(estimate_std ? "std estimated" : "std as stated");
    const MotionModelChoice cv = MotionModelChoice::kConstantVelocity;
    EXPECT_NEAR(std::log10(MeanChoice(0.04, 0.0, 0.003, cv, estimate_std).psd), std::log10(0.04),
                0.25);
    EXPECT_NEAR(std::log10(MeanChoice(0.01, 0.0, 0.003, cv, estimate_std).psd), std::log10(0.01),
                0.25);
  }
}

}  // namespace

// Every field of every filter of every bank, as bits (-0 and +0 differ,
// NaN equals itself).
struct MotionPriorTunerTestPeer {
  template <int N>
  static void Append(const MotionPriorTuner::Bank<N>& bank, std::vector<std::uint64_t>* bits) {
    std::vector<const std::vector<double>*> fields = {
        &bank.inliers,          &bank.outliers,     &bank.sum_normalized_squares,
        &bank.sum_log_variance, &bank.variance_product, &bank.log_argument,
        &bank.log_of_argument,  &bank.innovation,   &bank.innovation_variance,
        &bank.sigma_squared};
    for (const auto& m : bank.mean) fields.push_back(&m);
    for (const auto& c : bank.covariance) fields.push_back(&c);
    for (const std::vector<double>* field : fields) {
      EXPECT_EQ(field->size(), bank.size);
      for (const double v : *field) {
        std::uint64_t b = 0;
        std::memcpy(&b, &v, sizeof(b));
        bits->push_back(b);
      }
    }
  }
  // Filter i of a bank: its state and covariance (in units of the stated
  // std), and what its likelihood is summed from.
  template <int N>
  struct Filter {
    Eigen::Matrix<double, N, 1> mean;
    Eigen::Matrix<double, N, N> covariance;
    double inliers, outliers, sum_normalized_squares, sum_log_variance;
  };
  template <int N>
  static Filter<N> FilterOf(const MotionPriorTuner::Bank<N>& bank, std::size_t i) {
    Filter<N> f;
    for (int r = 0, e = 0; r < N; ++r) {
      f.mean(r) = bank.mean[static_cast<std::size_t>(r)][i];
      for (int c = r; c < N; ++c, ++e) {
        f.covariance(r, c) = f.covariance(c, r) = bank.covariance[static_cast<std::size_t>(e)][i];
      }
    }
    f.inliers = bank.inliers[i];
    f.outliers = bank.outliers[i];
    f.sum_normalized_squares = bank.sum_normalized_squares[i];
    f.sum_log_variance = bank.sum_log_variance[i] + std::log(bank.variance_product[i]);
    return f;
  }
  static const MotionPriorTuner::Bank<2>& Velocity(const MotionPriorTuner& t, int sensor) {
    return t.sensors_[static_cast<std::size_t>(sensor)].velocity;
  }
  static const MotionPriorTuner::Bank<3>& Acceleration(const MotionPriorTuner& t, int sensor) {
    return t.sensors_[static_cast<std::size_t>(sensor)].acceleration;
  }
  static const std::vector<double>& Ratios(const MotionPriorTuner& t, int model_states) {
    return model_states == 2 ? t.sensors_[0].velocity.lambda : t.sensors_[0].acceleration.lambda;
  }

  static std::vector<std::uint64_t> Bits(const MotionPriorTuner& tuner) {
    std::vector<std::uint64_t> bits;
    for (const MotionPriorTuner::Sensor& s : tuner.sensors_) {
      Append(s.velocity, &bits);
      Append(s.acceleration, &bits);
      Append(s.stated_velocity, &bits);
      Append(s.stated_acceleration, &bits);
    }
    return bits;
  }
};

namespace {

// Everything the tuner reports of each sensor and model, for comparison.
std::vector<double> Report(const MotionPriorTuner& tuner) {
  std::vector<double> report;
  std::array<bool, 2> at_edge{};
  const MotionPrior best = tuner.Best(Fallback(), 20, &at_edge);
  for (int j = 0; j < 2; ++j) {
    report.insert(report.end(), {best.psd(j), best.reading_std(j),
                                 static_cast<double>(best.model[j]),
                                 static_cast<double>(at_edge[j])});
    for (const MotionModel model :
         {MotionModel::kConstantVelocity, MotionModel::kConstantAcceleration}) {
      double psd = 0.0, reading_std = 0.0;
      bool edge = false;
      EXPECT_TRUE(tuner.BestFor(j, model, &psd, &reading_std, &edge));
      report.insert(report.end(), {psd, reading_std, static_cast<double>(edge),
                                   tuner.BestLogLikelihood(j, model),
                                   tuner.StdAtPsd(j, model, 0.05)});
    }
  }
  return report;
}

// RandomMotion (q 0.04, sigma 0.003) read 10 ms apart plus up to `jitter`
// seconds.
SimulationResult UnevenRandomMotion(double outliers, unsigned long long seed, double jitter) {
  SimulationResult sim = RandomMotion(0.04, 0.003, outliers, seed);
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> delay(0.0, jitter);
  for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
    sim.log.samples[k].t = 0.01 * static_cast<double>(k) + delay(rng);
  }
  return sim;
}

// One filter alone, in units of the stated std (unit reading variance):
// x = F x, P = F P F^T + lambda Q, then the update with the reading; every
// reading an inlier.
template <int N>
void StepAlone(double dt, double lambda, double reading,
               MotionPriorTunerTestPeer::Filter<N>* f) {
  Eigen::Matrix<double, N, N> transition, unit_noise;
  if constexpr (N == 2) {
    transition = internal::ConstantVelocityTransition(dt);
    unit_noise = internal::WhiteNoiseAccelerationCovariance(dt);
  } else {
    transition = internal::ConstantAccelerationTransition(dt);
    unit_noise = internal::WhiteNoiseJerkCovariance(dt);
  }
  f->mean = transition * f->mean;
  f->covariance = transition * f->covariance * transition.transpose() + lambda * unit_noise;
  const double innovation = reading - f->mean(0);
  const double s = f->covariance(0, 0) + 1.0;
  const Eigen::Matrix<double, N, 1> gain = f->covariance.col(0) / s;
  f->mean += gain * innovation;
  f->covariance -= gain * f->covariance.row(0);
  f->inliers += 1.0;
  f->sum_normalized_squares += innovation * innovation / s;
  f->sum_log_variance += std::log(s);
}

template <int N>
void ExpectSameFilter(const MotionPriorTunerTestPeer::Filter<N>& bank,
                      const MotionPriorTunerTestPeer::Filter<N>& alone) {
  for (int r = 0; r < N; ++r) {
    EXPECT_NEAR(bank.mean(r), alone.mean(r), 1e-9 * (1.0 + std::abs(alone.mean(r)))) << r;
    for (int c = 0; c < N; ++c) {
      const double scale = std::sqrt(alone.covariance(r, r) * alone.covariance(c, c));
      EXPECT_NEAR(bank.covariance(r, c), alone.covariance(r, c), 1e-9 * scale) << r << c;
    }
  }
  EXPECT_EQ(bank.inliers, alone.inliers);
  EXPECT_EQ(bank.outliers, alone.outliers);
  EXPECT_NEAR(bank.sum_normalized_squares, alone.sum_normalized_squares,
              1e-9 * alone.sum_normalized_squares);
  EXPECT_NEAR(bank.sum_log_variance, alone.sum_log_variance,
              1e-9 * (1.0 + std::abs(alone.sum_log_variance)));
}

TEST(MotionPriorTuner, EachFilterOfABankIsTheKalmanFilterAlone) {
  // The bank's written-out prediction and update, against the textbook
  // filter in matrix form, for every candidate of both models: from the
  // bank's state at reading 30 (after its robust start) over the remaining
  // readings, at uneven time steps. The stated std is used (no own-sigma
  // test) and the outlier share is tiny, so that every reading updates.
  const SimulationResult sim = UnevenRandomMotion(0.0, 5, 0.006);
  constexpr double kStd = 0.003;
  MotionPriorTuner tuner(kStd, MotionModelChoice::kAuto, /*estimate_std=*/false, 0.0, 1e-12);
  constexpr std::size_t kFrom = 30;
  using Peer = MotionPriorTunerTestPeer;
  std::vector<Peer::Filter<2>> velocity;
  std::vector<Peer::Filter<3>> acceleration;
  const std::vector<double>& velocity_ratio = Peer::Ratios(tuner, 2);
  const std::vector<double>& acceleration_ratio = Peer::Ratios(tuner, 3);
  ASSERT_GT(velocity_ratio.size(), 40u);
  ASSERT_GT(acceleration_ratio.size(), 40u);
  for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
    const TactileSample& sample = sim.log.samples[k];
    if (k > kFrom) {
      const double dt = sample.t - sim.log.samples[k - 1].t;
      for (std::size_t i = 0; i < velocity.size(); ++i) {
        StepAlone<2>(dt, velocity_ratio[i], sample.theta1 / kStd, &velocity[i]);
      }
      for (std::size_t i = 0; i < acceleration.size(); ++i) {
        StepAlone<3>(dt, acceleration_ratio[i], sample.theta1 / kStd, &acceleration[i]);
      }
    }
    tuner.Add(0, sample.t, sample.theta1);
    if (k == kFrom) {
      for (std::size_t i = 0; i < velocity_ratio.size(); ++i) {
        velocity.push_back(Peer::FilterOf(Peer::Velocity(tuner, 0), i));
      }
      for (std::size_t i = 0; i < acceleration_ratio.size(); ++i) {
        acceleration.push_back(Peer::FilterOf(Peer::Acceleration(tuner, 0), i));
      }
    }
  }
  ASSERT_GT(sim.log.samples.size(), kFrom + 200);
  for (std::size_t i = 0; i < velocity.size(); ++i) {
    SCOPED_TRACE(::testing::Message() << "constant velocity, filter " << i);
    ExpectSameFilter(Peer::FilterOf(Peer::Velocity(tuner, 0), i), velocity[i]);
  }
  for (std::size_t i = 0; i < acceleration.size(); ++i) {
    SCOPED_TRACE(::testing::Message() << "constant acceleration, filter " << i);
    ExpectSameFilter(Peer::FilterOf(Peer::Acceleration(tuner, 0), i), acceleration[i]);
  }
}

TEST(MotionPriorTuner, EveryInstructionSetGivesTheSameBits) {
  // Outliers (both outcomes of the test in one vector), uneven time steps,
  // and a stated std both far from the readings' (0.003) and at it (the
  // own-sigma test, and the stated-std filters kept); every field of every
  // filter compared early (the filters still settling) and at the end, and
  // what the tuner reports from them.
  const SimulationResult sim = UnevenRandomMotion(0.05, 7, 0.004);
  std::vector<BankInstructionSet> sets;
  for (const BankInstructionSet set : {BankInstructionSet::kBaseline, BankInstructionSet::kAvx2,
                                       BankInstructionSet::kAvx512}) {
    if (BankInstructionSetSupported(set)) sets.push_back(set);
  }
  if (sets.size() < 2) GTEST_SKIP() << "this build or processor has only the baseline copy";
  EXPECT_EQ(MotionPriorTuner(0.002).instruction_set(), sets.back());
  for (const double stated_std : {0.001, 0.003}) {
    std::vector<std::vector<std::uint64_t>> early, late;
    std::vector<std::vector<double>> reports;
    for (const BankInstructionSet set : sets) {
      MotionPriorTuner tuner(stated_std);
      ASSERT_TRUE(tuner.set_instruction_set(set));
      for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
        tuner.Add(0, sim.log.samples[k].t, sim.log.samples[k].theta1);
        tuner.Add(1, sim.log.samples[k].t, sim.log.samples[k].theta2);
        if (k == 40) early.push_back(MotionPriorTunerTestPeer::Bits(tuner));
      }
      late.push_back(MotionPriorTunerTestPeer::Bits(tuner));
      reports.push_back(Report(tuner));
    }
    ASSERT_GT(late[0].size(), 1000u);
    for (std::size_t i = 1; i < sets.size(); ++i) {
      SCOPED_TRACE(::testing::Message() << "stated std " << stated_std << ", instruction set "
                                        << static_cast<int>(sets[i]));
      EXPECT_TRUE(early[i] == early[0]);
      EXPECT_TRUE(late[i] == late[0]);
      EXPECT_EQ(reports[i], reports[0]);
    }
  }
}

TEST(MotionPriorTuner, OutliersDoNotInflateThePsdOrTheStd) {
  const Means means = MeanChoice(0.04, 0.05, 0.003, MotionModelChoice::kConstantVelocity, true);
  EXPECT_NEAR(std::log10(means.psd), std::log10(0.04), 0.3);
  EXPECT_NEAR(means.reading_std, 0.003, 0.1 * 0.003);
}

TEST(MotionPriorTuner, EstimatesTheStdAtAFixedPsd) {
  // q fixed at the truth, the std stated at twice it: the std the readings
  // have at that q.
  double log_std = 0.0;
  for (unsigned long long seed = 1; seed <= 10; ++seed) {
    const SimulationResult sim = RandomMotion(0.04, 0.003, 0.0, seed);
    MotionPriorTuner tuner(0.006, MotionModelChoice::kConstantVelocity, true);
    for (const TactileSample& s : sim.log.samples) tuner.Add(0, s.t, s.theta1);
    log_std += std::log(tuner.StdAtPsd(0, MotionModel::kConstantVelocity, 0.04));
  }
  EXPECT_NEAR(std::exp(log_std / 10.0), 0.003, 0.05 * 0.003);
  // Not estimated: the stated std.
  MotionPriorTuner stated(0.006, MotionModelChoice::kConstantVelocity, false);
  EXPECT_EQ(stated.StdAtPsd(0, MotionModel::kConstantVelocity, 0.04), 0.006);
}

TEST(MotionPriorTuner, EstimatesAMisStatedReadingStd) {
  // The readings' std is 0.003; stated at half or twice, the choice of std
  // and q is that of the correctly stated run.
  const Means right = MeanChoice(0.04, 0.0, 0.003, MotionModelChoice::kAuto, true);
  EXPECT_NEAR(right.reading_std, 0.003, 0.05 * 0.003);
  for (const double stated : {0.0015, 0.006}) {
    SCOPED_TRACE(stated);
    const Means wrong = MeanChoice(0.04, 0.0, stated, MotionModelChoice::kAuto, true);
    EXPECT_NEAR(wrong.reading_std, right.reading_std, 0.02 * right.reading_std);
    EXPECT_NEAR(std::log10(wrong.psd), std::log10(right.psd), 0.05);
  }
  // Not estimated, the stated std is what the prior is weighed against.
  EXPECT_NEAR(MeanChoice(0.04, 0.0, 0.006, MotionModelChoice::kAuto, false).reading_std, 0.006,
              1e-15);
}

// Readings at 200 Hz of an angle driven by white noise in its acceleration
// (order 1) or its jerk (order 2), PSD q, noise sigma.
std::vector<double> Integrated(int order, double q, double sigma, int n, unsigned seed) {
  std::mt19937 engine(seed);
  std::normal_distribution<double> normal;
  const double dt = 0.005;
  double theta = 1.0, rate = 0.3, acceleration = 0.0;
  std::vector<double> readings;
  for (int k = 0; k < n; ++k) {
    readings.push_back(theta + sigma * normal(engine));
    // Exact enough for the test: sub-steps of the continuous process.
    for (int s = 0; s < 10; ++s) {
      const double h = dt / 10.0, kick = std::sqrt(q * h) * normal(engine);
      theta += h * rate + 0.5 * h * h * acceleration;
      rate += h * acceleration + (order == 1 ? kick : 0.0);
      acceleration += order == 2 ? kick : 0.0;
    }
  }
  return readings;
}

// Readings quantized to a 2-degree pitch: their errors are correlated in
// time, and a white-noise likelihood reads them as less noise than the
// quantization's pitch / sqrt(12). Told the pitch, the tuner keeps at least
// that (the std stated at 3 times it, so that both tuners estimate their
// own).
TEST(MotionPriorTuner, QuantizedReadingsKeepTheQuantizationStd) {
  const double pitch = 2.0 * 3.14159265358979 / 180.0, quantization = pitch / std::sqrt(12.0);
  const std::vector<double> smooth = Integrated(2, 20.0, 0.0005, 1000, 5);
  MotionPriorTuner told(3.0 * quantization, MotionModelChoice::kAuto, true, quantization);
  MotionPriorTuner untold(3.0 * quantization, MotionModelChoice::kAuto, true, 0.0);
  for (std::size_t k = 0; k < smooth.size(); ++k) {
    const double reading = pitch * std::round(smooth[k] / pitch);
    told.Add(0, 0.005 * static_cast<double>(k), reading);
    untold.Add(0, 0.005 * static_cast<double>(k), reading);
  }
  const double told_std = told.Best(Fallback(), kOfflinePsdMinReadings).reading_std(0);
  const double untold_std = untold.Best(Fallback(), kOfflinePsdMinReadings).reading_std(0);
  EXPECT_GE(told_std, quantization * (1.0 - 1e-12));
  EXPECT_LT(untold_std, told_std);  // what the floor is for
}

TEST(MotionPriorTuner, PicksTheModelThatGeneratedTheReadings) {
  int velocity_right = 0, acceleration_right = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    for (const int order : {1, 2}) {
      const std::vector<double> readings =
          Integrated(order, order == 1 ? 0.5 : 200.0, 0.002, 1000, seed);
      MotionPriorTuner tuner(0.002);
      for (std::size_t k = 0; k < readings.size(); ++k) tuner.Add(0, 0.005 * static_cast<double>(k), readings[k]);
      const MotionModel chosen = tuner.Best(Fallback(), kOfflinePsdMinReadings).model[0];
      if (order == 1 && chosen == MotionModel::kConstantVelocity) ++velocity_right;
      if (order == 2 && chosen == MotionModel::kConstantAcceleration) ++acceleration_right;
      // The choice is the higher of the two likelihoods.
      EXPECT_EQ(chosen == MotionModel::kConstantAcceleration,
                tuner.BestLogLikelihood(0, MotionModel::kConstantAcceleration) >
                    tuner.BestLogLikelihood(0, MotionModel::kConstantVelocity));
    }
  }
  EXPECT_GE(velocity_right, 8);
  EXPECT_GE(acceleration_right, 9);
}

TEST(MotionPriorTuner, ConsidersOnlyTheModelAsked) {
  const std::vector<double> readings = Integrated(2, 200.0, 0.002, 500, 3);
  MotionPriorTuner tuner(0.002, MotionModelChoice::kConstantVelocity);
  for (std::size_t k = 0; k < readings.size(); ++k) tuner.Add(1, 0.005 * static_cast<double>(k), readings[k]);
  EXPECT_EQ(tuner.Best(Fallback(), kOfflinePsdMinReadings).model[1],
            MotionModel::kConstantVelocity);
  EXPECT_TRUE(std::isinf(tuner.BestLogLikelihood(1, MotionModel::kConstantAcceleration)));
}

// 0.15 s of a slow sine at 1 kHz with noise sigma (seed 3): readings that
// cannot rule out the grid's smallest q.
std::vector<std::pair<double, double>> SlowSineReadings(double sigma) {
  std::mt19937 engine(3);
  std::normal_distribution<double> normal;
  std::vector<std::pair<double, double>> readings;
  for (int k = 0; k < 150; ++k) {
    const double t = 0.001 * k;
    readings.emplace_back(t, 1.0 + 0.3 * std::sin(1.2 * t) + sigma * normal(engine));
  }
  return readings;
}

// (t, reading) pairs of readings 5 ms apart.
std::vector<std::pair<double, double>> EveryFiveMilliseconds(const std::vector<double>& readings) {
  std::vector<std::pair<double, double>> timed;
  for (std::size_t k = 0; k < readings.size(); ++k) {
    timed.emplace_back(0.005 * static_cast<double>(k), readings[k]);
  }
  return timed;
}

// The same readings of sensor 0 into every tuner.
void FeedSensor0(const std::vector<std::pair<double, double>>& readings,
                 std::initializer_list<MotionPriorTuner*> tuners) {
  for (const auto& [t, reading] : readings) {
    for (MotionPriorTuner* tuner : tuners) tuner->Add(0, t, reading);
  }
}

// A short stretch of smooth motion (0.15 s of a slow sine at 1 kHz,
// 1 degree noise) cannot tell q from 0: the most likely q sits at the
// grid's bottom, which would claim rates known far better than they are.
// With the causal margin the choice is the upper end of the likelihood
// interval instead, inside the grid and within the margin of the maximum.
TEST(MotionPriorTuner, TheCausalMarginKeepsQWhereTheReadingsCannotRuleItOut) {
  const double sigma = 0.01745;
  MotionPriorTuner most_likely(sigma, MotionModelChoice::kConstantVelocity);
  MotionPriorTuner cautious(sigma, MotionModelChoice::kConstantVelocity);
  cautious.set_psd_upper_margin(MotionPriorTuner::kCausalPsdMarginNats);
  FeedSensor0(SlowSineReadings(sigma), {&most_likely, &cautious});
  std::array<bool, 2> at_edge{};
  const double q_most_likely = most_likely.Best(Fallback(), 100, &at_edge).psd(0);
  ASSERT_TRUE(at_edge[0]) << "the case the margin is for: q " << q_most_likely;
  const double q_cautious = cautious.Best(Fallback(), 100, &at_edge).psd(0);
  std::printf("q most likely %.3g, at the interval's upper end %.3g rad^2/s^3\n", q_most_likely,
              q_cautious);
  EXPECT_FALSE(at_edge[0]) << "the q used is inside the grid";
  EXPECT_GT(q_cautious, 1e3 * q_most_likely);
  EXPECT_LT(q_cautious, 1e2) << "still bounded by the data";
}

// Where the readings do bound q from below the margin changes nothing: the
// causal choice converges on the most likely q.
TEST(MotionPriorTuner, TheCausalMarginLeavesABoundedQAsTheMostLikely) {
  const std::vector<double> readings = Integrated(1, 0.5, 0.002, 2000, 4);
  MotionPriorTuner most_likely(0.002), cautious(0.002);
  cautious.set_psd_upper_margin(MotionPriorTuner::kCausalPsdMarginNats);
  FeedSensor0(EveryFiveMilliseconds(readings), {&most_likely, &cautious});
  const MotionPrior chosen = cautious.Best(Fallback(), kOfflinePsdMinReadings);
  EXPECT_EQ(chosen, most_likely.Best(Fallback(), kOfflinePsdMinReadings));
  EXPECT_GT(chosen.psd(0), 0.1) << "a q bounded away from the grid's bottom";
}

// Averaged over q's posterior, the q where the readings leave it open (a
// short, smooth log: the likelihood flat below its most likely q) is the
// one whose rate variance is the posterior's mean: larger than the most
// likely q, and the reported rate std with it.
TEST(MotionPriorTuner, RateVarianceAveragingWidensAnUnboundedQ) {
  const double sigma = 0.01745;
  MotionPriorTuner most_likely(sigma, MotionModelChoice::kConstantVelocity);
  MotionPriorTuner averaged(sigma, MotionModelChoice::kConstantVelocity);
  averaged.set_rate_variance_averaging(true);
  FeedSensor0(SlowSineReadings(sigma), {&most_likely, &averaged});
  std::array<bool, 2> at_edge{};
  const double q_most_likely = most_likely.Best(Fallback(), 100, &at_edge).psd(0);
  ASSERT_TRUE(at_edge[0]) << "the likelihood peaks at the grid's bottom";
  const double q_averaged = averaged.Best(Fallback(), 100, &at_edge).psd(0);
  std::printf("q most likely %.3g, rate-variance averaged %.3g rad^2/s^3\n", q_most_likely,
              q_averaged);
  EXPECT_GT(q_averaged, 100.0 * q_most_likely);
  EXPECT_TRUE(at_edge[0]) << "the average depends on where the grid stops: still flagged";
}

// Where the readings pin q down, averaging changes it little: the
// posterior is narrow around the most likely q.
TEST(MotionPriorTuner, RateVarianceAveragingKeepsAPinnedQ) {
  const std::vector<double> readings = Integrated(1, 0.5, 0.002, 2000, 4);
  MotionPriorTuner most_likely(0.002), averaged(0.002);
  averaged.set_rate_variance_averaging(true);
  FeedSensor0(EveryFiveMilliseconds(readings), {&most_likely, &averaged});
  const double q_most_likely = most_likely.Best(Fallback(), kOfflinePsdMinReadings).psd(0);
  const double q_averaged = averaged.Best(Fallback(), kOfflinePsdMinReadings).psd(0);
  EXPECT_NEAR(std::log10(q_averaged), std::log10(q_most_likely), 0.15);
}

TEST(MotionPriorTuner, FallsBackUntilEnoughReadings) {
  MotionPriorTuner tuner(0.01);
  for (int k = 0; k < 5; ++k) tuner.Add(0, 0.01 * k, 1.0 + 0.01 * k);
  const MotionPrior best = tuner.Best(Fallback(), kOfflinePsdMinReadings);
  EXPECT_EQ(best, Fallback());
  EXPECT_EQ(tuner.readings(0), 5);
}

}  // namespace
}  // namespace cradle

namespace cradle {
namespace {

// LeaveOneOutError's e / (1 - h) shortcut against the definition: each
// reading dropped in turn from a dense least-squares smoother of the same
// model (same start, q, sigma), its angle predicted from the rest.
TEST(LeaveOneOutError, EqualsDroppingEachReadingInTurn) {
  for (const MotionModel model : {MotionModel::kConstantVelocity, MotionModel::kConstantAcceleration}) {
    SCOPED_TRACE(MotionModelName(model));
    const int order = model == MotionModel::kConstantAcceleration ? 2 : 1;
    const std::vector<double> z = Integrated(order, order == 1 ? 0.5 : 200.0, 0.002, 30, 7);
    const double sigma = 0.002, q = order == 1 ? 0.4 : 150.0, dt = 0.005;
    std::vector<std::pair<double, double>> readings;
    for (std::size_t k = 0; k < z.size(); ++k) readings.emplace_back(dt * static_cast<double>(k), z[k]);
    const int m = order + 1, n = static_cast<int>(z.size());
    // The start LeaveOneOutError uses: the first reading, the slope to the
    // fifth, zero acceleration; diagonal covariance.
    const double span = 4 * dt;
    Eigen::VectorXd start = Eigen::VectorXd::Zero(m), start_variance(m);
    start(0) = z[0];
    start(1) = (z[4] - z[0]) / span;
    start_variance(0) = 2.0 * sigma * sigma;
    start_variance(1) = 8.0 * sigma * sigma / (span * span);
    if (m == 3) start_variance(2) = 64.0 * sigma * sigma / std::pow(span, 4);
    Eigen::MatrixXd f = Eigen::MatrixXd::Identity(m, m), noise(m, m);
    if (m == 2) {
      f(0, 1) = dt;
      noise << dt * dt * dt / 3, dt * dt / 2, dt * dt / 2, dt;
    } else {
      f(0, 1) = dt;
      f(0, 2) = dt * dt / 2;
      f(1, 2) = dt;
      noise << std::pow(dt, 5) / 20, std::pow(dt, 4) / 8, std::pow(dt, 3) / 6, std::pow(dt, 4) / 8,
          std::pow(dt, 3) / 3, dt * dt / 2, std::pow(dt, 3) / 6, dt * dt / 2, dt;
    }
    const Eigen::MatrixXd noise_information = (q * noise).inverse();
    double expected = 0.0;
    for (int left_out = 0; left_out < n; ++left_out) {
      Eigen::MatrixXd h = Eigen::MatrixXd::Zero(m * n, m * n);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(m * n);
      for (int i = 0; i < m; ++i) {
        h(i, i) += 1.0 / start_variance(i);
        b(i) += start(i) / start_variance(i);
      }
      for (int k = 0; k + 1 < n; ++k) {  // r = x_{k+1} - F x_k
        Eigen::MatrixXd j = Eigen::MatrixXd::Zero(m, m * n);
        j.block(0, m * k, m, m) = -f;
        j.block(0, m * (k + 1), m, m) = Eigen::MatrixXd::Identity(m, m);
        h += j.transpose() * noise_information * j;
      }
      for (int k = 0; k < n; ++k) {
        if (k == left_out) continue;
        h(m * k, m * k) += 1.0 / (sigma * sigma);
        b(m * k) += z[static_cast<std::size_t>(k)] / (sigma * sigma);
      }
      const Eigen::VectorXd x = h.ldlt().solve(b);
      const double r = (z[static_cast<std::size_t>(left_out)] - x(m * left_out)) / sigma;
      expected += std::min(r * r, 9.0);
    }
    expected /= n;
    EXPECT_NEAR(LeaveOneOutError(readings, model, q, sigma, sigma), expected, 1e-6 * expected);
  }
}

}  // namespace
}  // namespace cradle

namespace cradle {
namespace {

// A gross outlier among the first readings: a start on the line through
// the first and fifth readings would take its slope for the rate, and then
// the following readings for outliers, for good. SmoothAngle starts on the
// tuner's robust line and follows the angle (on the bundled sample_async
// log the first start diverged by several rad).
TEST(SmoothAngle, AnOutlierAmongTheFirstReadingsDoesNotLoseTheAngle) {
  std::mt19937 engine(11);
  std::normal_distribution<double> normal;
  const double sigma = 0.00873;
  std::vector<double> times, readings, truth;
  for (int k = 0; k < 300; ++k) {
    const double t = k / 60.0;
    times.push_back(t);
    truth.push_back(0.8 + 0.1 * t);
    readings.push_back(truth.back() + sigma * normal(engine) + (k == 0 ? 0.13 : 0.0));
  }
  for (const MotionModel model :
       {MotionModel::kConstantVelocity, MotionModel::kConstantAcceleration}) {
    AngleSmoothing smoothing;
    ASSERT_TRUE(SmoothAngle(times, readings, model, 0.1, sigma, &smoothing));
    double worst = 0.0;
    for (std::size_t k = 1; k < times.size(); ++k) {
      worst = std::max(worst, std::abs(smoothing.mean[k](0) - truth[k]));
    }
    EXPECT_LT(worst, 5.0 * sigma) << static_cast<int>(model);
    EXPECT_EQ(smoothing.leave_one_out_log_density.size(), readings.size());
  }
}

// Rows without a reading (NaN) are predicted through; the leave-one-out
// densities are one per reading; too few readings is a failure.
TEST(SmoothAngle, RowsWithoutReadingsAndTooFewReadings) {
  std::vector<double> times, readings;
  for (int k = 0; k < 40; ++k) {
    times.push_back(0.01 * k);
    readings.push_back(k % 2 == 0 ? 0.5 + 0.2 * 0.01 * k : std::nan(""));
  }
  AngleSmoothing smoothing;
  ASSERT_TRUE(SmoothAngle(times, readings, MotionModel::kConstantVelocity, 0.01, 0.001,
                          &smoothing));
  EXPECT_EQ(smoothing.mean.size(), times.size());
  EXPECT_EQ(smoothing.leave_one_out_log_density.size(), 20u);
  EXPECT_NEAR(smoothing.mean[21](0), 0.5 + 0.2 * 0.21, 0.002);
  EXPECT_NEAR(smoothing.mean[21](1), 0.2, 0.05);
  EXPECT_FALSE(SmoothAngle({0.0, 0.1, 0.2}, {1.0, 1.0, 1.0}, MotionModel::kConstantVelocity, 0.01,
                           0.001, &smoothing));
}

// SmoothAngleInto keeps one array for two models: the second smoother's
// rows minus the first's, in place, are the two SmoothAngle runs' difference
// to the bit (rows before the first reading, rows without a reading and an
// outlier the filters do not update with included).
TEST(SmoothAngle, IntoOneArrayIsTheDifferenceOfTwoSmoothings) {
  std::mt19937 engine(5);
  std::normal_distribution<double> normal;
  const double sigma = 0.01;
  std::vector<double> times, readings;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.01 * k;
    times.push_back(t);
    const bool none = k < 3 || k % 7 == 0;
    readings.push_back(none ? std::nan("") : 0.4 + 0.3 * t * t + sigma * normal(engine) +
                                                 (k == 50 ? 0.5 : 0.0));
  }
  AngleSmoothing velocity, acceleration;
  ASSERT_TRUE(SmoothAngle(times, readings, MotionModel::kConstantVelocity, 0.02, sigma,
                          &velocity));
  ASSERT_TRUE(SmoothAngle(times, readings, MotionModel::kConstantAcceleration, 0.5, sigma,
                          &acceleration));
  std::vector<AngleMoments> rows;
  std::vector<double> density[2];
  ASSERT_TRUE(SmoothAngleInto(times, readings, MotionModel::kConstantVelocity, 0.02, sigma, false,
                              &rows, &density[0]));
  ASSERT_TRUE(SmoothAngleInto(times, readings, MotionModel::kConstantAcceleration, 0.5, sigma,
                              true, &rows, &density[1]));
  ASSERT_EQ(rows.size(), times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    EXPECT_EQ(rows[k].mean, acceleration.mean[k] - velocity.mean[k]) << k;
    EXPECT_EQ(rows[k].covariance, acceleration.covariance[k] - velocity.covariance[k]) << k;
  }
  EXPECT_EQ(density[0], velocity.leave_one_out_log_density);
  EXPECT_EQ(density[1], acceleration.leave_one_out_log_density);
}

}  // namespace
}  // namespace cradle
