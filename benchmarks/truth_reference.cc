// The truth-tuned references (truth_reference.h).
#include "truth_reference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/LU"
#include "cradle/kinematics.h"
#include "cradle/state_file.h"
#include "solver/white_noise.h"

namespace cradle {
namespace benchmarks {

using cradle::Scenario;
using cradle::StateTrajectory;

namespace {

// ---------------------------------------------------------------------------
// The references: per angle a Kalman filter (+ RTS smoother) of a CV or CA
// model on the row timeline, mapped through the kinematics, its PSDs tuned on
// the ground truth.

constexpr double kGridStep = 1.0 / 6.0;
// log10 of each order's smallest PSD: CV 1e-4 .. 1e6 rad²/s³, CA 1e-4 .. 1e6
// rad²/s⁵.
const double kGridLowest[kNumOrders] = {-4.0, -4.0};
// The prior at an angle's first reading: std of the rate (rad/s; CV and CA)
// and of the acceleration (rad/s², CA), loose against the scenarios' motions
// (a causal filter's early rows weigh in its RMSE: with 10 rad/s² the CA
// filter's θ̇ RMSE was 5-10 % larger, with 1 rad/s² 2-3 % smaller).
constexpr double kPriorRateStd = 3.0, kPriorAccelerationStd = 3.0;

double GridPsd(int order, int i) { return std::pow(10.0, kGridLowest[order] + kGridStep * i); }

struct AngleTrack {
  std::vector<double> theta, theta_dot, sin, cos;  // sin, cos of theta
  std::vector<double> theta_dot_std;  // the model's own (filtered or smoothed covariance)
};

// One angle's readings on the row timeline, NaN where it has none.
struct AngleReadings {
  std::vector<double> t, z;
};

// The white-noise-acceleration (N = 2: theta, rate) or white-noise-jerk
// (N = 3: theta, rate, acceleration) model over dt: transition and the exact
// discrete process covariance for PSD q (white_noise.h's).
template <int N>
void MotionModel(double dt, double q, Eigen::Matrix<double, N, N>* f,
                 Eigen::Matrix<double, N, N>* w) {
  f->setIdentity();
  (*f)(0, 1) = dt;
  if constexpr (N == 2) {
    *w = cradle::internal::WhiteNoiseAccelerationCovariance(dt);
  } else {
    const double dt2 = dt * dt, dt3 = dt2 * dt;
    (*f)(0, 2) = dt2 / 2.0;
    (*f)(1, 2) = dt;
    // The powers with which the reference tables were made.
    const double dt4 = dt3 * dt, dt5 = dt4 * dt;
    *w = cradle::internal::WhiteNoiseJerkCovariance(dt, dt2, dt3, dt4, dt5);
  }
  *w *= q;
}

// The causal filter's and the RTS smoother's estimates of one angle. The
// state starts at the first reading (theta = reading, the rest 0, loose
// prior); rows before it take that state extrapolated back.
template <int N>
void KalmanTracks(const AngleReadings& in, double q, double r, AngleTrack* filtered,
                  AngleTrack* smoothed) {
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;
  const std::size_t n = in.t.size();
  std::vector<Vector> mean_f(n), mean_p(n);
  std::vector<Matrix> cov_f(n), cov_p(n);
  std::vector<Matrix> rts_gain(n);  // row k's: P_f(k) F(k+1)' P_p(k+1)^-1
  Vector mean = Vector::Zero();
  Matrix cov = Matrix::Zero(), f, w;
  std::size_t first = n;
  for (std::size_t k = 0; k < n; ++k) {
    const double z = in.z[k];
    if (first < k) {
      MotionModel<N>(in.t[k] - in.t[k - 1], q, &f, &w);
      const Matrix cov_previous = cov;
      mean = f * mean;
      cov = f * cov * f.transpose() + w;
      rts_gain[k - 1] = cov_previous * f.transpose() * cov.inverse();
    }
    mean_p[k] = mean;
    cov_p[k] = cov;
    if (!std::isnan(z)) {
      if (first == n) {
        first = k;
        mean.setZero();
        mean(0) = z;
        cov.setZero();
        cov(0, 0) = r;
        cov(1, 1) = kPriorRateStd * kPriorRateStd;
        if constexpr (N == 3) cov(2, 2) = kPriorAccelerationStd * kPriorAccelerationStd;
      } else {
        const double s = cov(0, 0) + r;
        const Vector gain = cov.col(0) / s;
        mean += gain * (z - mean(0));
        cov -= gain * cov.row(0);
        cov = 0.5 * (cov + cov.transpose()).eval();
      }
    }
    mean_f[k] = mean;
    cov_f[k] = cov;
  }
  filtered->theta.assign(n, std::nan(""));
  filtered->theta_dot.assign(n, std::nan(""));
  filtered->theta_dot_std.assign(n, 0.0);
  *smoothed = *filtered;
  if (first == n) return;
  Vector x = mean_f[n - 1];
  Matrix p = cov_f[n - 1];  // the RTS smoother's covariance
  for (std::size_t k = n; k-- > first;) {
    if (k + 1 < n) {
      x = mean_f[k] + rts_gain[k] * (x - mean_p[k + 1]);
      p = cov_f[k] + rts_gain[k] * (p - cov_p[k + 1]) * rts_gain[k].transpose();
    }
    smoothed->theta[k] = x(0);
    smoothed->theta_dot[k] = x(1);
    smoothed->theta_dot_std[k] = std::sqrt(std::max(p(1, 1), 0.0));
    filtered->theta[k] = mean_f[k](0);
    filtered->theta_dot[k] = mean_f[k](1);
    filtered->theta_dot_std[k] = std::sqrt(std::max(cov_f[k](1, 1), 0.0));
  }
  // (rows before the first reading: no std, left out of the NEES)
  for (std::size_t k = 0; k < first; ++k) {
    MotionModel<N>(in.t[k] - in.t[first], q, &f, &w);
    const Vector back_f = f * mean_f[first], back_s = f * x;
    filtered->theta[k] = back_f(0);
    filtered->theta_dot[k] = back_f(1);
    smoothed->theta[k] = back_s(0);
    smoothed->theta_dot[k] = back_s(1);
  }
  for (AngleTrack* track : {filtered, smoothed}) {
    track->sin.resize(n);
    track->cos.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      track->sin[k] = std::sin(track->theta[k]);
      track->cos[k] = std::cos(track->theta[k]);
    }
  }
}

// Per row what the mapped estimate's errors need: the arm offset and its
// rate, and per group column (i = 2 g + c, kGroups order) the truth (0 where
// not finite) with its weight (1, or 0 there).
struct Problem {
  cradle::Model model;
  const cradle::SimulationResult* sim = nullptr;
  std::vector<Eigen::Vector2d> offset, offset_dot;
  std::vector<double> truth, weight;  // row k's column i at 2 kNumGroups k + i
  std::array<double, kNumGroups> count{};
};

// The state columns of each group of kGroups.
const int kGroupColumns[kNumGroups][2] = {
    {cradle::StateColumn::kL1, cradle::StateColumn::kL2},
    {cradle::StateColumn::kL1Dot, cradle::StateColumn::kL2Dot},
    {cradle::StateColumn::kD1, cradle::StateColumn::kD2},
    {cradle::StateColumn::kD1Dot, cradle::StateColumn::kD2Dot},
    {cradle::StateColumn::kTheta1Dot, cradle::StateColumn::kTheta2Dot},
    {cradle::StateColumn::kP3x, cradle::StateColumn::kP3y}};

Problem MakeProblem(const Scenario& scenario, const cradle::SimulationResult& sim) {
  const cradle::TactileLog& log = sim.log;
  const std::size_t n = log.samples.size();
  Problem p;
  p.model = scenario.model;
  p.sim = &sim;
  p.offset.assign(n, scenario.model.arm_offset);
  p.offset_dot.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (log.samples[k].has_arm_offset()) p.offset[k] = log.samples[k].arm_offset;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? k : k + 1;
    p.offset_dot[k] = (p.offset[b] - p.offset[a]) / (log.samples[b].t - log.samples[a].t);
  }
  p.truth.resize(2 * kNumGroups * n);
  p.weight.resize(2 * kNumGroups * n);
  for (std::size_t k = 0; k < n; ++k) {
    for (int i = 0; i < 2 * kNumGroups; ++i) {
      const double truth = sim.truth.rows[k].value[kGroupColumns[i / 2][i % 2]];
      const bool finite = std::isfinite(truth);
      p.truth[2 * kNumGroups * k + i] = finite ? truth : 0.0;
      p.weight[2 * kNumGroups * k + i] = finite ? 1.0 : 0.0;
      p.count[i / 2] += finite ? 1.0 : 0.0;
    }
  }
  return p;
}

// The two angles' tracks mapped through eqs. 11, 12, 17, 18 and 7 (a row
// where eq. 11 is singular keeps the previous row's l and l̇), each group's
// RMSE against the truth as cradle::Evaluate computes it, but infinite if the
// mapping is not finite somewhere. The kinematics of cradle/kinematics.h
// written out on the tracks' sines and cosines: the search's inner loop.
std::array<double, kNumGroups> MappedRmse(const Problem& p, const AngleTrack& a1,
                                          const AngleTrack& a2) {
  const double r_a = p.model.arm_radius, min_abs_sin = p.model.min_abs_sin;
  const std::size_t n = a1.theta.size();
  double sum[2 * kNumGroups] = {};
  double l1 = 0.5 * p.model.link_lengths(0), l2 = 0.5 * p.model.link_lengths(1);
  double l1_dot = 0.0, l2_dot = 0.0, l1_0 = 0.0, l2_0 = 0.0;
  const double theta1_0 = a1.theta[0], theta2_0 = a2.theta[0];
  for (std::size_t k = 0; k < n; ++k) {
    const double s1 = a1.sin[k], c1 = a1.cos[k], s2 = a2.sin[k], c2 = a2.cos[k];
    const double w1 = a1.theta_dot[k], w2 = a2.theta_dot[k];
    const double det = s2 * c1 - c2 * s1;  // sin(theta2 - theta1)
    if (std::abs(det) >= min_abs_sin) {
      const double inverse = 1.0 / det;
      const double b0 = p.offset[k](0) - r_a * (c1 - c2), b1 = p.offset[k](1) - r_a * (s1 - s2);
      l1 = (c2 * b0 + s2 * b1) * inverse;
      l2 = -(c1 * b0 + s1 * b1) * inverse;
      const double v0 = (r_a * s1 + l1 * c1) * w1 + (-r_a * s2 + l2 * c2) * w2 + p.offset_dot[k](0);
      const double v1 = (-r_a * c1 + l1 * s1) * w1 + (r_a * c2 + l2 * s2) * w2 + p.offset_dot[k](1);
      l1_dot = (c2 * v0 + s2 * v1) * inverse;
      l2_dot = -(c1 * v0 + s1 * v1) * inverse;
    }
    if (k == 0) {
      l1_0 = l1;
      l2_0 = l2;
    }
    const double value[2 * kNumGroups] = {
        l1,
        l2,
        l1_dot,
        l2_dot,
        l1 - l1_0 + r_a * (a1.theta[k] - theta1_0),
        l2 - l2_0 - r_a * (a2.theta[k] - theta2_0),
        l1_dot + r_a * w1,
        l2_dot - r_a * w2,
        w1,
        w2,
        r_a * c1 - l1 * s1,
        r_a * s1 + l1 * c1};
    const double* truth = &p.truth[2 * kNumGroups * k];
    const double* weight = &p.weight[2 * kNumGroups * k];
    for (int i = 0; i < 2 * kNumGroups; ++i) {
      const double error = value[i] - truth[i];
      sum[i] += weight[i] * error * error;
    }
  }
  std::array<double, kNumGroups> rmse;
  for (int g = 0; g < kNumGroups; ++g) {
    const double total = sum[2 * g] + sum[2 * g + 1];
    rmse[g] = std::isfinite(total) && p.count[g] > 0 ? std::sqrt(total / p.count[g])
                                                     : std::numeric_limits<double>::infinity();
  }
  return rmse;
}

// The same through cradle's own kinematics functions and cradle::Evaluate,
// for the values reported; and the NEES and 2-sigma coverage of theta_dot
// by the tracks' own std (optional).
std::array<double, kNumGroups> LibraryRmse(const Problem& p, const AngleTrack& a1,
                                           const AngleTrack& a2,
                                           cradle::ErrorMetrics* theta_dot_metrics = nullptr) {
  const double r_a = p.model.arm_radius;
  const cradle::TactileLog& log = p.sim->log;
  StateTrajectory mapped;
  mapped.has_std = true;  // theta_dot's only; a std of 0 is left out of the NEES
  Eigen::Vector2d l = 0.5 * p.model.link_lengths, l_dot = Eigen::Vector2d::Zero();
  Eigen::Vector2d theta0, l0;
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    const Eigen::Vector2d theta(a1.theta[k], a2.theta[k]);
    const Eigen::Vector2d theta_dot(a1.theta_dot[k], a2.theta_dot[k]);
    if (cradle::SolveLinkLengths<double>(theta(0), theta(1), r_a, p.offset[k], p.model.min_abs_sin,
                                         &l)) {
      cradle::SolveLinkVelocities<double>(theta(0), theta(1), l(0), l(1), theta_dot(0),
                                          theta_dot(1), r_a, p.offset_dot[k], p.model.min_abs_sin,
                                          &l_dot);
    }
    if (k == 0) {
      theta0 = theta;
      l0 = l;
    }
    const Eigen::Vector2d d = cradle::Slip<double>(l - l0, theta - theta0, r_a);
    const Eigen::Vector2d d_dot = cradle::SlipRate<double>(l_dot, theta_dot, r_a);
    const Eigen::Vector2d p3 = cradle::JointFromRightArm(theta(0), l(0), r_a);
    cradle::StateRow row;
    row.t = log.samples[k].t;
    row.value = {theta(0), theta(1), l(0),     l(1),     theta_dot(0), theta_dot(1), l_dot(0),
                 l_dot(1), d(0),     d(1),     d_dot(0), d_dot(1),     p3(0),        p3(1)};
    row.std.fill(0.0);
    row.std[cradle::StateColumn::kTheta1Dot] = a1.theta_dot_std[k];
    row.std[cradle::StateColumn::kTheta2Dot] = a2.theta_dot_std[k];
    mapped.rows.push_back(row);
  }
  std::array<double, kNumGroups> rmse;
  rmse.fill(std::numeric_limits<double>::infinity());
  cradle::EvaluationReport report;
  std::string error;
  if (!cradle::Evaluate(p.sim->truth, mapped, &report, &error)) return rmse;
  for (int g = 0; g < kNumGroups; ++g) {
    for (const cradle::ErrorMetrics& m : report.groups) {
      if (m.name == kGroups[g] && m.non_finite == 0 && std::isfinite(m.rmse)) rmse[g] = m.rmse;
      if (m.name == kGroups[g] && g == kThetaDotGroup && theta_dot_metrics != nullptr) {
        *theta_dot_metrics = m;
      }
    }
  }
  return rmse;
}


