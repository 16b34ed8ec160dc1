#include "cradle/slip_events.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "cradle/state_file.h"

namespace cradle {
namespace {

struct TrueEpisode {
  int contact;
  double start_s, end_s;  // the plateau's ends; ramps of kRamp on both sides
};

constexpr double kDt = 0.005;          // s
constexpr double kRamp = 0.02;         // s, 0 to kPlateau
constexpr double kPlateau = 0.05;      // m/s
constexpr double kRateStd = 0.0025;    // m/s, both reported and drawn
constexpr double kSlipStd = 2e-4;      // m

// The true slip rate of one contact: trapezoids rising from start - kRamp.
double TrueRate(const std::vector<TrueEpisode>& episodes, int contact, double t) {
  double rate = 0.0;
  for (const TrueEpisode& e : episodes) {
    if (e.contact != contact) continue;
    double r = 0.0;
    if (t >= e.start_s - kRamp && t < e.start_s) {
      r = kPlateau * (t - (e.start_s - kRamp)) / kRamp;
    } else if (t >= e.start_s && t <= e.end_s) {
      r = kPlateau;
    } else if (t > e.end_s && t < e.end_s + kRamp) {
      r = kPlateau * (e.end_s + kRamp - t) / kRamp;
    }
    rate += r;
  }
  return rate;
}

// Samples with rate noise at the 1-sigma level of the reported std, and the
// cumulative slip (integral of the true rate) with its own noise.
std::vector<SlipSample> MakeTrace(const std::vector<TrueEpisode>& episodes,
                                  double duration_s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<SlipSample> samples;
  Eigen::Vector2d slip = Eigen::Vector2d::Zero();
  const int rows = static_cast<int>(std::lround(duration_s / kDt));
  for (int k = 0; k < rows; ++k) {
    const double t = k * kDt;
    SlipSample sample;
    sample.t_s = t;
    for (int i = 0; i < 2; ++i) {
      if (k > 0) {
        // Trapezoidal integral of the true rate.
        slip(i) += 0.5 * kDt * (TrueRate(episodes, i, t - kDt) + TrueRate(episodes, i, t));
      }
      sample.slip_rate_mps(i) = TrueRate(episodes, i, t) + kRateStd * normal(rng);
      sample.slip_rate_std_mps(i) = kRateStd;
      sample.slip_m(i) = slip(i) + kSlipStd * normal(rng);
      sample.slip_std_m(i) = kSlipStd;
    }
    samples.push_back(sample);
  }
  return samples;
}

TEST(SlipEvents, SlipProbabilityValues) {
  // m = 0: 2 Phi(-v / s).
  EXPECT_NEAR(SlipProbability(0.0, 0.01, 0.01), 2 * 0.5 * std::erfc(1 / std::sqrt(2.0)),
              1e-12);
  EXPECT_NEAR(SlipProbability(0.01, 0.002, 0.01), 0.5, 1e-6);  // at the threshold
  EXPECT_NEAR(SlipProbability(-0.01, 0.002, 0.01), 0.5, 1e-6);  // symmetric
  EXPECT_EQ(SlipProbability(0.02, 0.0, 0.01), 1.0);
  EXPECT_EQ(SlipProbability(0.005, 0.0, 0.01), 0.0);
  EXPECT_TRUE(std::isnan(SlipProbability(std::nan(""), 0.1, 0.01)));
  EXPECT_TRUE(std::isnan(SlipProbability(0.0, -0.1, 0.01)));
  EXPECT_GT(SlipProbability(0.5, 0.01, 0.01), 0.999999);
}

TEST(SlipEvents, FindsEveryEpisodeWithBoundedOnsetDelay) {
  const std::vector<TrueEpisode> truth = {
      {0, 1.0, 1.5}, {1, 2.0, 2.3}, {0, 3.0, 3.25}, {0, 6.0, 8.0}, {1, 10.0, 12.0}};
  const std::vector<SlipSample> samples = MakeTrace(truth, 14.0, 11);
  const SlipEventOptions options;
  std::vector<SlipEpisode> episodes;
  std::string error;
  ASSERT_TRUE(DetectSlipEpisodes(samples, options, nullptr, &episodes, &error)) << error;
  ASSERT_EQ(episodes.size(), truth.size());
  // Onset bound: the episode opens once P >= 0.9, i.e. once the noisy rate
  // reaches v + 1.28 s; with the noise above -4 s (fixed seed) that needs a
  // true rate of v + 5.28 s on the ramp, reached (v + 5.28 s) / slope after
  // the ramp's start, plus one row.
  const double slope = kPlateau / kRamp;
  const double onset_bound =
      (options.slip_speed_threshold_mps + 5.28 * kRateStd) / slope + kDt;
  double max_delay = 0.0;
  for (const TrueEpisode& e : truth) {
    int found = 0;
    for (const SlipEpisode& ep : episodes) {
      if (ep.contact != e.contact || ep.end_time_s < e.start_s - kRamp ||
          ep.start_time_s > e.end_s + kRamp) {
        continue;
      }
      ++found;
      const double ramp_start = e.start_s - kRamp;
      const double delay = ep.start_time_s - ramp_start;
      EXPECT_GE(delay, 0.0);
      EXPECT_LE(delay, onset_bound) << "episode at " << e.start_s;
      max_delay = std::max(max_delay, delay);
      // The episode ends on the falling ramp.
      EXPECT_GE(ep.end_time_s, e.end_s);
      EXPECT_LE(ep.end_time_s, e.end_s + kRamp);
      EXPECT_GT(ep.duration_s, e.end_s - e.start_s);
      EXPECT_GT(ep.peak_probability, 0.999);
      EXPECT_NEAR(ep.peak_slip_rate_mps, kPlateau, 5 * kRateStd);
      EXPECT_EQ(ep.peak_slip_rate_std_mps, kRateStd);
      EXPECT_FALSE(ep.open_at_end);
      // Distance: about the plateau's length times the rate.
      EXPECT_NEAR(ep.distance_m, kPlateau * (e.end_s - e.start_s + kRamp), 0.002);
    }
    EXPECT_EQ(found, 1) << "episode at " << e.start_s;
  }
  std::printf("onset delay after the ramp's start: max %.4f s, bound %.4f s\n", max_delay,
              onset_bound);
}

TEST(SlipEvents, NoFalseEpisodeOnNoSlipTrace) {
  // 200 000 rows (1000 s) of zero true slip rate, noise at the reported std.
  const std::vector<SlipSample> samples = MakeTrace({}, 1000.0, 5);
  std::vector<SlipEpisode> episodes;
  std::string error;
  ASSERT_TRUE(DetectSlipEpisodes(samples, SlipEventOptions(), nullptr, &episodes, &error));
  EXPECT_TRUE(episodes.empty()) << episodes.size() << " false episodes";
  // A lower opening level does find noise episodes: the test can fail.
  SlipEventOptions loose;
  loose.open_probability = 0.3;
  loose.close_probability = 0.2;
  ASSERT_TRUE(DetectSlipEpisodes(samples, loose, nullptr, &episodes, &error));
  EXPECT_GT(episodes.size(), 0u);
}

TEST(SlipEvents, HysteresisKeepsAnEpisodeWhole) {
  // A plateau with a 50 ms dip to 0.011 m/s: P ~ Phi(0.4) = 0.66, between
  // the closing (0.5) and opening (0.9) levels.
  std::vector<SlipSample> samples;
  for (int k = 0; k < 400; ++k) {
    SlipSample s;
    s.t_s = k * kDt;
    const bool plateau = s.t_s >= 0.5 && s.t_s < 1.5;
    const bool dip = s.t_s >= 1.0 && s.t_s < 1.05;
    s.slip_rate_mps(0) = plateau ? (dip ? 0.011 : kPlateau) : 0.0;
    s.slip_rate_std_mps = Eigen::Vector2d::Constant(kRateStd);
    s.slip_m = Eigen::Vector2d::Zero();
    s.slip_std_m = Eigen::Vector2d::Zero();
    samples.push_back(s);
  }
  std::vector<SlipEpisode> episodes;
  std::string error;
  ASSERT_TRUE(DetectSlipEpisodes(samples, SlipEventOptions(), nullptr, &episodes, &error));
  ASSERT_EQ(episodes.size(), 1u);
  EXPECT_NEAR(episodes[0].start_time_s, 0.5, 1e-12);
  EXPECT_NEAR(episodes[0].end_time_s, 1.495, 1e-9);
  // Without hysteresis (close = open) the dip splits it.
  SlipEventOptions no_hysteresis;
  no_hysteresis.close_probability = no_hysteresis.open_probability;
  ASSERT_TRUE(DetectSlipEpisodes(samples, no_hysteresis, nullptr, &episodes, &error));
  EXPECT_EQ(episodes.size(), 2u);
}

TEST(SlipEvents, CausalDetectorReportsOnsetAtTheOpeningRow) {
  const std::vector<TrueEpisode> truth = {{1, 1.0, 1.5}, {0, 2.0, 2.6}};
  const std::vector<SlipSample> samples = MakeTrace(truth, 3.5, 21);
  SlipEventDetector detector;
  std::vector<SlipOnset> onsets;
  std::vector<SlipEpisode> online;
  std::string error;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    SlipDetectorUpdate update;
    ASSERT_TRUE(detector.Add(samples[k], &update, &error)) << error;
    for (const SlipOnset& onset : update.onsets) {
      EXPECT_EQ(onset.row, k);
      EXPECT_TRUE(detector.in_episode(onset.contact));
      onsets.push_back(onset);
    }
    online.insert(online.end(), update.closed.begin(), update.closed.end());
  }
  detector.Finish(&online);
  std::vector<SlipEpisode> offline;
  ASSERT_TRUE(DetectSlipEpisodes(samples, SlipEventOptions(), nullptr, &offline, &error));
  ASSERT_EQ(online.size(), 2u);
  ASSERT_EQ(offline.size(), online.size());
  ASSERT_EQ(onsets.size(), online.size());
  for (std::size_t e = 0; e < online.size(); ++e) {
    EXPECT_EQ(online[e].start_row, offline[e].start_row);
    EXPECT_EQ(online[e].end_row, offline[e].end_row);
    EXPECT_EQ(online[e].distance_m, offline[e].distance_m);
    EXPECT_EQ(onsets[e].row, online[e].start_row);
  }
  EXPECT_EQ(online[0].contact, 1);
}

TEST(SlipEvents, DistanceAndItsStd) {
  const std::vector<TrueEpisode> truth = {{0, 1.0, 1.6}};
  std::vector<SlipSample> samples = MakeTrace(truth, 2.0, 8);
  // Growing slip std, as a filter's cumulative slip has.
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].slip_std_m(0) = 1e-4 + 1e-5 * static_cast<double>(k);
  }
  std::vector<SlipEpisode> episodes;
  std::string error;
  ASSERT_TRUE(DetectSlipEpisodes(samples, SlipEventOptions(), nullptr, &episodes, &error));
  ASSERT_EQ(episodes.size(), 1u);
  const SlipEpisode e = episodes[0];  // a copy: episodes is reassigned below
  const SlipSample& a = samples[e.start_row];
  const SlipSample& b = samples[e.end_row];
  EXPECT_DOUBLE_EQ(e.distance_m, b.slip_m(0) - a.slip_m(0));
  // No cross-covariance: the Cauchy-Schwarz bound s_start + s_end.
  EXPECT_TRUE(e.distance_std_is_bound);
  EXPECT_DOUBLE_EQ(e.distance_std_m, a.slip_std_m(0) + b.slip_std_m(0));

  // With the cross-covariance: sqrt(Var_s + Var_e - 2 Cov).
  const double rho = 0.8;
  const SlipCrossCovariance cross = [&](int contact, std::size_t s, std::size_t t,
                                        double* c) {
    *c = rho * samples[s].slip_std_m(contact) * samples[t].slip_std_m(contact);
    return true;
  };
  ASSERT_TRUE(DetectSlipEpisodes(samples, SlipEventOptions(), cross, &episodes, &error));
  ASSERT_EQ(episodes.size(), 1u);
  const double sa = a.slip_std_m(0), sb = b.slip_std_m(0);
  EXPECT_FALSE(episodes[0].distance_std_is_bound);
  EXPECT_NEAR(episodes[0].distance_std_m,
              std::sqrt(sa * sa + sb * sb - 2 * rho * sa * sb), 1e-15);
  EXPECT_LT(episodes[0].distance_std_m, sa + sb);

  // Without d in the rows: the trapezoidal integral of the rate.
  for (SlipSample& s : samples) s.slip_m(0) = std::nan("");
  ASSERT_TRUE(DetectSlipEpisodes(samples, SlipEventOptions(), nullptr, &episodes, &error));
  ASSERT_EQ(episodes.size(), 1u);
  double integral = 0.0, std_integral = 0.0;
  for (std::size_t k = e.start_row + 1; k <= e.end_row; ++k) {
    const double dt = samples[k].t_s - samples[k - 1].t_s;
    integral += 0.5 * dt * (samples[k].slip_rate_mps(0) + samples[k - 1].slip_rate_mps(0));
    std_integral +=
        0.5 * dt * (samples[k].slip_rate_std_mps(0) + samples[k - 1].slip_rate_std_mps(0));
  }
  EXPECT_TRUE(episodes[0].distance_from_rate);
  EXPECT_NEAR(episodes[0].distance_m, integral, 1e-12);
  EXPECT_NEAR(episodes[0].distance_std_m, std_integral, 1e-12);
  EXPECT_NEAR(episodes[0].distance_m, kPlateau * (0.6 + kRamp), 0.002);
}

