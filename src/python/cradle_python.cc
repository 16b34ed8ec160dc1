// The extension `cradle._cradle` of the Python package `cradle`
// (src/python/cradle/__init__.py re-exports it): the library's file readers, estimators,
// simulator and evaluation on numpy arrays. Every estimate goes through the
// same functions as the `cradle` tool (EstimateLog; WindowEstimator::Update
// and CalculateEstimate online), so the numbers are the tool's, bit for bit.
// Errors raise ValueError with the library's message ("FILE:LINE: problem").
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "cradle/evaluation.h"
#include "cradle/force_file.h"
#include "cradle/log_estimator.h"
#include "cradle/model.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/slip_events.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "cradle/version.h"
#include "cradle/window_estimator.h"
#include "pybind11/numpy.h"
#include "pybind11/pybind11.h"
#include "pybind11/stl.h"

namespace py = pybind11;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

[[noreturn]] void Fail(const std::string& message) { throw py::value_error(message); }

std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", v);
  return text;
}

// A 1-D array of doubles from any sequence of numbers.
DoubleArray ToArray(const py::handle& object, const std::string& name) {
  DoubleArray array = DoubleArray::ensure(object);
  if (!array) Fail(name + ": expected a sequence of numbers");
  if (array.ndim() != 1) {
    Fail(name + ": expected a 1-D array, got " + std::to_string(array.ndim()) + " dimensions");
  }
  return array;
}

py::array_t<double> ColumnArray(std::size_t n) { return py::array_t<double>(static_cast<py::ssize_t>(n)); }

// ---- logs ----

py::dict LogToDict(const cradle::TactileLog& log) {
  const std::size_t n = log.samples.size();
  py::array_t<double> t = ColumnArray(n), theta1 = ColumnArray(n), theta2 = ColumnArray(n);
  py::array_t<double> x = ColumnArray(log.has_arm_offset_columns ? n : 0);
  py::array_t<double> y = ColumnArray(log.has_arm_offset_columns ? n : 0);
  auto tv = t.mutable_unchecked<1>(), t1 = theta1.mutable_unchecked<1>(),
       t2 = theta2.mutable_unchecked<1>();
  auto xv = x.mutable_unchecked<1>(), yv = y.mutable_unchecked<1>();
  for (std::size_t k = 0; k < n; ++k) {
    const cradle::TactileSample& s = log.samples[k];
    const auto i = static_cast<py::ssize_t>(k);
    tv(i) = s.t;
    t1(i) = s.theta1;
    t2(i) = s.theta2;
    if (log.has_arm_offset_columns) {
      xv(i) = s.arm_offset(0);
      yv(i) = s.arm_offset(1);
    }
  }
  py::dict out;
  out["t"] = t;
  out["theta1"] = theta1;
  out["theta2"] = theta2;
  if (log.has_arm_offset_columns) {
    out["x_rl"] = x;
    out["y_rl"] = y;
  }
  return out;
}

// Checks what ReadTactileLog checks of a file, with the row (0-based) in
// place of the line.
void CheckSample(const cradle::TactileSample& s, std::size_t k, const cradle::TactileSample* previous) {
  const std::string where = "row " + std::to_string(k) + " (t = " + Number(s.t) + "): ";
  if (!std::isfinite(s.t)) Fail("row " + std::to_string(k) + ": t = " + Number(s.t) + " is not a finite time");
  if (previous != nullptr && !(s.t > previous->t)) {
    Fail(where + (s.t == previous->t ? "repeats the previous row's time"
                                     : "is before the previous row's " + Number(previous->t)) +
         "; t must be strictly increasing");
  }
  for (const auto& [name, value] : {std::pair<const char*, double>{"theta1", s.theta1},
                                    {"theta2", s.theta2}}) {
    if (std::isinf(value)) Fail(where + name + " = " + Number(value) + " is not finite (NaN: no reading)");
    if (std::abs(value) > cradle::kMaxAbsTheta) {
      Fail(where + name + " = " + Number(value) +
           " rad is outside +-4 pi; angles are in radians (degrees given?)");
    }
  }
  const double x = s.arm_offset(0), y = s.arm_offset(1);
  if (std::isinf(x) || std::isinf(y)) Fail(where + "the arm offset is not finite (NaN: keep the last)");
  if (std::isnan(x) != std::isnan(y)) Fail(where + "give both x_rl and y_rl or leave both NaN");
  if (!std::isnan(x) && s.arm_offset.norm() > 20.0) {
    Fail(where + "arm offset is more than 20 m long; lengths are in metres");
  }
}

