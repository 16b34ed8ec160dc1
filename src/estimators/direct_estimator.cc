#include "cradle/direct_estimator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "ceres/jet.h"
#include "cradle/kinematics.h"
#include "estimators/direct_estimator_internal.h"
#include "solver/chain_inputs.h"
#include "solver/consider_covariance.h"
#include "solver/estimate_row.h"
#include "util/huge_pages.h"
#include "util/parallel_for.h"

namespace cradle {
namespace {

using internal::kStateIndexOfColumn;

// Rows solved by one thread at a time.
constexpr std::size_t kRowsPerPiece = 4096;

// The inputs of one row's outputs: the current, previous and reference
// readings of both sensors, in that order.
constexpr int kNumInputs = 6;
using Jet = ceres::Jet<double, kNumInputs>;

// Row k's outputs as functions of its inputs, in state-column order. At a
// singular configuration only theta and theta_dot are filled, and it returns
// false.
template <typename T>
bool RowOutputs(const std::array<T, kNumInputs>& in, const Eigen::Vector2d& dt, double r_a,
                const Eigen::Vector2d& offset, const Eigen::Vector2d& offset_dot,
                const Eigen::Vector2d& offset_ref, double min_abs_sin,
                std::array<T, kNumStateColumns>* out) {
  const Vector2<T> theta(in[0], in[1]), theta_prev(in[2], in[3]), theta_ref(in[4], in[5]);
  const Vector2<T> theta_dot((theta(0) - theta_prev(0)) / dt(0),
                             (theta(1) - theta_prev(1)) / dt(1));
  out->fill(T(0.0));
  (*out)[StateColumn::kTheta1] = theta(0);
  (*out)[StateColumn::kTheta2] = theta(1);
  (*out)[StateColumn::kTheta1Dot] = theta_dot(0);
  (*out)[StateColumn::kTheta2Dot] = theta_dot(1);
  Vector2<T> l, l_ref, l_dot;
  if (!SolveLinkLengths(theta(0), theta(1), r_a, Vector2<T>(offset.cast<T>()), min_abs_sin, &l) ||
      !SolveLinkLengths(theta_ref(0), theta_ref(1), r_a, Vector2<T>(offset_ref.cast<T>()),
                        min_abs_sin, &l_ref)) {
    return false;
  }
  SolveLinkVelocities(theta(0), theta(1), l(0), l(1), theta_dot(0), theta_dot(1), r_a,
                      Vector2<T>(offset_dot.cast<T>()), min_abs_sin, &l_dot);
  const Vector2<T> d = Slip<T>(l - l_ref, theta - theta_ref, r_a);
  const Vector2<T> d_dot = SlipRate<T>(l_dot, theta_dot, r_a);
  const Vector2<T> p3 = JointFromRightArm(theta(0), l(0), r_a);
  (*out)[StateColumn::kL1] = l(0);
  (*out)[StateColumn::kL2] = l(1);
  (*out)[StateColumn::kL1Dot] = l_dot(0);
  (*out)[StateColumn::kL2Dot] = l_dot(1);
  (*out)[StateColumn::kD1] = d(0);
  (*out)[StateColumn::kD2] = d(1);
  (*out)[StateColumn::kD1Dot] = d_dot(0);
  (*out)[StateColumn::kD2Dot] = d_dot(1);
  (*out)[StateColumn::kP3x] = p3(0);
  (*out)[StateColumn::kP3y] = p3(1);
  return true;
}

// A row's outputs as a state and its covariance: G holds each output's
// derivative by each independent reading (inputs with one source summed),
// scaled by its skin's std relative to skin 1's, s_j / s_1 (input i is skin
// i % 2's): Cov = s_1^2 G G^T.
void RowStateAndCovariance(const std::array<Jet, kNumStateColumns>& outputs,
                           const std::array<std::size_t, kNumInputs>& input_source,
                           const Eigen::Vector2d& theta_std, StateVector* x,
                           StateMatrix* covariance) {
  const Eigen::Vector2d relative_std(1.0, theta_std(1) / theta_std(0));
  Eigen::Matrix<double, kStateSize, kNumInputs> g =
      Eigen::Matrix<double, kStateSize, kNumInputs>::Zero();
  x->setZero();
  for (int c = 0; c < kNumStateColumns; ++c) {
    const int i = kStateIndexOfColumn[c];
    if (i < 0) continue;
    (*x)(i) = outputs[c].a;
    for (int in = 0; in < kNumInputs; ++in) {
      int first = in;  // the first input with this one's source
      for (int j = 0; j < in; ++j) {
        if (input_source[j] == input_source[in]) {
          first = j;
          break;
        }
      }
      g(i, first) += outputs[c].v[in] * relative_std(in % 2);
    }
  }
  *covariance = theta_std(0) * theta_std(0) * g * g.transpose();
}

// Per row, the two readings of one channel that its value and its rate come
// from: the latest reading at or before the row and the one before it (the
// first two readings, before the second one arrives). Advanced row by row,
// so that no per-row table of indices is kept.
struct ReadingPair {
  std::size_t current = 0;
  std::size_t previous = 0;
};

class LatestReadings {
 public:
  // `has_reading(k)` tells whether row k has a reading of the channel.
  template <typename HasReading>
  LatestReadings(std::size_t n, HasReading has_reading) {
    for (std::size_t k = 0; k < n && count_ < 2; ++k) {
      if (has_reading(k)) first_[count_++] = k;
    }
  }
  // Whether the channel has two readings (a rate needs two).
  bool has_two() const { return count_ >= 2; }
  // Rows are passed in order, each once; `reading` says whether row k has one.
  ReadingPair Advance(std::size_t k, bool reading) {
    if (reading) {
      before_last_ = last_;
      last_ = k;
      ++seen_;
    }
    if (seen_ < 2) return {first_[0], first_[1]};
    return {last_, before_last_};
  }