TEST(SlipEvents, EpisodeOpenAtTheEnd) {
  const std::vector<SlipSample> samples = MakeTrace({{0, 1.0, 5.0}}, 2.0, 2);
  std::vector<SlipEpisode> episodes;
  std::string error;
  ASSERT_TRUE(DetectSlipEpisodes(samples, SlipEventOptions(), nullptr, &episodes, &error));
  ASSERT_EQ(episodes.size(), 1u);
  EXPECT_TRUE(episodes[0].open_at_end);
  EXPECT_EQ(episodes[0].end_row, samples.size() - 1);
}

TEST(SlipEvents, MissingRowsHoldTheState) {
  std::vector<SlipSample> samples = MakeTrace({{0, 0.5, 1.5}}, 2.0, 4);
  for (std::size_t k = 150; k < 170; ++k) {  // 0.75 - 0.85 s: no rate
    samples[k].slip_rate_mps(0) = std::nan("");
  }
  SlipEventDetector detector;
  std::vector<SlipEpisode> episodes;
  std::string error;
  for (const SlipSample& s : samples) {
    SlipDetectorUpdate update;
    ASSERT_TRUE(detector.Add(s, &update, &error));
    episodes.insert(episodes.end(), update.closed.begin(), update.closed.end());
    if (std::isnan(s.slip_rate_mps(0))) {
      EXPECT_TRUE(std::isnan(update.probability(0)));
    }
  }
  detector.Finish(&episodes);
  EXPECT_EQ(episodes.size(), 1u);
}