cradle::TactileLog LogFromArrays(const py::handle& t_object, const py::handle& theta1_object,
                                 const py::handle& theta2_object, const py::handle& x_object,
                                 const py::handle& y_object) {
  const DoubleArray t = ToArray(t_object, "t");
  const DoubleArray theta1 = ToArray(theta1_object, "theta1");
  const DoubleArray theta2 = ToArray(theta2_object, "theta2");
  if (x_object.is_none() != y_object.is_none()) Fail("give both x_rl and y_rl or neither");
  const bool offsets = !x_object.is_none();
  DoubleArray x, y;
  if (offsets) {
    x = ToArray(x_object, "x_rl");
    y = ToArray(y_object, "y_rl");
  }
  const py::ssize_t n = t.shape(0);
  auto same_length = [&](const DoubleArray& a, const char* name) {
    if (a.shape(0) != n) {
      Fail(std::string(name) + " has " + std::to_string(a.shape(0)) + " entries, t has " +
           std::to_string(n));
    }
  };
  same_length(theta1, "theta1");
  same_length(theta2, "theta2");
  if (offsets) {
    same_length(x, "x_rl");
    same_length(y, "y_rl");
  }
  cradle::TactileLog log;
  log.has_arm_offset_columns = offsets;
  log.samples.resize(static_cast<std::size_t>(n));
  auto tv = t.unchecked<1>(), t1 = theta1.unchecked<1>(), t2 = theta2.unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    cradle::TactileSample& s = log.samples[static_cast<std::size_t>(i)];
    s.t = tv(i);
    s.theta1 = t1(i);
    s.theta2 = t2(i);
    if (offsets) s.arm_offset = Eigen::Vector2d(x.at(i), y.at(i));
    CheckSample(s, static_cast<std::size_t>(i),
                i > 0 ? &log.samples[static_cast<std::size_t>(i - 1)] : nullptr);
  }
  return log;
}

// ---- state files ----

std::string StdName(int column) { return std::string(cradle::StateColumnName(column)) + "_std"; }

py::dict TrajectoryToDict(const cradle::StateTrajectory& trajectory) {
  const std::size_t n = trajectory.rows.size();
  py::dict out;
  py::array_t<double> t = ColumnArray(n);
  auto tv = t.mutable_unchecked<1>();
  for (std::size_t k = 0; k < n; ++k) tv(static_cast<py::ssize_t>(k)) = trajectory.rows[k].t;
  out["t"] = t;
  auto add = [&](const std::string& name, bool std_column, int column) {
    py::array_t<double> a = ColumnArray(n);
    auto av = a.mutable_unchecked<1>();
    for (std::size_t k = 0; k < n; ++k) {
      const cradle::StateRow& row = trajectory.rows[k];
      av(static_cast<py::ssize_t>(k)) = std_column ? row.std[column] : row.value[column];
    }
    out[py::str(name)] = a;
  };
  for (int c = 0; c < cradle::kNumStateColumns; ++c) add(cradle::StateColumnName(c), false, c);
  if (trajectory.has_std) {
    for (int c = 0; c < cradle::kNumStateColumns; ++c) add(StdName(c), true, c);
  }
  if (trajectory.has_flags) {
    py::array_t<std::uint32_t> flags(static_cast<py::ssize_t>(n));
    auto fv = flags.mutable_unchecked<1>();
    for (std::size_t k = 0; k < n; ++k) fv(static_cast<py::ssize_t>(k)) = trajectory.rows[k].flags;
    out["flags"] = flags;
  }
  return out;
}

py::dict RowToDict(const cradle::StateRow& row) {
  py::dict out;
  out["t"] = row.t;
  for (int c = 0; c < cradle::kNumStateColumns; ++c) {
    out[py::str(cradle::StateColumnName(c))] = row.value[c];
  }
  for (int c = 0; c < cradle::kNumStateColumns; ++c) out[py::str(StdName(c))] = row.std[c];
  out["flags"] = row.flags;
  return out;
}

// A dict of arrays as written by TrajectoryToDict (a truth, or an estimate
// with `_std` columns and optionally `flags`); other keys are ignored.
cradle::StateTrajectory TrajectoryFromDict(const py::dict& columns, const std::string& what) {
  auto get = [&](const std::string& name) -> py::object {
    if (!columns.contains(name)) return py::none();
    return columns[py::str(name)];
  };
  const py::object t_object = get("t");
  if (t_object.is_none()) Fail(what + ": no 't' column");
  const DoubleArray t = ToArray(t_object, what + "['t']");
  const py::ssize_t n = t.shape(0);
  auto column = [&](const std::string& name) {
    const py::object object = get(name);
    if (object.is_none()) Fail(what + ": no '" + name + "' column");
    DoubleArray a = ToArray(object, what + "['" + name + "']");
    if (a.shape(0) != n) {
      Fail(what + "['" + name + "'] has " + std::to_string(a.shape(0)) + " entries, 't' has " +
           std::to_string(n));
    }
    return a;
  };
  cradle::StateTrajectory trajectory;
  trajectory.rows.resize(static_cast<std::size_t>(n));
  auto tv = t.unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) trajectory.rows[static_cast<std::size_t>(i)].t = tv(i);
  int std_columns = 0;
  for (int c = 0; c < cradle::kNumStateColumns; ++c) std_columns += columns.contains(StdName(c));
  if (std_columns != 0 && std_columns != cradle::kNumStateColumns) {
    Fail(what + ": has " + std::to_string(std_columns) + " of the " +
         std::to_string(cradle::kNumStateColumns) + " '_std' columns; give all or none");
  }
  trajectory.has_std = std_columns > 0;
  for (int c = 0; c < cradle::kNumStateColumns; ++c) {
    const DoubleArray values = column(cradle::StateColumnName(c));
    auto v = values.unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) trajectory.rows[static_cast<std::size_t>(i)].value[c] = v(i);
    if (trajectory.has_std) {
      const DoubleArray stds = column(StdName(c));
      auto s = stds.unchecked<1>();
      for (py::ssize_t i = 0; i < n; ++i) trajectory.rows[static_cast<std::size_t>(i)].std[c] = s(i);
    }
  }
  const py::object flags_object = get("flags");
  if (!flags_object.is_none()) {
    auto flags = py::array_t<std::uint32_t, py::array::c_style | py::array::forcecast>::ensure(
        flags_object);
    if (!flags || flags.ndim() != 1 || flags.shape(0) != n) {
      Fail(what + "['flags']: expected " + std::to_string(n) + " unsigned integers");
    }
    trajectory.has_flags = true;
    auto f = flags.unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) trajectory.rows[static_cast<std::size_t>(i)].flags = f(i);
  }
  return trajectory;
}