int fast_mapping_mismatches = 0;  // MappedRmse and LibraryRmse disagreeing

// The smallest RMSE per group over the (q1, q2) index pairs of the grid,
// each pair mapped at most once for all groups.
class PairSearch {
 public:
  using Groups = std::array<double, kNumGroups>;
  using Pairs = std::array<std::array<int, 2>, kNumGroups>;

  PairSearch(const Problem& problem, const std::vector<AngleTrack>& tracks1,
             const std::vector<AngleTrack>& tracks2)
      : problem_(problem), tracks1_(tracks1), tracks2_(tracks2),
        memo_(kGridSize * kGridSize), done_(kGridSize * kGridSize, false) {}

  // Every pair (61 x 61).
  void Exhaustive(Groups* best, Pairs* index) {
    best->fill(std::numeric_limits<double>::infinity());
    for (int i1 = 0; i1 < kGridSize; ++i1) {
      for (int i2 = 0; i2 < kGridSize; ++i2) Consider(i1, i2, best, index);
    }
  }

  // Every second index of both (31 x 31); around each group's best few
  // local minima of that the full grid's 5 x 5 neighbourhood, then steps to
  // the best of the 3 x 3 neighbourhood until none improves. About a third of
  // the pairs, and the exhaustive search's minimum in all but a few
  // group-runs (within a few % there).
  void CoarseToFine(Groups* best, Pairs* index) {
    best->fill(std::numeric_limits<double>::infinity());
    constexpr int kCoarse = (kGridSize + 1) / 2;
    for (int g = 0; g < kNumGroups; ++g) {
      // The coarse grid's local minima (over its 8 neighbours), best first.
      std::vector<std::pair<double, int>> minima;
      for (int c1 = 0; c1 < kCoarse; ++c1) {
        for (int c2 = 0; c2 < kCoarse; ++c2) {
          const double v = At(2 * c1, 2 * c2)[g];
          bool minimum = std::isfinite(v);
          for (int d1 = -1; d1 <= 1 && minimum; ++d1) {
            for (int d2 = -1; d2 <= 1 && minimum; ++d2) {
              const int n1 = c1 + d1, n2 = c2 + d2;
              if ((d1 || d2) && n1 >= 0 && n2 >= 0 && n1 < kCoarse && n2 < kCoarse) {
                minimum = !(At(2 * n1, 2 * n2)[g] < v);
              }
            }
          }
          if (minimum) minima.push_back({v, c1 * kCoarse + c2});
        }
      }
      std::sort(minima.begin(), minima.end());
      if (minima.size() > kCandidates) minima.resize(kCandidates);
      for (const auto& candidate : minima) {
        const int c1 = 2 * (candidate.second / kCoarse), c2 = 2 * (candidate.second % kCoarse);
        int at[2] = {c1, c2};
        double value = candidate.first;
        Window(g, c1, c2, 2, at, &value);
        for (int step = 0; step < 4 * kGridSize; ++step) {
          if (!Window(g, at[0], at[1], 1, at, &value)) break;
        }
        if (value < (*best)[g]) {
          (*best)[g] = value;
          (*index)[g] = {at[0], at[1]};
        }
      }
    }
  }

