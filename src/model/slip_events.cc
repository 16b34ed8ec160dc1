#include "cradle/slip_events.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

namespace cradle {
namespace {

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

void SetError(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
}

}  // namespace

bool SlipEventOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(slip_speed_threshold_mps) && slip_speed_threshold_mps >= 0.0)) {
    SetError(error, "slip_speed_threshold_mps must be finite and >= 0");
    return false;
  }
  if (!(close_probability > 0.0 && close_probability <= open_probability &&
        open_probability <= 1.0)) {
    SetError(error,
             "slip probabilities must satisfy 0 < close_probability <= "
             "open_probability <= 1");
    return false;
  }
  return true;
}

std::vector<SlipSample> SlipSamplesFromStateRows(const std::vector<StateRow>& rows,
                                                 bool has_std) {
  std::vector<SlipSample> samples;
  samples.reserve(rows.size());
  for (const StateRow& row : rows) {
    SlipSample sample;
    sample.t_s = row.t;
    sample.slip_rate_mps << row.value[StateColumn::kD1Dot], row.value[StateColumn::kD2Dot];
    sample.slip_m << row.value[StateColumn::kD1], row.value[StateColumn::kD2];
    if (has_std) {
      sample.slip_rate_std_mps << row.std[StateColumn::kD1Dot],
          row.std[StateColumn::kD2Dot];
      sample.slip_std_m << row.std[StateColumn::kD1], row.std[StateColumn::kD2];
    } else {
      sample.slip_rate_std_mps.setZero();
      sample.slip_std_m.setZero();
    }
    samples.push_back(sample);
  }
  return samples;
}