py::dict MetricsToDict(const std::vector<cradle::ErrorMetrics>& metrics) {
  py::dict out;
  for (const cradle::ErrorMetrics& m : metrics) {
    py::dict entry;
    entry["count"] = m.count;
    entry["non_finite"] = m.non_finite;
    entry["rmse"] = m.rmse;
    entry["mean_nees"] = m.mean_nees;
    entry["coverage_2sigma"] = m.coverage_2sigma;
    entry["consistency_count"] = m.consistency_count;
    out[py::str(m.name)] = entry;
  }
  return out;
}

// ---- estimators ----

// What `load_model` returns: a model file's model and its `estimator:`
// section (the library keeps the two apart; Python users pass one object).
struct ModelFile {
  cradle::Model model;
  cradle::EstimatorOptions estimator;
};

cradle::EstimatorOptions Options(const ModelFile& file, const py::object& window) {
  cradle::EstimatorOptions options = file.estimator;
  if (!window.is_none()) options.window.size = window.cast<int>();
  std::string error;
  if (!options.IsValid(&error)) Fail(error);
  return options;
}

// The force file's columns (all but its t; its flags as force_flags) into
// an estimate's dict.
void AddForceColumns(const std::vector<cradle::ForceRow>& rows, bool has_slip_probability,
                     py::dict* out) {
  const std::vector<std::string> names = cradle::ForceColumnNames(has_slip_probability);
  std::vector<py::array_t<double>> columns;
  for (std::size_t c = 0; c < names.size(); ++c) columns.push_back(ColumnArray(rows.size()));
  py::array_t<std::uint32_t> flags(static_cast<py::ssize_t>(rows.size()));
  auto fv = flags.mutable_unchecked<1>();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::vector<double> values = cradle::ForceRowValues(rows[k], has_slip_probability);
    for (std::size_t c = 1; c < names.size(); ++c) {
      columns[c].mutable_at(static_cast<py::ssize_t>(k)) = values[c];
    }
    fv(static_cast<py::ssize_t>(k)) = rows[k].estimate.forces.flags;
  }
  for (std::size_t c = 1; c < names.size(); ++c) (*out)[py::str(names[c])] = columns[c];
  (*out)["force_flags"] = flags;
}

py::dict Estimate(const ModelFile& file, const py::handle& t, const py::handle& theta1,
                  const py::handle& theta2, const std::string& mode_name,
                  const py::object& window, const py::handle& x_rl, const py::handle& y_rl,
                  bool forces) {
  cradle::EstimationMode mode;
  if (!cradle::ParseEstimationMode(mode_name, &mode)) {
    Fail("mode '" + mode_name + "': expected batch, fixed-lag, online or direct");
  }
  const cradle::Model& model = file.model;
  const cradle::EstimatorOptions options = Options(file, window);
  if (forces && !model.has_object) {
    Fail("forces=True needs the model's 'object:' section (link_masses, optionally "
         "centers_of_mass, gravity, friction), which this model does not have");
  }
  const cradle::TactileLog log = LogFromArrays(t, theta1, theta2, x_rl, y_rl);
  cradle::StateTrajectory estimate;
  cradle::LogEstimationReport report;
  std::string error;
  bool ok;
  // As `cradle estimate --forces`: each row's forces from its state and
  // full covariance, into a slot per row.
  std::vector<cradle::ForceRow> force_rows;
  cradle::RowStateObserver observer;
  if (forces) {
    force_rows.resize(log.samples.size());
    observer = [&](std::size_t k, double row_t, const cradle::StateVector& x,
                   const cradle::StateMatrix& covariance) {
      force_rows[k] = cradle::ComputeForceRow(model, row_t, x, covariance);
    };
  }
  {
    py::gil_scoped_release release;
    ok = cradle::EstimateLog(model, log, mode, options, &estimate, &report, &error,
                             cradle::ProgressCallback(), observer);
  }
  if (!ok) Fail(error);
  // What the tool prints as "cradle: warning: ..." becomes a RuntimeWarning.
  std::vector<std::string> warnings = report.theta_std_warnings;
  warnings.insert(warnings.end(), report.warnings.begin(), report.warnings.end());
  for (const std::string& warning : warnings) {
    if (PyErr_WarnEx(PyExc_RuntimeWarning, warning.c_str(), 1) != 0) throw py::error_already_set();
  }
  py::dict out = TrajectoryToDict(estimate);
  if (forces) AddForceColumns(force_rows, cradle::ForceFileHasSlipProbability(model), &out);
  return out;
}