 private:
  static constexpr std::size_t kCandidates = 3;

  const Groups& At(int i1, int i2) {
    const int key = i1 * kGridSize + i2;
    if (!done_[key]) {
      memo_[key] = MappedRmse(problem_, tracks1_[i1], tracks2_[i2]);
      done_[key] = true;
    }
    return memo_[key];
  }

  void Consider(int i1, int i2, Groups* best, Pairs* index) {
    const Groups& rmse = At(i1, i2);
    for (int g = 0; g < kNumGroups; ++g) {
      if (rmse[g] < (*best)[g]) {
        (*best)[g] = rmse[g];
        (*index)[g] = {i1, i2};
      }
    }
  }

  // Moves *at to the best pair within +-radius of (i1, i2) if that improves
  // on *value.
  bool Window(int g, int i1, int i2, int radius, int at[2], double* value) {
    bool moved = false;
    for (int j1 = std::max(0, i1 - radius); j1 <= std::min(kGridSize - 1, i1 + radius); ++j1) {
      for (int j2 = std::max(0, i2 - radius); j2 <= std::min(kGridSize - 1, i2 + radius); ++j2) {
        const double v = At(j1, j2)[g];
        if (v < *value) {
          *value = v;
          at[0] = j1;
          at[1] = j2;
          moved = true;
        }
      }
    }
    return moved;
  }