 private:
  std::size_t first_[2] = {0, 0};
  std::size_t count_ = 0;
  std::size_t last_ = 0, before_last_ = 0, seen_ = 0;
};

}  // namespace

bool EstimateDirect(const Model& model, const TactileLog& log,
                    StateTrajectory* estimate, std::string* error) {
  return internal::EstimateDirect(model, log, /*threads=*/0, kRowsPerPiece,
                                  estimate, error);
}

bool EstimateDirect(const Model& model, const TactileLog& log, int threads,
                    StateTrajectory* estimate, std::string* error,
                    const RowStateObserver& observer) {
  return internal::EstimateDirect(model, log, threads, kRowsPerPiece, estimate, error, observer);
}

namespace internal {

bool EstimateDirect(const Model& model, const TactileLog& log, int threads,
                    std::size_t rows_per_piece, StateTrajectory* estimate, std::string* error,
                    const RowStateObserver& observer) {
  rows_per_piece = std::max<std::size_t>(1, rows_per_piece);
  std::string problem;
  if (!model.IsEstimable(error)) return false;
  if (!model.IsValid(&problem)) {
    *error = "invalid model: " + problem;
    return false;
  }
  const std::vector<TactileSample>& samples = log.samples;
  const std::size_t n = samples.size();
  auto has_reading = [&](int sensor, std::size_t k) {
    return sensor == 0 ? samples[k].has_theta1() : samples[k].has_theta2();
  };
  auto make_readings = [&](int sensor) {
    return LatestReadings(n, [&](std::size_t k) { return has_reading(sensor, k); });
  };
  const std::array<LatestReadings, 2> first_readings = {make_readings(0), make_readings(1)};
  for (int sensor = 0; sensor < 2; ++sensor) {
    if (!first_readings[sensor].has_two()) {
      *error = std::string("the log has fewer than two ") + (sensor == 0 ? "theta1" : "theta2") +
               " readings; a rate needs two";
      return false;
    }
  }
  auto reading = [&](int sensor, std::size_t row) {
    return sensor == 0 ? samples[row].theta1 : samples[row].theta2;
  };
  // The arm offset (chain_inputs.h): the latest logged value (the model's
  // before the first), its rate the backward difference of the two latest
  // logged values (zero before there are two). Direct flags no stuck sensor.
  const InputBuilder first_inputs(model.arm_offset, std::numeric_limits<double>::infinity());
  // The first solvable row, and its readings and offset (the reference of d).
  std::size_t reference = 0;
  std::array<std::size_t, 2> reference_reading{};
  Eigen::Vector2d reference_offset = model.arm_offset;
  {
    std::array<LatestReadings, 2> readings = first_readings;
    InputBuilder inputs = first_inputs;
    for (; reference < n; ++reference) {
      for (int sensor = 0; sensor < 2; ++sensor) {
        reference_reading[sensor] =
            readings[sensor].Advance(reference, has_reading(sensor, reference)).current;
      }
      reference_offset = inputs.Add(samples[reference]).arm_offset;
      if (std::abs(ConstraintDeterminant(reading(0, reference_reading[0]),
                                         reading(1, reference_reading[1]))) >= model.min_abs_sin) {
        break;
      }
    }
  }
  if (reference == n) {
    *error = "singular geometry in every row: |sin(theta2 - theta1)| < min_abs_sin = " +
             std::to_string(model.min_abs_sin);
    return false;
  }

  // d's origin for the calibration tolerances' term: the reference row's
  // angles and eq. 11's lengths (the rates do not enter it).
  ConsiderCovariance tolerance(model);
  if (tolerance.enabled()) {
    StateVector x0 = StateVector::Zero();
    x0(StateIndex::kTheta) = reading(0, reference_reading[0]);
    x0(StateIndex::kTheta + 1) = reading(1, reference_reading[1]);
    Eigen::Vector2d l0;
    SolveLinkLengths(x0(StateIndex::kTheta), x0(StateIndex::kTheta + 1), model.arm_radius,
                     reference_offset, model.min_abs_sin, &l0);
    x0.segment<2>(StateIndex::kL) = l0;
    tolerance.SetOrigin(x0);
  }

  const Eigen::Vector2d theta_std(model.skin_theta_std(0), model.skin_theta_std(1));
  const Eigen::Vector2d variance = theta_std.cwiseProduct(theta_std);  // input i: skin i % 2's
  StateTrajectory out;
  out.has_std = true;
  out.has_flags = true;
  internal::ReserveOnHugePages(n, &out.rows);
  out.rows.resize(n);
  // One byte per row, not std::vector<bool>: the pieces below write it from
  // several threads.
  std::vector<unsigned char> solved(n, 0);
  // Where each piece's rows start: the readings and offsets before them.
  // Advancing them is cheap; the rows' outputs (about a microsecond a row,
  // with their derivatives) are what the threads share.
  struct Cursor {
    std::array<LatestReadings, 2> readings;
    InputBuilder inputs;
  };
  std::vector<Cursor> piece_start;
  {
    Cursor cursor{first_readings, first_inputs};
    for (std::size_t k = 0; k < n; ++k) {
      if (k % rows_per_piece == 0) piece_start.push_back(cursor);
      for (int sensor = 0; sensor < 2; ++sensor) {
        cursor.readings[sensor].Advance(k, has_reading(sensor, k));
      }
      cursor.inputs.Add(samples[k]);
    }
  }
  const auto solve_piece = [&](std::size_t piece) {
    Cursor cursor = piece_start[piece];
    const std::size_t end_row = std::min(n, (piece + 1) * rows_per_piece);
    for (std::size_t k = piece * rows_per_piece; k < end_row; ++k) {
      StateRow& row = out.rows[k];
      const Eigen::Vector2d offset = cursor.inputs.Add(samples[k]).arm_offset;
      const Eigen::Vector2d offset_rate = cursor.inputs.LoggedArmOffsetRate();
      row.t = samples[k].t;
      if (!samples[k].has_theta1()) row.flags |= StateFlag::kTheta1Missing;
      if (!samples[k].has_theta2()) row.flags |= StateFlag::kTheta2Missing;
      std::array<Jet, kNumInputs> inputs;
      std::array<std::size_t, kNumInputs> input_source;
      Eigen::Vector2d dt;
      for (int sensor = 0; sensor < 2; ++sensor) {
        const ReadingPair pair = cursor.readings[sensor].Advance(k, has_reading(sensor, k));
        const std::array<std::size_t, 3> rows_used = {pair.current, pair.previous,
                                                      reference_reading[sensor]};
        for (int use = 0; use < 3; ++use) {
          const int i = 2 * use + sensor;
          inputs[i] = Jet(reading(sensor, rows_used[use]), i);
          // Readings are independent; equal ids mean one reading entered twice.
          input_source[i] = 2 * rows_used[use] + static_cast<std::size_t>(sensor);
        }
        dt(sensor) = samples[pair.current].t - samples[pair.previous].t;
      }
      std::array<Jet, kNumStateColumns> outputs;
      solved[k] = RowOutputs(inputs, dt, model.arm_radius, offset, offset_rate,
                             reference_offset, model.min_abs_sin, &outputs);
      if (observer && solved[k]) {
        StateVector x;
        StateMatrix covariance;
        RowStateAndCovariance(outputs, input_source, theta_std, &x, &covariance);
        tolerance.AddToState(x, &covariance);
        observer(k, row.t, x, covariance);
      }
      for (int c = 0; c < kNumStateColumns; ++c) {
        row.value[c] = outputs[c].a;
        // Sum the derivative entries that belong to one reading, then add the
        // independent readings' variances.
        double var = 0.0;
        for (int i = 0; i < kNumInputs; ++i) {
          bool seen = false;
          for (int j = 0; j < i; ++j) seen = seen || input_source[j] == input_source[i];
          if (seen) continue;
          double derivative = 0.0;
          for (int j = i; j < kNumInputs; ++j) {
            if (input_source[j] == input_source[i]) derivative += outputs[c].v[j];
          }
          var += variance(i % 2) * derivative * derivative;
        }
        row.std[c] = std::sqrt(var);
      }
      if (solved[k]) tolerance.AddToRow(&row);
    }
  };
  // Every row's outputs depend only on the log, so the result is the same
  // for any number of threads.
  ParallelFor(piece_start.size(), ThreadCount(threads, piece_start.size()), solve_piece);
  for (std::size_t k = 0; k < n; ++k) {
    for (int i = 0; i < 2; ++i) {
      const double l = out.rows[k].value[StateColumn::kL1 + i];
      if (solved[k] && (l <= 0.0 || l >= model.link_lengths(i))) out.rows[k].flags |= StateFlag::kLinkEnd;
    }
  }
  // A singular row holds the configuration columns of the last solvable row
  // before it, or of the first solvable row when there is none.
  std::size_t last_solved = reference;
  for (std::size_t k = 0; k < n; ++k) {
    if (solved[k]) {
      last_solved = k;
      continue;
    }
    StateRow& row = out.rows[k];
    const StateRow& held = out.rows[last_solved];
    row.flags |= StateFlag::kSingular;
    for (int c : {StateColumn::kL1, StateColumn::kL2, StateColumn::kL1Dot, StateColumn::kL2Dot, StateColumn::kD1, StateColumn::kD2, StateColumn::kD1Dot, StateColumn::kD2Dot, StateColumn::kP3x, StateColumn::kP3y}) {
      row.value[c] = held.value[c];
      row.std[c] = held.std[c];
    }
    // The angles are the row's own; their std gains the skins' bias.
    for (int j = 0; j < 2; ++j) {
      const double bias_std = model.skin_theta_bias_std(j);
      double& theta_std = row.std[StateColumn::kTheta1 + j];
      if (bias_std > 0.0) theta_std = std::hypot(theta_std, bias_std);
    }
    if (observer) {
      StateVector x = StateVector::Zero();
      StateMatrix covariance = StateMatrix::Zero();
      for (int c = 0; c < kNumStateColumns; ++c) {
        const int i = kStateIndexOfColumn[c];
        if (i < 0) continue;
        x(i) = row.value[c];
        covariance(i, i) = row.std[c] * row.std[c];
      }
      // The held row's std has the tolerances' term already.
      observer(k, row.t, x, covariance);
    }
  }
  *estimate = std::move(out);
  return true;
}

}  // namespace internal
}  // namespace cradle