// The slip episodes of an estimate dict, as `cradle estimate --events`
// writes them: a list of dicts with the file's columns as keys.
py::list SlipEvents(const py::dict& estimate, const py::object& threshold,
                    const py::object& model) {
  const cradle::StateTrajectory trajectory = TrajectoryFromDict(estimate, "estimate");
  cradle::SlipEventOptions options;
  if (!model.is_none()) options = cradle::SlipEventOptionsFor(model.cast<const ModelFile&>().model);
  if (!threshold.is_none()) options.slip_speed_threshold_mps = threshold.cast<double>();
  std::vector<cradle::SlipEpisode> episodes;
  std::string error;
  if (!cradle::DetectSlipEpisodes(cradle::SlipSamplesFromStateRows(trajectory.rows,
                                                                   trajectory.has_std),
                                  options, cradle::SlipCrossCovariance(), &episodes, &error)) {
    Fail(error);
  }
  py::list out;
  for (const cradle::SlipEpisode& e : episodes) {
    py::dict row;
    row["contact"] = e.contact + 1;
    row["start"] = e.start_time_s;
    row["end"] = e.end_time_s;
    row["duration"] = e.duration_s;
    row["peak_slip_rate"] = e.peak_slip_rate_mps;
    row["peak_slip_rate_std"] = e.peak_slip_rate_std_mps;
    row["distance"] = e.distance_m;
    row["distance_std"] = e.distance_std_m;
    row["distance_std_is_bound"] = e.distance_std_is_bound;
    row["peak_probability"] = e.peak_probability;
    row["open_at_end"] = e.open_at_end;
    out.append(row);
  }
  return out;
}

// `cradle estimate --model MODEL --log LOG --out OUT --mode MODE [--window N]`
// without the console: the same reader, EstimateLog and atomic writer, so
// OUT holds the tool's bytes (and nothing when it fails). Returns the tool's
// warnings, each prefixed with the log as the tool prints them.
std::vector<std::string> EstimateFile(const std::string& model_path, const std::string& log_path,
                                      const std::string& out_path, const std::string& mode_name,
                                      const py::object& window) {
  cradle::EstimationMode mode;
  if (!cradle::ParseEstimationMode(mode_name, &mode)) {
    Fail("mode '" + mode_name + "': expected batch, fixed-lag, online or direct");
  }
  const bool windowed =
      mode == cradle::EstimationMode::kOnline || mode == cradle::EstimationMode::kFixedLag;
  if (!window.is_none() && !windowed) {
    Fail("window applies to mode online and fixed-lag, not " + mode_name);
  }
  const bool window_given = !window.is_none();
  const int window_size = window_given ? window.cast<int>() : 0;
  std::vector<std::string> warnings;
  std::string error;
  bool ok = true;
  {
    py::gil_scoped_release release;
    cradle::Model model;
    cradle::EstimatorOptions options;
    cradle::TactileLog log;
    cradle::StateTrajectory estimate;
    cradle::LogEstimationReport report;
    if (!cradle::LoadModel(model_path, &model, &options, &error)) {
      ok = false;
    } else {
      if (window_given) options.window.size = window_size;
      if (!options.IsValid(&error)) {
        error = model_path + ": " + error;
        ok = false;
      }
    }
    if (ok && !cradle::ReadTactileLog(log_path, &log, &error)) ok = false;
    if (ok && windowed && static_cast<std::size_t>(options.window.size) > log.samples.size()) {
      warnings.push_back("the window (" + std::to_string(options.window.size) + " samples, from " +
                         (window_given ? std::string("window") :
                                         "estimator.window_size in " + model_path) +
                         ") is longer than the log (" + std::to_string(log.samples.size()) +
                         " rows): every sample stays in the window");
    }
    if (ok && !cradle::EstimateLog(model, log, mode, options, &estimate, &report, &error)) {
      error = log_path + ": " + error;
      ok = false;
    }
    if (ok && !cradle::WriteStateFile(out_path, estimate, options.batch.threads, &error)) {
      ok = false;
    }
    if (ok) {
      for (const std::string& w : report.theta_std_warnings) warnings.push_back(log_path + ": " + w);
      for (const std::string& w : report.warnings) warnings.push_back(log_path + ": " + w);
    }
  }
  if (!ok) Fail(error);
  return warnings;
}