  const Problem& problem_;
  const std::vector<AngleTrack>& tracks1_;
  const std::vector<AngleTrack>& tracks2_;
  std::vector<Groups> memo_;
  std::vector<bool> done_;
};

}  // namespace

int FastMappingMismatches() { return fast_mapping_mismatches; }

void TruthTunedAngleSmoothers(const std::vector<double>& t, const std::vector<double>& readings,
                              double reading_variance, const std::vector<double>& truth_theta,
                              const std::vector<double>& truth_theta_dot, AngleSmoothed* by_theta,
                              AngleSmoothed* by_rate) {
  const AngleReadings in{t, readings};
  double best[2] = {std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity()};
  for (int order = 0; order < kNumOrders; ++order) {
    for (int i = 0; i < kGridSize; ++i) {
      AngleTrack filtered, smoothed;
      if (order == 0) {
        KalmanTracks<2>(in, GridPsd(order, i), reading_variance, &filtered, &smoothed);
      } else {
        KalmanTracks<3>(in, GridPsd(order, i), reading_variance, &filtered, &smoothed);
      }
      double error[2] = {0.0, 0.0};
      for (std::size_t k = 0; k < t.size(); ++k) {
        error[0] += (smoothed.theta[k] - truth_theta[k]) * (smoothed.theta[k] - truth_theta[k]);
        error[1] += (smoothed.theta_dot[k] - truth_theta_dot[k]) *
                    (smoothed.theta_dot[k] - truth_theta_dot[k]);
      }
      AngleSmoothed* out[2] = {by_theta, by_rate};
      for (int criterion = 0; criterion < 2; ++criterion) {
        if (!(error[criterion] < best[criterion])) continue;  // a tie goes to CV, the lower q
        best[criterion] = error[criterion];
        out[criterion]->theta = smoothed.theta;
        out[criterion]->theta_dot = smoothed.theta_dot;
      }
    }
  }
}

