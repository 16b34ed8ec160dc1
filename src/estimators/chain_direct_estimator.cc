// The direct estimate of an object of N links on M arms (EstimateChainDirect):
// the paper's per-step solution (eqs. 11, 12, 17, 18) with the closures of
// every pair of consecutive contacts (model/chain_geometry.h) in place of
// the two-link ones.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "ceres/jet.h"
#include "cradle/direct_estimator.h"
#include "estimators/contacted_pair.h"
#include "estimators/direct_estimator_internal.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "model/time_unit.h"
#include "solver/chain_inputs.h"

namespace cradle {
namespace {

using internal::ChainGeometry;

// Each row's outputs are functions of three readings per arm: its latest,
// the one before it (the rate) and the reference row's (the slip's origin).
constexpr int kReadingUses = 3;
constexpr int kMaxInputs = kReadingUses * kMaxLogContacts;
using Jet = ceres::Jet<double, kMaxInputs>;

int InputIndex(int contact, int use) { return kReadingUses * contact + use; }

// The x (m entries) minimizing |r(x)|^2 for a residual affine in x,
// r(x) = A x + b with A and b read off r at 0 and at the unit vectors: the
// closures are affine in the lengths given the angles (eq. 11), and their
// rates in the lengths' rates (eq. 17). Normal equations and a Cholesky
// factorization: m <= 4, and A is well conditioned wherever
// SolveContactLengths has found the row solvable. Templated for the Jets
// that carry the derivatives by the readings.
template <typename T, typename Residual>
void SolveAffineLeastSquares(const Residual& residual, int rows, int m, std::vector<T>* x) {
  std::vector<T> zero(m, T(0.0)), b(rows), column(rows);
  std::vector<std::vector<T>> a(m, std::vector<T>(rows));
  residual(zero, &b);
  for (int j = 0; j < m; ++j) {
    std::vector<T> unit = zero;
    unit[j] = T(1.0);
    residual(unit, &column);
    for (int r = 0; r < rows; ++r) a[j][r] = column[r] - b[r];
  }
  // N = A^T A, g = -A^T b; N = L L^T.
  std::vector<std::vector<T>> n(m, std::vector<T>(m, T(0.0)));
  std::vector<T> g(m, T(0.0));
  for (int i = 0; i < m; ++i) {
    for (int r = 0; r < rows; ++r) g[i] -= a[i][r] * b[r];
    for (int j = 0; j <= i; ++j) {
      for (int r = 0; r < rows; ++r) n[i][j] += a[i][r] * a[j][r];
    }
  }
  for (int j = 0; j < m; ++j) {
    for (int k = 0; k < j; ++k) n[j][j] -= n[j][k] * n[j][k];
    using std::sqrt;
    n[j][j] = sqrt(n[j][j]);
    for (int i = j + 1; i < m; ++i) {
      for (int k = 0; k < j; ++k) n[i][j] -= n[i][k] * n[j][k];
      n[i][j] /= n[j][j];
    }
  }
  std::vector<T>& out = *x;
  out.assign(m, T(0.0));
  for (int i = 0; i < m; ++i) {  // L y = g
    T sum = g[i];
    for (int k = 0; k < i; ++k) sum -= n[i][k] * out[k];
    out[i] = sum / n[i][i];
  }
  for (int i = m - 1; i >= 0; --i) {  // L^T x = y
    T sum = out[i];
    for (int k = i + 1; k < m; ++k) sum -= n[k][i] * out[k];
    out[i] = sum / n[i][i];
  }
}

int ClosureRowCount(const ChainGeometry& geometry) {
  int rows = 0;
  for (int k = 0; k + 1 < geometry.contact_count(); ++k) rows += ClosureRows(geometry, k);
  return rows;
}

// Eq. 11 for every pair: the lengths at the angles `theta`.
template <typename T>
std::vector<T> ContactLengths(const ChainGeometry& geometry, const std::vector<T>& theta) {
  const int m = geometry.contact_count();
  std::vector<T> l;
  SolveAffineLeastSquares<T>(
      [&](const std::vector<T>& lengths, std::vector<T>* r) {
        int row = 0;
        for (int k = 0; k + 1 < m; ++k) {
          row += internal::ClosureResidual<T>(geometry, k, theta.data(), lengths.data(), nullptr,
                                              r->data() + row);
        }
      },
      ClosureRowCount(geometry), m, &l);
  return l;
}

// Eq. 17 for every pair: the lengths' rates, arm 2's centre moving at
// `arm2_centre_dot` (m/s; zero: the arms at rest).
template <typename T>
std::vector<T> ContactLengthRates(const ChainGeometry& geometry, const std::vector<T>& theta,
                                  const std::vector<T>& theta_dot, const std::vector<T>& l,
                                  const Eigen::Vector2d& arm2_centre_dot) {
  const int m = geometry.contact_count();
  std::vector<T> l_dot;
  SolveAffineLeastSquares<T>(
      [&](const std::vector<T>& rates, std::vector<T>* r) {
        std::vector<internal::ContactMotion<T>> motion(m);
        for (int k = 0; k < m; ++k) {
          motion[k].theta = theta[k];
          motion[k].theta_dot = theta_dot[k];
          motion[k].l = l[k];
          motion[k].l_dot = rates[k];
        }
        motion[1].centre_dot = arm2_centre_dot.cast<T>();
        int row = 0;
        for (int k = 0; k + 1 < m; ++k) {
          row += internal::ClosureRateResidual<T>(geometry, k, motion[k], motion[k + 1],
                                                  r->data() + row);
        }
      },
      ClosureRowCount(geometry), m, &l_dot);
  return l_dot;
}

std::vector<double> Values(const std::vector<Jet>& jets) {
  std::vector<double> out;
  for (const Jet& j : jets) out.push_back(j.a);
  return out;
}

// Per arm, the latest reading at or before each row and the one before it
// (the first two, before the second arrives), advanced row by row.
class ReadingCursor {
 public:
  ReadingCursor(const TactileLog& log, int contact) : contact_(contact) {
    for (std::size_t k = 0; k < log.samples.size() && count_ < 2; ++k) {
      if (log.samples[k].has_theta(contact)) first_[count_++] = k;
    }
  }
  bool has_two() const { return count_ >= 2; }
  void Advance(const TactileLog& log, std::size_t k) {
    if (log.samples[k].has_theta(contact_)) {
      before_last_ = last_;
      last_ = k;
      ++seen_;
    }
  }
  std::size_t current() const { return seen_ < 2 ? first_[0] : last_; }
  std::size_t previous() const { return seen_ < 2 ? first_[1] : before_last_; }