TEST(SlipEvents, BadInputIsRejected) {
  std::string error;
  SlipEventOptions options;
  EXPECT_TRUE(options.IsValid(&error));
  options.close_probability = 0.95;  // above the opening level
  EXPECT_FALSE(options.IsValid(&error));
  SlipEventDetector bad(options);
  SlipSample sample;
  EXPECT_FALSE(bad.Add(sample, nullptr, &error));
  EXPECT_FALSE(error.empty());

  SlipEventDetector detector;
  sample.t_s = 1.0;
  ASSERT_TRUE(detector.Add(sample, nullptr, &error));
  EXPECT_FALSE(detector.Add(sample, nullptr, &error));  // same time
  sample.t_s = std::nan("");
  EXPECT_FALSE(detector.Add(sample, nullptr, &error));
  EXPECT_EQ(detector.rows(), 1u);
  std::vector<SlipEpisode> episodes;
  EXPECT_FALSE(DetectSlipEpisodes({}, options, nullptr, &episodes, &error));
  EXPECT_TRUE(DetectSlipEpisodes({}, SlipEventOptions(), nullptr, &episodes, &error));
}

TEST(SlipEvents, SamplesFromStateRows) {
  StateRow row;
  row.t = 0.25;
  row.value[StateColumn::kD1Dot] = 0.02;
  row.value[StateColumn::kD2Dot] = -0.03;
  row.value[StateColumn::kD1] = 0.1;
  row.value[StateColumn::kD2] = 0.2;
  row.std[StateColumn::kD1Dot] = 0.001;
  row.std[StateColumn::kD2Dot] = 0.002;
  row.std[StateColumn::kD1] = 0.003;
  row.std[StateColumn::kD2] = 0.004;
  const std::vector<SlipSample> with_std = SlipSamplesFromStateRows({row}, true);
  ASSERT_EQ(with_std.size(), 1u);
  EXPECT_EQ(with_std[0].t_s, 0.25);
  EXPECT_EQ(with_std[0].slip_rate_mps, Eigen::Vector2d(0.02, -0.03));
  EXPECT_EQ(with_std[0].slip_rate_std_mps, Eigen::Vector2d(0.001, 0.002));
  EXPECT_EQ(with_std[0].slip_m, Eigen::Vector2d(0.1, 0.2));
  EXPECT_EQ(with_std[0].slip_std_m, Eigen::Vector2d(0.003, 0.004));
  const std::vector<SlipSample> without = SlipSamplesFromStateRows({row}, false);
  EXPECT_EQ(without[0].slip_rate_std_mps, Eigen::Vector2d::Zero());
}

}  // namespace
}  // namespace cradle