// The online estimator, one sample at a time: what EstimateLog's online
// mode does per row.
class PyWindowEstimator {
 public:
  PyWindowEstimator(const ModelFile& file, const py::object& window)
      : options_(Options(file, window)), estimator_(file.model, options_) {
    Configure();
  }

  py::dict Update(double t, double theta1, double theta2, double x_rl, double y_rl) {
    cradle::TactileSample sample;
    sample.t = t;
    sample.theta1 = theta1;
    sample.theta2 = theta2;
    sample.arm_offset = Eigen::Vector2d(x_rl, y_rl);
    std::string error;
    if (!estimator_.Update(sample, &error)) Fail(error);
    cradle::SampleEstimate newest;
    if (!estimator_.CalculateEstimate(&newest)) throw std::runtime_error("no estimate after an update");
    return RowToDict(newest.row);
  }

  py::dict EstimateAt(const py::object& index) const {
    cradle::SampleEstimate estimate;
    bool ok;
    if (index.is_none()) {
      ok = estimator_.CalculateEstimate(&estimate);
    } else {
      const long i = index.cast<long>();
      const auto n = static_cast<long>(estimator_.window_samples());
      if (i < 0 || i >= n) {
        throw py::index_error("window sample " + std::to_string(i) + " of " + std::to_string(n));
      }
      ok = estimator_.CalculateEstimate(static_cast<std::size_t>(i), &estimate);
    }
    if (!ok) Fail("no estimate: no sample has been accepted yet");
    return RowToDict(estimate.row);
  }

  std::size_t WindowSamples() const { return estimator_.window_samples(); }
  bool Initialized() const { return estimator_.initialized(); }

  void Reset() {
    estimator_.Reset();
    Configure();
  }

  py::dict Summary() const {
    const cradle::SolveSummary& s = estimator_.summary();
    py::dict out;
    out["iterations"] = s.iterations;
    out["initial_cost"] = s.initial_cost;
    out["final_cost"] = s.final_cost;
    out["termination"] = cradle::SolveTerminationName(s.termination);
    out["solve_time_us"] = s.solve_time_us;
    out["window_samples"] = s.window_samples;
    out["bounds_active"] = s.bounds_active;
    const cradle::MotionPrior& prior = s.motion_prior;
    out["motion_model"] = py::make_tuple(cradle::MotionModelName(prior.model[0]),
                                         cradle::MotionModelName(prior.model[1]));
    out["motion_psd"] = py::make_tuple(prior.psd(0), prior.psd(1));
    out["reading_std"] = py::make_tuple(prior.reading_std(0), prior.reading_std(1));
    out["motion_psd_at_limit"] = py::make_tuple(s.motion_psd_at_limit[0], s.motion_psd_at_limit[1]);
    out["readings"] = py::make_tuple(s.readings[0], s.readings[1]);
    out["report"] = s.BriefReport();
    return out;
  }

 private:
  // As EstimateLog's online mode (the estimator reads the options itself).
  void Configure() {}

  cradle::EstimatorOptions options_;
  cradle::WindowEstimator estimator_;
};

py::dict OptionsToDict(const cradle::EstimatorOptions& o) {
  py::dict out;
  out["window_size"] = o.window.size;
  out["motion_psd"] = o.prior.motion_psd;
  out["initial_motion_psd"] = o.prior.initial_motion_psd;
  out["link_motion_psd"] = o.prior.link_motion_psd;
  out["stuck_seconds"] = o.stuck_seconds;
  out["huber_width"] = o.residuals.huber_width;
  out["position_constraint_std"] = o.residuals.position_constraint_std;
  out["velocity_constraint_std"] = o.residuals.velocity_constraint_std;
  out["slip_increment_std"] = o.residuals.slip_increment_std;
  out["initial_rate_std"] = o.prior.initial_rate_std;
  out["initial_angle_std"] = o.prior.initial_angle_std;
  out["max_iterations"] = o.solver.max_iterations;
  out["max_iterations_per_update"] = o.window.max_iterations_per_update;
  out["function_tolerance"] = o.solver.function_tolerance;
  out["step_tolerance"] = o.solver.step_tolerance;
  out["motion_model"] = cradle::MotionModelChoiceName(o.prior.motion_model);
  out["estimate_theta_std"] = o.prior.estimate_theta_std;
  out["theta_std_warning_factor"] = o.prior.theta_std_warning_factor;
  out["initial_acceleration_std"] = o.prior.initial_acceleration_std;
  return out;
}

}  // namespace