// [0]: the smoother, [1]: the filter. With `exhaustive` every pair of PSDs,
// else PairSearch::CoarseToFine.
std::array<ReferenceResult, 2> Reference(const Scenario& scenario,
                                         const cradle::SimulationResult& sim,
                                         bool exhaustive) {
  const cradle::TactileLog& log = sim.log;
  const std::size_t n = log.samples.size();
  const Problem problem = MakeProblem(scenario, sim);
  // Each angle's track once per kind (0 smoother, 1 filter), order and PSD.
  std::vector<AngleTrack> tracks[2][kNumOrders][2];
  for (int angle = 0; angle < 2; ++angle) {
    // The reading variance the simulation drew.
    const double theta_std = scenario.noise.skin_theta_std(angle);
    const double r = theta_std * theta_std +
                     scenario.noise.taxel_pitch * scenario.noise.taxel_pitch / 12.0;
    AngleReadings readings;
    readings.t.resize(n);
    readings.z.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      readings.t[k] = log.samples[k].t;
      readings.z[k] = angle == 0 ? log.samples[k].theta1 : log.samples[k].theta2;
    }
    for (int order = 0; order < kNumOrders; ++order) {
      tracks[0][order][angle].resize(kGridSize);
      tracks[1][order][angle].resize(kGridSize);
      for (int i = 0; i < kGridSize; ++i) {
        AngleTrack* smoothed = &tracks[0][order][angle][i];
        AngleTrack* filtered = &tracks[1][order][angle][i];
        if (order == 0) {
          KalmanTracks<2>(readings, GridPsd(order, i), r, filtered, smoothed);
        } else {
          KalmanTracks<3>(readings, GridPsd(order, i), r, filtered, smoothed);
        }
      }
    }
  }
  std::array<ReferenceResult, 2> out;
  for (int kind = 0; kind < 2; ++kind) {
    ReferenceResult& result = out[kind];
    result.rmse.fill(std::numeric_limits<double>::infinity());
    result.order.fill(0);
    for (int order = 0; order < kNumOrders; ++order) {
      const std::vector<AngleTrack>& tracks1 = tracks[kind][order][0];
      const std::vector<AngleTrack>& tracks2 = tracks[kind][order][1];
      PairSearch search(problem, tracks1, tracks2);
      std::array<double, kNumGroups> best;
      std::array<std::array<int, 2>, kNumGroups>& index = result.index[order];
      if (exhaustive) {
        search.Exhaustive(&best, &index);
      } else {
        search.CoarseToFine(&best, &index);
      }
      // The winners' values through the library.
      for (int g = 0; g < kNumGroups; ++g) {
        cradle::ErrorMetrics theta_dot;
        const std::array<double, kNumGroups> exact =
            LibraryRmse(problem, tracks1[index[g][0]], tracks2[index[g][1]], &theta_dot);
        result.order_rmse[order][g] = exact[g];
        if (!(std::abs(exact[g] - best[g]) <= 1e-9 * best[g])) ++fast_mapping_mismatches;
        if (exact[g] < result.rmse[g]) {  // a tie goes to CV
          result.rmse[g] = exact[g];
          result.order[g] = order;
          if (g == kThetaDotGroup) result.theta_dot = theta_dot;
        }
      }
    }
  }
  return out;
}

}  // namespace benchmarks
}  // namespace cradle