 private:
  int contact_;
  std::size_t first_[2] = {0, 0};
  int count_ = 0;
  std::size_t last_ = 0, before_last_ = 0, seen_ = 0;
};

// Where one row's hanging links hang (chain_statics.h, started from the
// previous row's), with their derivatives by the readings: the implicit
// function theorem's by theta and l, chained with theta's and l's own.
bool HangingAngleJets(const Model& model, const ChainGeometry& geometry,
                      const StateLayout& layout, const std::vector<Jet>& theta,
                      const std::vector<Jet>& l, std::vector<double>* start,
                      std::vector<Jet>* angles, std::string* problem) {
  const std::vector<double> theta_values = Values(theta), l_values = Values(l);
  Eigen::MatrixXd by_theta, by_l;
  if (!internal::HangingAngles(model, geometry, layout, theta_values, l_values, start, problem) ||
      !internal::HangingAngleDerivatives(model, geometry, layout, theta_values, l_values, *start,
                                         &by_theta, &by_l, problem)) {
    return false;
  }
  angles->assign(start->size(), Jet(0.0));
  for (std::size_t h = 0; h < start->size(); ++h) {
    Jet& angle = (*angles)[h];
    angle.a = (*start)[h];
    for (std::size_t c = 0; c < theta.size(); ++c) {
      const Eigen::Index row = static_cast<Eigen::Index>(h), col = static_cast<Eigen::Index>(c);
      angle.v += by_theta(row, col) * theta[c].v + by_l(row, col) * l[c].v;
    }
  }
  return true;
}

}  // namespace

bool EstimateChainDirect(const Model& model, const TactileLog& log,
                         ChainStateTrajectory* estimate, std::string* error) {
  if (!model.is_chain()) {
    *error = "EstimateChainDirect takes an object of N links on M arms (a model with "
             "'contacts:'); the paper's object is estimated by EstimateDirect";
    return false;
  }
  std::string problem;
  if (!model.IsValid(&problem)) {
    *error = "invalid model: " + problem;
    return false;
  }
  if (model.has_calibration_tolerance()) {
    Model pair;
    std::string why;
    const bool window_layout = internal::ContactedPairModel(model, &pair, &why);
    *error = model.chain.where +
             "the contacts' calibration tolerances (radius_std, offset_std, theta_bias_std) are "
             "taken by the window modes (online, fixed-lag, batch) only for now, on the "
             "person's layout" +
             (window_layout ? std::string("; direct mode would report a std without them")
                            : std::string(", which this object's is not: no mode estimates it "
                                          "with them yet (leave them out, or 0)"));
    return false;
  }
  const ChainGeometry geometry = internal::ChainGeometryOfModel(model);
  const int m = geometry.contact_count();
  if (log.contacts < m) {
    *error = "the log has the readings of " + std::to_string(log.contacts) +
             " arms; the model's object rests on " + std::to_string(m);
    return false;
  }
  if (log.has_arm_offset_columns && m != 2) {
    *error = "the log has arm offset columns (x_rl, y_rl), arm 2's centre; an object on " +
             std::to_string(m) + " arms takes its arms' offsets from the model only, for now";
    return false;
  }
  // Arm 2's centre (the log's x_rl, y_rl where it has them) and its rate, by
  // the paper's object's rule (chain_inputs.h): the latest logged value (the
  // model's before the first), its rate the backward difference of the two
  // latest logged values.
  const internal::InputBuilder first_inputs(model.chain.contacts[1].offset,
                                            std::numeric_limits<double>::infinity());
  StateLayout layout;
  if (!StateLayout::Create(model.topology(), &layout, error)) return false;
  const std::vector<TactileSample>& samples = log.samples;
  const std::size_t n = samples.size();
  if (n == 0) {
    *error = "the log has no rows";
    return false;
  }
  // The time unit as EstimateLog checks it (a log in ms would make every
  // rate a thousandth of its value).
  std::vector<double> steps_s;
  for (std::size_t k = 1; k < n && steps_s.size() < internal::kTimeUnitSteps; ++k) {
    steps_s.push_back(samples[k].t - samples[k - 1].t);
  }
  if (const std::string unit = internal::TimeUnitError(std::move(steps_s)); !unit.empty()) {
    *error = unit;
    return false;
  }
  std::vector<ReadingCursor> first;
  for (int c = 0; c < m; ++c) {
    first.emplace_back(log, c);
    if (!first.back().has_two()) {
      *error = "the log has fewer than two theta" + std::to_string(c + 1) +
               " readings; a rate needs two";
      return false;
    }
  }
  // The first solvable row: the reference of d (eq. 12).
  std::vector<std::size_t> reference_reading(m);
  std::size_t reference = 0;
  ChainGeometry reference_geometry = geometry;
  {
    std::vector<ReadingCursor> cursor = first;
    internal::InputBuilder inputs = first_inputs;
    for (; reference < n; ++reference) {
      std::vector<double> theta(m), l(m);
      for (int c = 0; c < m; ++c) {
        cursor[c].Advance(log, reference);
        reference_reading[c] = cursor[c].current();
        theta[c] = samples[reference_reading[c]].theta(c);
      }
      if (log.has_arm_offset_columns) {
        reference_geometry.contacts[1].centre_m = inputs.Add(samples[reference]).arm_offset;
      }
      if (internal::SolveContactLengths(reference_geometry, theta.data(), model.min_abs_sin,
                                        l.data(), &problem)) {
        break;
      }
    }
  }
  if (reference == n) {
    *error = "singular geometry in every row: " + problem;
    return false;
  }

  ChainStateTrajectory out;
  out.layout = layout;
  out.has_std = true;
  out.has_flags = true;
  out.t.resize(n);
  out.value.assign(n, std::vector<double>(layout.columns(), 0.0));
  out.std.assign(n, std::vector<double>(layout.columns(), 0.0));
  out.flags.assign(n, 0u);
  std::vector<bool> solved(n, false);
  std::vector<double> hanging_start;  // the previous row's hanging angles
  std::vector<ReadingCursor> cursor = first;
  // Input i is a reading of contact i / kReadingUses: its skin's variance.
  std::vector<double> variance(m);
  for (int c = 0; c < m; ++c) variance[c] = model.skin_theta_std(c) * model.skin_theta_std(c);
  // The slip's origin: the reference row's angles and lengths, the same
  // inputs (InputIndex(c, 2)) at every row.
  std::vector<Jet> theta_reference(m);
  for (int c = 0; c < m; ++c) {
    theta_reference[c] = Jet(samples[reference_reading[c]].theta(c), InputIndex(c, 2));
  }
  const std::vector<Jet> l_reference = ContactLengths(reference_geometry, theta_reference);
  internal::InputBuilder inputs = first_inputs;
  ChainGeometry row_geometry = geometry;
  for (std::size_t k = 0; k < n; ++k) {
    Eigen::Vector2d arm2_centre_dot = Eigen::Vector2d::Zero();
    if (log.has_arm_offset_columns) {
      row_geometry.contacts[1].centre_m = inputs.Add(samples[k]).arm_offset;
      arm2_centre_dot = inputs.LoggedArmOffsetRate();
    }
    out.t[k] = samples[k].t;
    std::vector<Jet> theta(m), theta_dot(m);
    // Which reading each input is (arm, row): one reading entering twice
    // (the reference row's is the latest) counts once, its derivatives summed.
    std::array<std::size_t, kMaxInputs> source{};
    for (int c = 0; c < m; ++c) {
      cursor[c].Advance(log, k);
      if (!samples[k].has_theta(c)) out.flags[k] |= StateLayout::MissingFlag(c);
      const std::array<std::size_t, kReadingUses> rows = {cursor[c].current(), cursor[c].previous(),
                                                         reference_reading[c]};
      std::array<Jet, kReadingUses> in;
      for (int use = 0; use < kReadingUses; ++use) {
        const int i = InputIndex(c, use);
        in[use] = Jet(samples[rows[use]].theta(c), i);
        source[i] = rows[use] * kMaxLogContacts + static_cast<std::size_t>(c);
      }
      theta[c] = in[0];
      theta_dot[c] = (in[0] - in[1]) / (samples[rows[0]].t - samples[rows[1]].t);
    }
    std::vector<double> l_check(m);
    const std::vector<double> theta_values = Values(theta);
    solved[k] = internal::SolveContactLengths(row_geometry, theta_values.data(), model.min_abs_sin,
                                              l_check.data(), &problem);
    std::vector<Jet> column(layout.columns(), Jet(0.0));
    for (int c = 0; c < m; ++c) {
      column[layout.theta_column(c)] = theta[c];
      column[layout.theta_dot_column(c)] = theta_dot[c];
    }
    std::vector<Jet> l, hanging;
    if (solved[k]) {
      l = ContactLengths(row_geometry, theta);
      solved[k] =
          HangingAngleJets(model, row_geometry, layout, theta, l, &hanging_start, &hanging,
                           &problem);
    }
    if (solved[k]) {
      const std::vector<Jet> l_dot = ContactLengthRates(row_geometry, theta, theta_dot, l, arm2_centre_dot);
      for (int c = 0; c < m; ++c) {
        const internal::ChainContact& contact = row_geometry.contacts[c];
        column[layout.l_column(c)] = l[c];
        column[layout.l_dot_column(c)] = l_dot[c];
        column[layout.d_column(c)] =
            internal::ContactSlip(contact, l[c] - l_reference[c], theta[c] - theta_reference[c]);
        column[layout.d_dot_column(c)] = internal::ContactSlip(contact, l_dot[c], theta_dot[c]);
        const double a = geometry.link_lengths_m[contact.link];
        if (l[c].a <= 0.0 || l[c].a >= a) out.flags[k] |= StateFlag::kLinkEnd;
      }
      const std::vector<Vector2<Jet>> joints =
          internal::JointsFromState<Jet>(row_geometry, theta.data(), l.data(), hanging.data());
      for (int j = 0; j + 1 < layout.links(); ++j) {
        column[layout.joint_x_column(j)] = joints[j](0);
        column[layout.joint_y_column(j)] = joints[j](1);
      }
      for (std::size_t i = 0; i < hanging.size(); ++i) {
        column[layout.hanging_angle_column(static_cast<int>(i))] = hanging[i];
      }
    }
    for (int col = 0; col < layout.columns(); ++col) {
      out.value[k][col] = column[col].a;
      double var = 0.0;
      for (int i = 0; i < kReadingUses * m; ++i) {
        bool seen = false;
        for (int j = 0; j < i; ++j) seen = seen || source[j] == source[i];
        if (seen) continue;
        double derivative = 0.0;
        for (int j = i; j < kReadingUses * m; ++j) {
          if (source[j] == source[i]) derivative += column[col].v[j];
        }
        var += variance[i / kReadingUses] * derivative * derivative;
      }
      out.std[k][col] = std::sqrt(var);
    }
  }
  // A singular row holds everything but the angles and their rates from
  // the last solvable row before it (the first solvable row before there is
  // one), as the two-link direct estimate does.
  std::vector<bool> own_column(layout.columns(), false);
  for (int c = 0; c < m; ++c) {
    own_column[layout.theta_column(c)] = own_column[layout.theta_dot_column(c)] = true;
  }
  // The first row solved whole (its closures and its statics).
  std::size_t last_solved = reference;
  while (last_solved < n && !solved[last_solved]) ++last_solved;
  if (last_solved == n) {
    *error = "no row could be solved: " + problem;
    return false;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (solved[k]) {
      last_solved = k;
      continue;
    }
    out.flags[k] |= StateFlag::kSingular;
    for (int col = 0; col < layout.columns(); ++col) {
      if (own_column[col]) continue;
      out.value[k][col] = out.value[last_solved][col];
      out.std[k][col] = out.std[last_solved][col];
    }
  }
  *estimate = std::move(out);
  return true;
}

}  // namespace cradle