double SlipProbability(double rate_mps, double rate_std_mps, double threshold_mps) {
  if (!std::isfinite(rate_mps) || !std::isfinite(rate_std_mps) || rate_std_mps < 0.0 ||
      !std::isfinite(threshold_mps)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (rate_std_mps == 0.0) return std::abs(rate_mps) > threshold_mps ? 1.0 : 0.0;
  // P(x > v) + P(x < -v), x ~ N(m, s^2).
  const double p = NormalCdf((rate_mps - threshold_mps) / rate_std_mps) +
                   NormalCdf((-threshold_mps - rate_mps) / rate_std_mps);
  return std::min(1.0, p);
}

SlipEventDetector::SlipEventDetector(const SlipEventOptions& options)
    : options_(options) {
  options_valid_ = options_.IsValid(&options_error_);
}

void SlipEventDetector::SetCrossCovariance(SlipCrossCovariance cross_covariance) {
  cross_covariance_ = std::move(cross_covariance);
}

SlipEpisode SlipEventDetector::Close(int contact) {
  OpenEpisode& open = open_[contact];
  SlipEpisode episode = open.episode;
  episode.duration_s = episode.end_time_s - episode.start_time_s;
  if (open.have_slip) {
    episode.distance_m = open.last_slip - open.start_slip;
    const double var_start = open.start_slip_std * open.start_slip_std;
    const double var_end = open.last_slip_std * open.last_slip_std;
    double covariance = 0.0;
    if (episode.start_row == episode.end_row) {
      episode.distance_std_m = 0.0;  // the same row: no distance, no error
    } else if (cross_covariance_ &&
               cross_covariance_(contact, episode.start_row, episode.end_row,
                                 &covariance) &&
               std::isfinite(covariance)) {
      // Var(d_end - d_start) = Var(d_end) + Var(d_start) - 2 Cov.
      episode.distance_std_m =
          std::sqrt(std::max(0.0, var_end + var_start - 2.0 * covariance));
    } else {
      // |Cov| <= s_start s_end: the std is at most s_start + s_end.
      episode.distance_std_m = open.start_slip_std + open.last_slip_std;
      episode.distance_std_is_bound = true;
    }
  } else {
    episode.distance_m = open.rate_integral;
    episode.distance_std_m = open.rate_std_integral;
    episode.distance_std_is_bound = true;
    episode.distance_from_rate = true;
  }
  open = OpenEpisode();
  return episode;
}

bool SlipEventDetector::Add(const SlipSample& sample, SlipDetectorUpdate* update,
                            std::string* error) {
  if (!options_valid_) {
    SetError(error, "slip events: " + options_error_);
    return false;
  }
  if (!std::isfinite(sample.t_s) || (rows_ > 0 && !(sample.t_s > last_t_))) {
    std::ostringstream why;
    why << "slip events: row " << rows_ << ": time " << sample.t_s
        << " s is not finite or not after the previous row's";
    SetError(error, why.str());
    return false;
  }
  SlipDetectorUpdate result;
  const std::size_t row = rows_;
  for (int i = 0; i < 2; ++i) {
    const double rate = sample.slip_rate_mps(i);
    const double rate_std = sample.slip_rate_std_mps(i);
    const double p = SlipProbability(rate, rate_std, options_.slip_speed_threshold_mps);
    result.probability(i) = p;
    if (std::isnan(p)) continue;  // missing: hold the state
    OpenEpisode& open = open_[i];
    const double slip = sample.slip_m(i), slip_std = sample.slip_std_m(i);
    const bool slip_given = std::isfinite(slip) && std::isfinite(slip_std) && slip_std >= 0.0;
    if (open.active && p < options_.close_probability) {
      result.closed.push_back(Close(i));
      continue;
    }
    if (!open.active) {
      if (p < options_.open_probability) continue;
      open.active = true;
      SlipEpisode& e = open.episode;
      e.contact = i;
      e.start_row = row;
      e.start_time_s = sample.t_s;
      e.peak_slip_rate_mps = rate;
      e.peak_slip_rate_std_mps = rate_std;
      e.peak_probability = p;
      open.have_slip = slip_given;
      if (slip_given) {
        open.start_slip = slip;
        open.start_slip_std = slip_std;
      }
      SlipOnset onset;
      onset.contact = i;
      onset.row = row;
      onset.t_s = sample.t_s;
      onset.probability = p;
      result.onsets.push_back(onset);
    } else {
      SlipEpisode& e = open.episode;
      if (std::abs(rate) > std::abs(e.peak_slip_rate_mps)) {
        e.peak_slip_rate_mps = rate;
        e.peak_slip_rate_std_mps = rate_std;
      }
      e.peak_probability = std::max(e.peak_probability, p);
      const double dt = sample.t_s - open.last_t;
      open.rate_integral += 0.5 * dt * (rate + open.last_rate);
      open.rate_std_integral += 0.5 * dt * (rate_std + open.last_rate_std);
      open.have_slip = open.have_slip && slip_given;
    }
    open.episode.end_row = row;
    open.episode.end_time_s = sample.t_s;
    open.last_t = sample.t_s;
    open.last_rate = rate;
    open.last_rate_std = rate_std;
    if (slip_given) {
      open.last_slip = slip;
      open.last_slip_std = slip_std;
    }
  }
  last_t_ = sample.t_s;
  ++rows_;
  if (update != nullptr) *update = std::move(result);
  return true;
}

void SlipEventDetector::Finish(std::vector<SlipEpisode>* closed) {
  for (int i = 0; i < 2; ++i) {
    if (!open_[i].active) continue;
    SlipEpisode episode = Close(i);
    episode.open_at_end = true;
    if (closed != nullptr) closed->push_back(episode);
  }
}

bool DetectSlipEpisodes(const std::vector<SlipSample>& samples,
                        const SlipEventOptions& options,
                        const SlipCrossCovariance& cross_covariance,
                        std::vector<SlipEpisode>* episodes, std::string* error) {
  if (episodes == nullptr) {
    SetError(error, "slip events: no output");
    return false;
  }
  std::string why;
  if (!options.IsValid(&why)) {
    SetError(error, "slip events: " + why);
    return false;
  }
  SlipEventDetector detector(options);
  if (cross_covariance) detector.SetCrossCovariance(cross_covariance);
  std::vector<SlipEpisode> result;
  SlipDetectorUpdate update;
  for (const SlipSample& sample : samples) {
    if (!detector.Add(sample, &update, error)) return false;
    result.insert(result.end(), update.closed.begin(), update.closed.end());
  }
  detector.Finish(&result);
  *episodes = std::move(result);
  return true;
}

}  // namespace cradle