PYBIND11_MODULE(_cradle, m) {
  m.doc() =
      "cradle: how a two-link object held in both arms lies and slips, estimated from the\n"
      "contact angles of the arms' tactile skins. Results equal the cradle tool's.";
  m.attr("__version__") = CRADLE_VERSION_STRING;

  py::dict flags;
  flags["theta1_missing"] = static_cast<std::uint32_t>(cradle::StateFlag::kTheta1Missing);
  flags["theta2_missing"] = static_cast<std::uint32_t>(cradle::StateFlag::kTheta2Missing);
  flags["singular"] = static_cast<std::uint32_t>(cradle::StateFlag::kSingular);
  flags["outlier_theta1"] = static_cast<std::uint32_t>(cradle::StateFlag::kOutlierTheta1);
  flags["outlier_theta2"] = static_cast<std::uint32_t>(cradle::StateFlag::kOutlierTheta2);
  flags["link_end"] = static_cast<std::uint32_t>(cradle::StateFlag::kLinkEnd);
  flags["sensor_stuck"] = static_cast<std::uint32_t>(cradle::StateFlag::kSensorStuck);
  flags["motion_psd_at_limit"] = static_cast<std::uint32_t>(cradle::StateFlag::kMotionPsdAtLimit);
  m.attr("FLAGS") = flags;
  py::dict force_flags;
  force_flags["contact1_opening"] = static_cast<std::uint32_t>(cradle::ContactForceFlag::kContact1Opening);
  force_flags["contact2_opening"] = static_cast<std::uint32_t>(cradle::ContactForceFlag::kContact2Opening);
  force_flags["singular"] = static_cast<std::uint32_t>(cradle::ContactForceFlag::kSingular);
  force_flags["friction1_exceeded"] = static_cast<std::uint32_t>(cradle::ContactForceFlag::kFriction1Exceeded);
  force_flags["friction2_exceeded"] = static_cast<std::uint32_t>(cradle::ContactForceFlag::kFriction2Exceeded);
  force_flags["inertial_not_negligible"] =
      static_cast<std::uint32_t>(cradle::ContactForceFlag::kInertialNotNegligible);
  force_flags["contact_off_link"] = static_cast<std::uint32_t>(cradle::ContactForceFlag::kContactOffLink);
  m.attr("FORCE_FLAGS") = force_flags;
  py::list columns;
  for (int c = 0; c < cradle::kNumStateColumns; ++c) columns.append(cradle::StateColumnName(c));
  m.attr("STATE_COLUMNS") = columns;

  py::class_<ModelFile>(m, "Model", "A model file: arm and link geometry, sensor noise, "
                                        "estimator settings (read-only; see load_model)")
      .def_property_readonly("arm_radius", [](const ModelFile& x) { return x.model.arm_radius; })
      .def_property_readonly("arm_offset", [](const ModelFile& x) {
        return py::make_tuple(x.model.arm_offset(0), x.model.arm_offset(1));
      })
      .def_property_readonly("link_lengths", [](const ModelFile& x) {
        return py::make_tuple(x.model.link_lengths(0), x.model.link_lengths(1));
      })
      .def_property_readonly("theta_std", [](const ModelFile& x) { return x.model.theta_std; })
      .def_property_readonly("taxel_pitch", [](const ModelFile& x) { return x.model.taxel_pitch; })
      .def_property_readonly("min_abs_sin", [](const ModelFile& x) { return x.model.min_abs_sin; })
      .def_property_readonly("arm_radius_std",
                             [](const ModelFile& x) { return x.model.arm_radius_std; })
      .def_property_readonly("arm_offset_std", [](const ModelFile& x) {
        return py::make_tuple(x.model.arm_offset_std(0), x.model.arm_offset_std(1));
      })
      .def_property_readonly("theta_bias_std",
                             [](const ModelFile& x) { return x.model.theta_bias_std; })
      .def_property_readonly("has_object", [](const ModelFile& x) { return x.model.has_object; })
      .def_property_readonly("slip_speed_threshold",
                             [](const ModelFile& x) { return x.model.slip_speed_threshold_mps; })
      .def_property_readonly("estimator",
                             [](const ModelFile& x) { return OptionsToDict(x.estimator); })
      .def("__str__", [](const ModelFile& x) { return cradle::FormatModel(x.model, x.estimator); })
      .def("__repr__", [](const ModelFile& x) {
        return "<cradle.Model r_a=" + Number(x.model.arm_radius) + " m>";
      });

  m.def(
      "load_model",
      [](const std::string& path) {
        ModelFile file;
        std::string error;
        if (!cradle::LoadModel(path, &file.model, &file.estimator, &error)) Fail(error);
        return file;
      },
      py::arg("path"),
      "Loads a model (or scenario) YAML file. A bad file raises ValueError 'FILE:LINE: problem'.");

  m.def(
      "read_log",
      [](const std::string& path) {
        cradle::TactileLog log;
        std::string error;
        if (!cradle::ReadTactileLog(path, &log, &error)) Fail(error);
        return LogToDict(log);
      },
      py::arg("path"),
      "Reads a tactile log (CSV): a dict of numpy arrays t, theta1, theta2 (NaN: no reading) "
      "and, when the file has them, x_rl, y_rl.");

  m.def(
      "read_state",
      [](const std::string& path) {
        cradle::StateTrajectory trajectory;
        std::string error;
        if (!cradle::ReadStateFile(path, &trajectory, &error)) Fail(error);
        return TrajectoryToDict(trajectory);
      },
      py::arg("path"),
      "Reads a state file (a truth or an estimate): a dict of numpy arrays, one per column.");

  m.def(
      "write_state",
      [](const std::string& path, const py::dict& estimate) {
        const cradle::StateTrajectory trajectory = TrajectoryFromDict(estimate, "estimate");
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = cradle::WriteStateFile(path, trajectory, &error);
        }
        if (!ok) Fail(error);
      },
      py::arg("path"), py::arg("estimate"),
      "Writes a state file (a dict of arrays as estimate() or read_state() returns: t, the "
      "state columns, optionally all their _std columns and flags) as the cradle tool writes "
      "it, atomically: a failed write leaves no file.");

  m.def("estimate_file", &EstimateFile, py::arg("model"), py::arg("log"), py::arg("out"),
        py::kw_only(), py::arg("mode") = "batch", py::arg("window") = py::none(),
        "Estimates one log file into a state file, as `cradle estimate --model MODEL --log LOG "
        "--out OUT --mode MODE [--window N]` does: the same bytes, written atomically (a "
        "failure leaves no file and raises ValueError with the tool's message). Returns the "
        "warnings the tool would print (a list of str). Releases the GIL while it runs.");

  m.def("estimate", &Estimate, py::arg("model"), py::arg("t"), py::arg("theta1"),
        py::arg("theta2"), py::kw_only(), py::arg("mode") = "batch",
        py::arg("window") = py::none(), py::arg("x_rl") = py::none(),
        py::arg("y_rl") = py::none(), py::arg("forces") = false,
        "Estimates every row of a log given as arrays (NaN: no reading), as "
        "`cradle estimate --mode MODE [--window N]` does: mode is batch, fixed-lag, online or "
        "direct; window overrides the model's estimator.window_size; x_rl, y_rl (both or "
        "neither) are the arm offset per row (NaN: keep the last). Returns a dict of numpy "
        "arrays: t, the state columns, their _std columns and flags. What the tool prints "
        "as warnings (a reading std far from the model's, batch joins beyond their "
        "tolerance) is issued as RuntimeWarning. forces=True (the model needs an 'object:' "
        "section) adds the columns of `cradle estimate --forces` with the same names (N1, "
        "N1_std, ..., mu2_required_std, p_slip1, p_slip2 when the object gives friction; inf: "
        "a contact that would open, NaN: a singular row) and their flags as force_flags.");

  m.def("slip_events", &SlipEvents, py::arg("estimate"), py::kw_only(),
        py::arg("threshold") = py::none(), py::arg("model") = py::none(),
        "The slip episodes of an estimate dict (with its _std columns), as `cradle estimate "
        "--events` writes them for the offline modes: a list of dicts, one per episode in the "
        "order they closed, with keys contact (1, 2), start, end, duration (s), peak_slip_rate, "
        "peak_slip_rate_std (m/s), distance, distance_std (m), distance_std_is_bound, "
        "peak_probability, open_at_end. threshold (m/s): the slip speed; None: the model's "
        "slip_speed_threshold when model is given, else 0.01.");

  py::class_<PyWindowEstimator>(m, "WindowEstimator",
                                "The online estimator, one sample at a time. One per thread.")
      .def(py::init<const ModelFile&, const py::object&>(), py::arg("model"),
           py::arg("window") = py::none())
      .def("update", &PyWindowEstimator::Update, py::arg("t"), py::arg("theta1"),
           py::arg("theta2"), py::arg("x_rl") = std::nan(""), py::arg("y_rl") = std::nan(""),
           "Adds one sample (NaN: no reading; arm offset NaN: keep the last) and returns the "
           "newest sample's estimate as a dict (the keys of estimate()). A rejected sample "
           "raises ValueError and leaves the estimator as it was.")
      .def("estimate", &PyWindowEstimator::EstimateAt, py::arg("i") = py::none(),
           "The newest sample's estimate, or with i that of window sample i (0: the oldest), "
           "smoothed by the whole window.")
      .def_property_readonly("window_samples", &PyWindowEstimator::WindowSamples)
      .def_property_readonly("initialized", &PyWindowEstimator::Initialized)
      .def("summary", &PyWindowEstimator::Summary, "What the last update's solve did.")
      .def("reset", &PyWindowEstimator::Reset, "Forgets every sample.");

  m.def(
      "simulate",
      [](const std::string& path, const py::object& seed) {
        cradle::Scenario scenario;
        std::string error;
        if (!cradle::LoadScenario(path, &scenario, &error)) Fail(error);
        const unsigned long long s =
            seed.is_none() ? scenario.seed : seed.cast<unsigned long long>();
        cradle::SimulationResult result;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = cradle::Simulate(scenario, s, &result, &error);
        }
        if (!ok) Fail(path + ": " + error);
        return py::make_tuple(TrajectoryToDict(result.truth), LogToDict(result.log));
      },
      py::arg("scenario"), py::arg("seed") = py::none(),
      "Simulates a scenario file as `cradle simulate` does (seed: the scenario's if None). "
      "Returns (truth, log), dicts of numpy arrays.");

  m.def(
      "evaluate_forces",
      [](const std::string& truth_path, const std::string& estimate_path) {
        cradle::ForceFile truth, estimate;
        std::string error;
        if (!cradle::ReadForceFile(truth_path, &truth, &error) ||
            !cradle::ReadForceFile(estimate_path, &estimate, &error)) {
          Fail(error);
        }
        cradle::ForceEvaluationReport report;
        if (!cradle::EvaluateForces(truth, estimate, &report, &error)) {
          Fail(estimate_path + " against " + truth_path + ": " + error);
        }
        py::dict skipped;
        skipped["singular"] = report.skipped_singular;
        skipped["opening"] = report.skipped_opening;
        skipped["non_finite"] = report.skipped_non_finite;
        py::dict out;
        out["rows"] = report.rows;
        out["skipped"] = skipped;
        out["groups"] = MetricsToDict(report.groups);
        out["columns"] = MetricsToDict(report.columns);
        return out;
      },
      py::arg("truth"), py::arg("estimate"),
      "Scores a force file against the true one (file paths), as `cradle evaluate --forces-truth TRUTH --forces ESTIMATE --json` does under 'forces': {'rows': int, 'skipped': {'singular', 'opening', 'non_finite'}, 'groups': {name: metrics}, 'columns': {name: metrics}} (groups N, F, mu_required, forces; columns N1, N2, F1, F2, mu1_required, mu2_required). A bad file raises ValueError 'FILE:LINE: problem'.");

  m.def(
      "evaluate_slip_events",
      [](const std::string& truth_path, const std::string& estimate_path, double log_duration,
         double min_duration) {
        std::vector<cradle::SlipEpisode> truth, estimate;
        std::string error;
        if (!cradle::ReadSlipEpisodeFile(truth_path, &truth, &error) ||
            !cradle::ReadSlipEpisodeFile(estimate_path, &estimate, &error)) {
          Fail(error);
        }
        cradle::SlipEventEvaluationOptions options;
        options.min_duration_s = min_duration;
        cradle::SlipEventEvaluationReport r;
        if (!cradle::EvaluateSlipEvents(truth, estimate, log_duration, options, &r, &error)) {
          Fail(error);
        }
        py::dict out;
        out["min_duration_s"] = r.min_duration_s;
        out["log_duration_s"] = r.log_duration_s;
        out["true_episodes"] = r.true_episodes;
        out["scored_episodes"] = r.scored_episodes;
        out["hits"] = r.hits;
        out["hit_rate"] = r.hit_rate;
        out["estimated_episodes"] = r.estimated_episodes;
        out["false_episodes"] = r.false_episodes;
        out["false_per_minute"] = r.false_per_minute;
        out["onset_delay_median_s"] = r.onset_delay_median_s;
        out["onset_delay_max_s"] = r.onset_delay_max_s;
        out["merged_onsets"] = r.merged_onsets;
        out["distance_rmse_m"] = r.distance_rmse_m;
        out["distance_nees_count"] = r.distance_nees_count;
        out["distance_mean_nees"] = r.distance_mean_nees;
        out["onset_delays_s"] = r.onset_delays_s;
        out["distance_errors_m"] = r.distance_errors_m;
        return out;
      },
      py::arg("truth"), py::arg("estimate"), py::arg("log_duration"), py::kw_only(),
      py::arg("min_duration") = 0.2,
      "Scores a slip-event file against the true one (file paths), as `cradle evaluate --events-truth TRUTH --events ESTIMATE --json` does under 'events': a dict with hits, hit_rate, false_episodes, false_per_minute, onset_delay_median_s, onset_delay_max_s, merged_onsets, distance_rmse_m, ... and the per-hit lists onset_delays_s and distance_errors_m. log_duration (s): what the false-episode rate is over (the tool takes the truth's span); min_duration (s): the true episodes scored.");

  m.def(
      "evaluate",
      [](const py::dict& truth, const py::dict& estimate) {
        const cradle::StateTrajectory t = TrajectoryFromDict(truth, "truth");
        const cradle::StateTrajectory e = TrajectoryFromDict(estimate, "estimate");
        cradle::EvaluationReport report;
        std::string error;
        if (!cradle::Evaluate(t, e, &report, &error)) Fail(error);
        py::dict out;
        out["groups"] = MetricsToDict(report.groups);
        out["columns"] = MetricsToDict(report.columns);
        return out;
      },
      py::arg("truth"), py::arg("estimate"),
      "Errors of an estimate against a truth, as `cradle evaluate --json`: "
      "{'groups': {name: metrics}, 'columns': {name: metrics}}, metrics being count, "
      "non_finite, rmse, mean_nees, coverage_2sigma, consistency_count (NaN where the "
      "estimate has no _std columns).");
}
