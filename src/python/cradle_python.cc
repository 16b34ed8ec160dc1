// The extension `cradle._cradle` of the Python package `cradle`
// (src/python/cradle/__init__.py re-exports it): the library's file readers, estimators,
// simulator and evaluation on numpy arrays. Every estimate goes through the
// same functions as the `cradle` tool (EstimateLog; WindowEstimator::Update
// and CalculateEstimate online), so the numbers are the tool's, bit for bit.
// Errors raise ValueError with the library's message ("FILE:LINE: problem").
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <climits>
#include <fstream>
#include <functional>
#include <type_traits>
#include <string>
#include <utility>
#include <vector>

#include "cradle/chain_window_estimator.h"
#include "cradle/evaluation.h"
#include "cradle/force_file.h"
#include "cradle/ground_truth.h"
#include "cradle/log_estimator.h"
#include "cradle/model.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/slip_events.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "cradle/version.h"
#include "cradle/window_estimator.h"
#include "pybind11/eval.h"
#include "pybind11/numpy.h"
#include "pybind11/pybind11.h"
#include "pybind11/stl.h"
#include "tools/chain_pair.h"
#include "util/atomic_file.h"
#include "util/csv.h"
#include "util/output_checks.h"

namespace py = pybind11;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

[[noreturn]] void Fail(const std::string& message) { throw py::value_error(message); }

// The shortest text that reads back as v (as the files are written).
std::string Number(double v) { return cradle::internal::FormatNumber(v); }

using cradle::internal::NamedPath;

std::string Repr(const py::handle& value) { return py::repr(value).cast<std::string>(); }

// The tool's output checks (output_checks.h), and files only: the module
// has no console for "-" and a FIFO would block it.
void CheckOutputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs) {
  std::string error;
  if (!cradle::internal::CheckOutputs(inputs, outputs, &error) ||
      !cradle::internal::CheckOutputsAreFiles(outputs, &error)) {
    Fail(error);
  }
}

std::vector<NamedPath> NamedPaths(const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::vector<NamedPath> paths;
  for (const auto& [option, path] : pairs) paths.push_back({option, path});
  return paths;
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

// ---- usage ----

bool Windowed(cradle::EstimationMode mode) {
  return mode == cradle::EstimationMode::kOnline || mode == cradle::EstimationMode::kFixedLag;
}

// What `cradle estimate --window N --mode batch|direct` says, for window=.
std::string WindowUsageError(const std::string& mode_name) {
  return "window applies to mode online and fixed-lag; mode " + mode_name +
         (mode_name == "batch" ? " solves the whole log at once" : " solves each row on its own");
}

// What `cradle estimate --forces` (`cradle simulate --forces-truth`) says of
// a model (scenario) without an object; `which` names the file.
std::string NeedsObject(const std::string& what, const std::string& file = "model",
                        const std::string& which = "this model") {
  return what + " needs the " + file + "'s 'object:' section (link_masses, optionally "
         "centers_of_mass, gravity, friction), which " + which + " does not have";
}

// What `cradle estimate --window N` says of N outside its range (CLI11's
// check, before any other).
void CheckWindowRange(const py::object& window) {
  if (window.is_none() || py::isinstance<py::bool_>(window) || !PyIndex_Check(window.ptr())) {
    return;  // None, or a type SetOptions refuses with TypeError
  }
  const py::int_ value(py::reinterpret_borrow<py::object>(window));
  if (value < py::int_(2) || value > py::int_(100000)) {
    Fail("window: Value " + Repr(value) + " not in range 2 to 100000");
  }
}

// `cradle estimate`'s usage checks of --window and --mode, with its words
// (the option names without "--").
cradle::EstimationMode CheckUsage(const std::string& mode_name, const py::object& window) {
  CheckWindowRange(window);
  cradle::EstimationMode mode;
  if (!cradle::ParseEstimationMode(mode_name, &mode)) {
    Fail("mode: " + mode_name + " not in {online,fixed-lag,batch,direct}");
  }
  if (!window.is_none() && !Windowed(mode)) Fail(WindowUsageError(mode_name));
  return mode;
}

// ---- columns ----

// cradle.Columns, the dict of arrays the readers and estimators return: a
// dict whose repr is one line (rows and column names), not every array.
py::object& ColumnsType() {
  static py::object* type = new py::object();  // never destroyed: outlives the interpreter
  return *type;
}

void DefineColumns(py::module_& m) {
  py::dict scope;
  scope["__builtins__"] = py::module_::import("builtins");
  py::exec(R"(
class Columns(dict):
    """A dict of numpy arrays, one per column (a log, a state file, an estimate), which shows itself as its length and column names."""
    __slots__ = ()

    def __repr__(self):
        names = list(self)
        rows = len(next(iter(self.values()))) if names else 0
        shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
        return f"<cradle.Columns: {rows} rows, {len(names)} columns: {shown}>"
)", scope);
  ColumnsType() = scope["Columns"];
  ColumnsType().attr("__module__") = "cradle";
  m.attr("Columns") = ColumnsType();
}

py::dict AsColumns(const py::dict& columns) { return ColumnsType()(columns); }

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
  for (int c = 2; c < log.contacts; ++c) {
    py::array_t<double> theta = ColumnArray(n);
    auto v = theta.mutable_unchecked<1>();
    for (std::size_t k = 0; k < n; ++k) v(static_cast<py::ssize_t>(k)) = log.samples[k].theta(c);
    out[py::str("theta" + std::to_string(c + 1))] = theta;
  }
  if (log.has_arm_offset_columns) {
    out["x_rl"] = x;
    out["y_rl"] = y;
  }
  return out;
}

// Checks what ReadTactileLog checks of a file, with the row (0-based) in
// place of the line.
// The times a file must have to be read back (ReadStateFile, ReadForceFile):
// finite and strictly increasing, row by row.
void CheckTimes(const std::vector<double>& t, const std::string& what) {
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t[k])) {
      Fail(what + " row " + std::to_string(k) + ": t = " + Number(t[k]) + " is not a finite time");
    }
    if (k > 0 && !(t[k] > t[k - 1])) {
      Fail(what + " row " + std::to_string(k) + " (t = " + Number(t[k]) + "): " +
           (t[k] == t[k - 1] ? "repeats the previous row's time"
                             : "is before the previous row's " + Number(t[k - 1])) +
           "; t must be strictly increasing");
    }
  }
}

void CheckSample(const cradle::TactileSample& s, std::size_t k, const cradle::TactileSample* previous) {
  const std::string where = "row " + std::to_string(k) + " (t = " + Number(s.t) + "): ";
  if (!std::isfinite(s.t)) Fail("row " + std::to_string(k) + ": t = " + Number(s.t) + " is not a finite time");
  if (previous != nullptr && !(s.t > previous->t)) {
    Fail(where + (s.t == previous->t ? "repeats the previous row's time"
                                     : "is before the previous row's " + Number(previous->t)) +
         "; t must be strictly increasing");
  }
  for (int c = 0; c < cradle::kMaxLogContacts; ++c) {
    const std::string name = "theta" + std::to_string(c + 1);
    const double value = s.theta(c);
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
                                 const py::handle& y_object,
                                 const std::vector<py::handle>& more_thetas = {}) {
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
  // theta3, theta4 of an object on more arms.
  std::vector<DoubleArray> more;
  for (std::size_t c = 0; c < more_thetas.size(); ++c) {
    const std::string name = "theta" + std::to_string(c + 3);
    more.push_back(ToArray(more_thetas[c], name.c_str()));
    same_length(more.back(), name.c_str());
  }
  cradle::TactileLog log;
  log.has_arm_offset_columns = offsets;
  log.contacts = 2 + static_cast<int>(more.size());
  log.samples.resize(static_cast<std::size_t>(n));
  auto tv = t.unchecked<1>(), t1 = theta1.unchecked<1>(), t2 = theta2.unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    cradle::TactileSample& s = log.samples[static_cast<std::size_t>(i)];
    s.t = tv(i);
    s.theta1 = t1(i);
    s.theta2 = t2(i);
    if (more.size() > 0) s.theta3 = more[0].at(i);
    if (more.size() > 1) s.theta4 = more[1].at(i);
    if (offsets) s.arm_offset = Eigen::Vector2d(x.at(i), y.at(i));
    CheckSample(s, static_cast<std::size_t>(i),
                i > 0 ? &log.samples[static_cast<std::size_t>(i - 1)] : nullptr);
  }
  return log;
}

// ---- state files ----

// An object of N links' estimate: t, its layout's columns, their _std, flags.
py::dict ChainTrajectoryToDict(const cradle::ChainStateTrajectory& trajectory) {
  const std::size_t n = trajectory.t.size();
  const cradle::StateLayout& layout = trajectory.layout;
  py::dict out;
  py::array_t<double> t = ColumnArray(n);
  for (std::size_t k = 0; k < n; ++k) t.mutable_at(static_cast<py::ssize_t>(k)) = trajectory.t[k];
  out["t"] = t;
  for (int pass = 0; pass < (trajectory.has_std ? 2 : 1); ++pass) {
    for (int c = 0; c < layout.columns(); ++c) {
      py::array_t<double> a = ColumnArray(n);
      auto av = a.mutable_unchecked<1>();
      const std::vector<std::vector<double>>& source = pass == 0 ? trajectory.value : trajectory.std;
      for (std::size_t k = 0; k < n; ++k) av(static_cast<py::ssize_t>(k)) = source[k][c];
      out[py::str(layout.column_name(c) + (pass == 0 ? "" : "_std"))] = a;
    }
  }
  if (trajectory.has_flags) {
    py::array_t<std::uint32_t> flags(static_cast<py::ssize_t>(n));
    auto fv = flags.mutable_unchecked<1>();
    for (std::size_t k = 0; k < n; ++k) fv(static_cast<py::ssize_t>(k)) = trajectory.flags[k];
    out["flags"] = flags;
  }
  return out;
}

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

// ---- estimator options ----

using Options = cradle::EstimatorOptions;

// One `estimator:` key of a model file as an attribute of EstimatorOptions.
struct OptionField {
  const char* name;
  std::function<py::object(const Options&)> get;
  // Converts and stores a value, raising TypeError for one of the wrong
  // type; the ranges are IsValid's.
  std::function<void(Options*, const py::handle&)> set;
};

template <typename T>
OptionField Field(const char* name, T& (*member)(Options&)) {
  OptionField field{name, nullptr, nullptr};
  field.get = [member](const Options& o) {
    return py::cast(member(const_cast<Options&>(o)));
  };
  field.set = [member, name](Options* o, const py::handle& value) {
    const bool is_bool = py::isinstance<py::bool_>(value);
    if constexpr (std::is_same_v<T, bool>) {
      if (!is_bool) {
        throw py::type_error(std::string("estimator.") + name + " must be True or False, got " +
                             Repr(value));
      }
    } else if constexpr (std::is_same_v<T, int>) {
      if (is_bool || !PyIndex_Check(value.ptr())) {
        throw py::type_error(std::string("estimator.") + name + " must be an integer, got " +
                             Repr(value));
      }
      const long long v = py::int_(py::reinterpret_borrow<py::object>(value)).cast<long long>();
      if (v < INT_MIN || v > INT_MAX) {
        Fail(std::string("estimator.") + name + " = " + std::to_string(v) + " is out of range");
      }
      member(*o) = static_cast<int>(v);
      return;
    } else {
      if (is_bool || !(py::isinstance<py::float_>(value) || PyIndex_Check(value.ptr()) ||
                       PyFloat_Check(value.ptr()))) {
        throw py::type_error(std::string("estimator.") + name + " must be a number, got " +
                             Repr(value));
      }
    }
    member(*o) = value.cast<T>();
  };
  return field;
}

// In the order FormatModel writes them.
const std::vector<OptionField>& OptionFields() {
  static const std::vector<OptionField> fields = [] {
    std::vector<OptionField> f = {
        Field<int>("window_size", [](Options& o) -> int& { return o.window.size; }),
        Field<double>("motion_psd", [](Options& o) -> double& { return o.prior.motion_psd; }),
        Field<double>("initial_motion_psd",
                      [](Options& o) -> double& { return o.prior.initial_motion_psd; }),
        Field<double>("link_motion_psd",
                      [](Options& o) -> double& { return o.prior.link_motion_psd; }),
        Field<double>("huber_width",
                      [](Options& o) -> double& { return o.residuals.huber_width; }),
        Field<double>("stuck_seconds", [](Options& o) -> double& { return o.stuck_seconds; }),
        Field<double>("position_constraint_std",
                      [](Options& o) -> double& { return o.residuals.position_constraint_std; }),
        Field<double>("velocity_constraint_std",
                      [](Options& o) -> double& { return o.residuals.velocity_constraint_std; }),
        Field<double>("slip_increment_std",
                      [](Options& o) -> double& { return o.residuals.slip_increment_std; }),
        Field<double>("initial_rate_std",
                      [](Options& o) -> double& { return o.prior.initial_rate_std; }),
        Field<double>("initial_angle_std",
                      [](Options& o) -> double& { return o.prior.initial_angle_std; }),
        Field<int>("max_iterations", [](Options& o) -> int& { return o.solver.max_iterations; }),
        Field<int>("max_iterations_per_update",
                   [](Options& o) -> int& { return o.window.max_iterations_per_update; }),
        Field<double>("function_tolerance",
                      [](Options& o) -> double& { return o.solver.function_tolerance; }),
        Field<double>("step_tolerance",
                      [](Options& o) -> double& { return o.solver.step_tolerance; }),
        Field<double>("relinearize_threshold",
                      [](Options& o) -> double& { return o.window.relinearize_threshold; }),
        Field<int>("relinearize_skip",
                   [](Options& o) -> int& { return o.window.relinearize_skip; }),
        Field<int>("max_relinearized_depth",
                   [](Options& o) -> int& { return o.window.max_relinearized_depth; }),
        Field<double>("theta_std_warning_factor",
                      [](Options& o) -> double& { return o.prior.theta_std_warning_factor; }),
        Field<double>("initial_acceleration_std",
                      [](Options& o) -> double& { return o.prior.initial_acceleration_std; }),
        Field<int>("batch_segment_samples",
                   [](Options& o) -> int& { return o.batch.segment_samples; }),
        Field<int>("batch_threads", [](Options& o) -> int& { return o.batch.threads; }),
        Field<bool>("incremental", [](Options& o) -> bool& { return o.window.incremental; }),
        Field<bool>("estimate_theta_std",
                    [](Options& o) -> bool& { return o.prior.estimate_theta_std; }),
    };
    OptionField motion_model{"motion_model", nullptr, nullptr};
    motion_model.get = [](const Options& o) {
      return py::cast(std::string(cradle::MotionModelChoiceName(o.prior.motion_model)));
    };
    motion_model.set = [](Options* o, const py::handle& value) {
      const std::string name = py::isinstance<py::str>(value) ? value.cast<std::string>() : "";
      if (!cradle::ParseMotionModelChoice(name, &o->prior.motion_model)) {
        Fail("estimator.motion_model must be auto, constant-velocity, constant-acceleration or "
             "leave-one-out, got " + Repr(value));
      }
    };
    f.insert(f.end() - 1, motion_model);
    return f;
  }();
  return fields;
}

// `name`'s field; an unknown key raises `Error` (KeyError for options[name],
// TypeError for a keyword argument) naming the known keys.
template <typename Error = py::type_error>
const OptionField& FindOptionField(const std::string& name) {
  for (const OptionField& field : OptionFields()) {
    if (name == field.name) return field;
  }
  std::string known;
  for (const OptionField& field : OptionFields()) {
    known += (known.empty() ? "" : ", ") + std::string(field.name);
  }
  throw Error("unknown key '" + name + "' in 'estimator' (known keys: " + known + ")");
}

// Sets keys of a copy and keeps it only when IsValid accepts it, so that
// options never hold what the estimators refuse.
void SetOptions(Options* options, const py::dict& values) {
  Options changed = *options;
  for (const auto& [key, value] : values) {
    FindOptionField(py::str(key).cast<std::string>()).set(&changed, value);
  }
  std::string error;
  if (!changed.IsValid(&error)) Fail(error);
  *options = changed;
}

py::dict OptionsToDict(const Options& o) {
  py::dict out;
  for (const OptionField& field : OptionFields()) out[field.name] = field.get(o);
  return out;
}

// An EstimatorOptions, or a mapping of `estimator:` keys over the defaults.
Options OptionsFrom(const py::handle& object) {
  if (py::isinstance<Options>(object)) return object.cast<Options>();
  if (!PyMapping_Check(object.ptr()) || py::isinstance<py::str>(object)) {
    throw py::type_error("options: expected a cradle.EstimatorOptions or a dict of estimator: "
                         "keys, got " + std::string(py::str(py::type::of(object).attr("__name__"))));
  }
  Options options;
  SetOptions(&options, py::dict(py::reinterpret_borrow<py::object>(object)));
  return options;
}

// Only the keys that differ from the defaults: short, and enough to rebuild.
std::string OptionsRepr(const Options& o) {
  const py::dict defaults = OptionsToDict(Options());
  std::string text;
  for (const OptionField& field : OptionFields()) {
    const py::object value = field.get(o);
    if (value.equal(defaults[field.name])) continue;
    text += (text.empty() ? "" : ", ") + std::string(field.name) + "=" +
            (py::isinstance<py::float_>(value) ? Number(value.cast<double>()) : Repr(value));
  }
  return "cradle.EstimatorOptions(" + text + ")";
}

// ---- estimators ----

// What `load_model` returns: a model file's model and its `estimator:`
// section (the library keeps the two apart; Python users pass one object).
struct ModelFile {
  cradle::Model model;
  cradle::EstimatorOptions estimator;
};

// The settings of a run: `options` (an EstimatorOptions or a dict; None:
// `base`, the model file's) with `window` for window_size, as --window
// overrides the file's.
Options OptionsFor(const Options& base, const py::object& options, const py::object& window) {
  Options chosen = options.is_none() ? base : OptionsFrom(options);
  if (!window.is_none()) {
    py::dict size;
    size["window_size"] = window;
    SetOptions(&chosen, size);
  }
  std::string error;
  if (!chosen.IsValid(&error)) Fail(error);
  return chosen;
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

// The force file of M arms' columns (all but its t; its flags as
// force_flags) into an estimate's dict.
void AddChainForceColumns(const std::vector<cradle::ChainForceRow>& rows, int contacts,
                          py::dict* out) {
  const std::vector<std::string> names = cradle::ChainForceColumnNames(contacts);
  std::vector<py::array_t<double>> columns;
  for (std::size_t c = 0; c < names.size(); ++c) columns.push_back(ColumnArray(rows.size()));
  py::array_t<std::uint32_t> flags(static_cast<py::ssize_t>(rows.size()));
  auto fv = flags.mutable_unchecked<1>();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::vector<double> values = cradle::ChainForceRowValues(rows[k]);
    for (std::size_t c = 1; c < names.size(); ++c) {
      columns[c].mutable_at(static_cast<py::ssize_t>(k)) = values[c];
    }
    fv(static_cast<py::ssize_t>(k)) = rows[k].flags;
  }
  for (std::size_t c = 1; c < names.size(); ++c) (*out)[py::str(names[c])] = columns[c];
  (*out)["force_flags"] = flags;
}

// An object of N links on M arms: EstimateChainLog, theta3 and theta4 for
// its arms beyond two.
py::dict EstimateChain(const ModelFile& file, const py::handle& t, const py::handle& theta1,
                       const py::handle& theta2, cradle::EstimationMode mode,
                       const Options& options, const py::handle& x_rl, const py::handle& y_rl,
                       bool forces, const py::object& theta3, const py::object& theta4) {
  const cradle::Model& model = file.model;
  const int contacts = model.chain.contact_count();
  std::string why;
  // The person's layout: the paper's force file from its contacted part's
  // state; any other: the force file of M arms at each row's angles.
  const bool pair_forces = cradle::ChainForcesApply(model, &why);
  if (forces && !model.has_object) Fail("forces=True: " + why);
  if (forces && pair_forces && mode == cradle::EstimationMode::kDirect) {
    Fail("forces=True for an object of " + std::to_string(model.chain.links()) +
         " links takes the window modes (online, fixed-lag, batch: the covariance of its "
         "contacted part)");
  }
  std::vector<py::handle> more;
  const py::object more_given[] = {theta3, theta4};
  for (int c = 2; c < cradle::kMaxLogContacts; ++c) {
    const bool given = !more_given[c - 2].is_none();
    const std::string name = "theta" + std::to_string(c + 1);
    if (given != (c < contacts)) {
      Fail(given ? name + " is given, but the model's object rests on " + std::to_string(contacts) +
                       " arms"
                 : "the model's object rests on " + std::to_string(contacts) + " arms: give " +
                       name);
    }
    if (given) more.push_back(more_given[c - 2]);
  }
  const cradle::TactileLog log = LogFromArrays(t, theta1, theta2, x_rl, y_rl, more);
  cradle::ChainStateTrajectory estimate;
  cradle::LogEstimationReport report;
  std::string error;
  bool ok;
  // As `cradle estimate --forces`: the contacted part's state and
  // covariance, each row's forces into a slot of its own.
  std::vector<cradle::ForceRow> force_rows;
  std::vector<cradle::ChainForceRow> arm_force_rows;
  cradle::RowStateObserver observer;
  if (forces && pair_forces) {
    force_rows.resize(log.samples.size());
    observer = [&](std::size_t k, double row_t, const cradle::StateVector& x,
                   const cradle::StateMatrix& covariance) {
      force_rows[k] = cradle::ComputeChainForceRow(model, row_t, x, covariance);
    };
  }
  {
    py::gil_scoped_release release;
    ok = cradle::EstimateChainLog(model, log, mode, options, &estimate, &report, &error,
                                  cradle::ProgressCallback(), observer);
    if (ok && forces && !pair_forces) {
      arm_force_rows = cradle::ComputeChainForceRowsOfEstimate(model, estimate);
    }
  }
  if (!ok) Fail(error);
  std::vector<std::string> warnings = report.theta_std_warnings;
  warnings.insert(warnings.end(), report.warnings.begin(), report.warnings.end());
  for (const std::string& warning : warnings) {
    if (PyErr_WarnEx(PyExc_RuntimeWarning, warning.c_str(), 1) != 0) throw py::error_already_set();
  }
  py::dict out = AsColumns(ChainTrajectoryToDict(estimate));
  if (forces && pair_forces) {
    AddForceColumns(force_rows, cradle::ForceFileHasSlipProbability(model), &out);
  }
  if (forces && !pair_forces) AddChainForceColumns(arm_force_rows, contacts, &out);
  return out;
}

py::list EpisodesToList(const std::vector<cradle::SlipEpisode>& episodes);

// simulate(..., forces=True)'s true forces: t and the force columns.
py::object TrueForcesColumns(const std::vector<cradle::ForceRow>& rows,
                             bool has_slip_probability) {
  py::dict columns;
  py::array_t<double> t = ColumnArray(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    t.mutable_at(static_cast<py::ssize_t>(k)) = rows[k].t_s;
  }
  columns["t"] = t;
  AddForceColumns(rows, has_slip_probability, &columns);
  return AsColumns(columns);
}

// simulate() for an object of N links on M arms: its truth in its layout's
// columns and its log; with forces the true forces as `cradle simulate
// --forces-truth` writes them (the force file of M arms for layouts other
// than the person's) and, on two arms, the true episodes (None on more).
py::tuple SimulateChain(const std::string& path, const cradle::Scenario& scenario,
                        unsigned long long seed, bool forces) {
  const cradle::Model& model = scenario.model;
  cradle::GroundTruthPaths extra;
  const bool two_arms = model.chain.contact_count() == 2;
  if (forces) extra.forces = "requested";
  if (forces && two_arms) extra.events = "requested";
  std::string error;
  if (!cradle::CanWriteChainGroundTruth(model, extra, &error)) {
    Fail(path + ": forces=True: " + error.substr(0, error.find(" (nothing was written)")));
  }
  const bool pair_forces = cradle::ChainForcesApply(model, &error);
  cradle::ChainSimulationResult result;
  bool ok;
  std::vector<cradle::ForceRow> force_rows;
  std::vector<cradle::ChainForceRow> arm_force_rows;
  std::vector<cradle::SlipEpisode> episodes;
  {
    py::gil_scoped_release release;
    ok = cradle::SimulateChain(scenario, seed, &result, &error);
    if (ok && forces && pair_forces) force_rows = cradle::TrueChainForceRows(model, result);
    if (ok && forces && !pair_forces) {
      arm_force_rows = cradle::TrueChainForceRowsOfMArms(model, result);
    }
    if (ok && forces && two_arms) episodes = cradle::TrueChainSlipEpisodes(model, result);
  }
  if (!ok) Fail(path + ": " + error);
  cradle::ChainStateTrajectory truth;
  truth.layout = result.layout;
  truth.t = result.t;
  truth.value = result.truth;
  cradle::TactileLog log;
  log.contacts = result.layout.contacts();
  for (std::size_t row = 0; row < result.t.size(); ++row) {
    cradle::TactileSample sample;
    sample.t = result.t[row];
    double* theta[] = {&sample.theta1, &sample.theta2, &sample.theta3, &sample.theta4};
    for (int k = 0; k < log.contacts; ++k) *theta[k] = result.theta[row][k];
    log.samples.push_back(sample);
  }
  py::object truth_columns = AsColumns(ChainTrajectoryToDict(truth));
  py::object log_columns = AsColumns(LogToDict(log));
  if (!forces) return py::make_tuple(truth_columns, log_columns);
  py::object force_columns;
  if (pair_forces) {
    force_columns = TrueForcesColumns(force_rows, cradle::ForceFileHasSlipProbability(model));
  } else {
    py::dict columns;
    py::array_t<double> t = ColumnArray(arm_force_rows.size());
    for (std::size_t k = 0; k < arm_force_rows.size(); ++k) {
      t.mutable_at(static_cast<py::ssize_t>(k)) = arm_force_rows[k].t_s;
    }
    columns["t"] = t;
    AddChainForceColumns(arm_force_rows, model.chain.contact_count(), &columns);
    force_columns = AsColumns(columns);
  }
  return py::make_tuple(truth_columns, log_columns, force_columns,
                        two_arms ? py::object(EpisodesToList(episodes)) : py::object(py::none()));
}

py::dict Estimate(const ModelFile& file, const py::handle& t, const py::handle& theta1,
                  const py::handle& theta2, const std::string& mode_name,
                  const py::object& window, const py::handle& x_rl, const py::handle& y_rl,
                  bool forces, const py::object& options_object, const py::object& theta3,
                  const py::object& theta4) {
  const cradle::EstimationMode mode = CheckUsage(mode_name, window);
  const cradle::Model& model = file.model;
  const Options options = OptionsFor(file.estimator, options_object, window);
  if (model.is_chain()) {
    return EstimateChain(file, t, theta1, theta2, mode, options, x_rl, y_rl, forces, theta3,
                         theta4);
  }
  if (!theta3.is_none() || !theta4.is_none()) {
    Fail(std::string(theta3.is_none() ? "theta4" : "theta3") +
         " is for an object on more than two arms (a model with 'contacts:')");
  }
  std::string refusal;
  if (!model.IsEstimable(&refusal)) Fail(refusal);
  if (forces && !model.has_object) Fail(NeedsObject("forces=True"));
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
  py::dict out = AsColumns(TrajectoryToDict(estimate));
  if (forces) AddForceColumns(force_rows, cradle::ForceFileHasSlipProbability(model), &out);
  return out;
}

py::list EpisodesToList(const std::vector<cradle::SlipEpisode>& episodes);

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
  return EpisodesToList(episodes);
}

py::list EpisodesToList(const std::vector<cradle::SlipEpisode>& episodes) {
  py::list out;
  for (const cradle::SlipEpisode& e : episodes) {
    py::dict row;
    row["contact"] = e.contact + 1;
    row["start"] = e.start_time_s;
    row["end"] = e.end_time_s;
    row["duration"] = cradle::SlipEpisodeFileDuration(e.duration_s);  // as the file reads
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

// ---- force and slip-event files ----

// isinstance(object, collections.abc.Mapping): a dict, not a list (which
// PyMapping_Check accepts too).
bool IsMapping(const py::handle& object) {
  static py::object* mapping =  // never destroyed: outlives the interpreter
      new py::object(py::module_::import("collections.abc").attr("Mapping"));
  return py::isinstance(object, *mapping);
}

// A str, bytes or os.PathLike as a path; false for anything else (data).
bool AsPath(const py::handle& object, std::string* path) {
  if (!py::isinstance<py::str>(object) && !py::isinstance<py::bytes>(object) &&
      !py::hasattr(object, "__fspath__")) {
    return false;
  }
  const py::object fspath = py::module_::import("os").attr("fsdecode")(object);
  *path = fspath.cast<std::string>();
  return true;
}

// The columns `names` (t first) and force_flags of a dict, checked as
// ReadForceFile checks a file so that what is written reads back: equal
// lengths, t finite and strictly increasing, only the mu columns infinite
// (a contact that would open, or no distribution that holds), the flags
// unsigned 32-bit. Each row's values in `names`' order, and its flags.
struct CheckedForceColumns {
  std::vector<std::vector<double>> values;
  std::vector<std::uint32_t> flags;
};

CheckedForceColumns CheckForceColumns(const py::dict& columns,
                                      const std::vector<std::string>& names,
                                      const std::string& what) {
  std::vector<DoubleArray> arrays;
  for (const std::string& name : names) {
    if (!columns.contains(name)) {
      Fail(what + ": no '" + name + "' column" +
           (name == "N1" ? " (an estimate without forces=True?)" : ""));
    }
    arrays.push_back(ToArray(columns[py::str(name)], what + "['" + name + "']"));
  }
  const py::ssize_t n = arrays[0].shape(0);
  for (std::size_t c = 1; c < arrays.size(); ++c) {
    if (arrays[c].shape(0) != n) {
      Fail(what + "['" + names[c] + "'] has " + std::to_string(arrays[c].shape(0)) +
           " entries, 't' has " + std::to_string(n));
    }
  }
  if (!columns.contains("force_flags")) Fail(what + ": no 'force_flags' column");
  const auto flags = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(
      columns["force_flags"]);
  if (!flags || flags.ndim() != 1 || flags.shape(0) != n) {
    Fail(what + "['force_flags']: expected " + std::to_string(n) + " unsigned 32-bit integers");
  }
  CheckedForceColumns out;
  out.values.assign(static_cast<std::size_t>(n), std::vector<double>(names.size()));
  out.flags.resize(static_cast<std::size_t>(n));
  for (py::ssize_t k = 0; k < n; ++k) {
    std::vector<double>& values = out.values[static_cast<std::size_t>(k)];
    const std::string where = "row " + std::to_string(k) + ": ";
    for (std::size_t c = 0; c < names.size(); ++c) {
      const double v = arrays[c].at(k);
      if (std::isinf(v) && names[c].compare(0, 2, "mu") != 0) {
        Fail(what + " " + where + names[c] + " = " + Number(v) + " is not finite");
      }
      values[c] = v;
    }
    const double t = values[0];
    if (!std::isfinite(t)) Fail(what + " " + where + "t = " + Number(t) + " is not a finite time");
    if (k > 0 && !(t > out.values[static_cast<std::size_t>(k - 1)][0])) {
      Fail(what + " " + where + "t = " + Number(t) + " is not after the previous row's; t must "
           "be strictly increasing");
    }
    const std::int64_t f = flags.at(k);
    if (f < 0 || f > 4294967295LL) {
      Fail(what + " " + where + "force_flags = " + std::to_string(f) +
           " is not an unsigned 32-bit integer");
    }
    out.flags[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(f);
  }
  return out;
}

// The force file's rows of a dict as AddForceColumns writes it (t, the
// force columns, force_flags; p_slip1, p_slip2 both or neither; other keys,
// such as an estimate's state columns, ignored), checked by
// CheckForceColumns.
std::vector<cradle::ForceFileRow> ForceRowsFromColumns(const py::handle& object,
                                                       const std::string& what) {
  if (!IsMapping(object)) {
    throw py::type_error(what + ": expected a dict of force columns (estimate(..., "
                         "forces=True) or simulate(..., forces=True)) or a file path");
  }
  const py::dict columns(py::reinterpret_borrow<py::object>(object));
  if (columns.contains("mu_least")) {
    Fail(what + ": force columns of M arms (mu_least); evaluate_forces scores the paper's "
         "force file, `cradle evaluate --forces-truth --forces` scores these (write_forces "
         "writes them)");
  }
  const bool p1 = columns.contains("p_slip1"), p2 = columns.contains("p_slip2");
  if (p1 != p2) Fail(what + ": has only one of 'p_slip1' and 'p_slip2'; give both or none");
  const std::vector<std::string> names = cradle::ForceColumnNames(p1);
  const CheckedForceColumns checked = CheckForceColumns(columns, names, what);
  std::vector<cradle::ForceFileRow> rows(checked.values.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    rows[k].count = static_cast<int>(names.size());
    std::copy(checked.values[k].begin(), checked.values[k].end(), rows[k].values.begin());
    rows[k].flags = checked.flags[k];
  }
  return rows;
}

// A force file, or force columns (ForceRowsFromColumns), read as ReadForceFile.
cradle::ForceFile ForceFileFrom(const py::handle& object, const std::string& what,
                                std::string* name) {
  cradle::ForceFile file;
  std::string error;
  if (AsPath(object, name)) {
    // The header: the first line that is not a '#' comment.
    std::ifstream in(*name);
    std::string header;
    while (std::getline(in, header) && !header.empty() && header[0] == '#') {
    }
    if (header.find(",mu_least,") != std::string::npos) {
      Fail(*name + ": the force file of M arms (mu_least); evaluate_forces scores the paper's "
           "force file, `cradle evaluate --forces-truth --forces` scores this one");
    }
    if (!cradle::ReadForceFile(*name, &file, &error)) Fail(error);
    return file;
  }
  *name = what;
  const std::vector<cradle::ForceFileRow> rows = ForceRowsFromColumns(object, what);
  file.has_slip_probability = !rows.empty() && rows.front().count == 15;
  for (const cradle::ForceFileRow& row : rows) {
    file.rows.push_back(cradle::ForceRowFromFileRow(row));
  }
  return file;
}

// Slip episodes from a list of dicts as EpisodesToList writes them, checked
// as ReadSlipEpisodeFile checks a file.
std::vector<cradle::SlipEpisode> EpisodesFromList(const py::handle& object,
                                                  const std::string& what) {
  if (!py::isinstance<py::sequence>(object) || py::isinstance<py::str>(object)) {
    throw py::type_error(what + ": expected a list of episode dicts (slip_events()) or a "
                         "file path");
  }
  std::vector<cradle::SlipEpisode> episodes;
  const py::sequence list = py::reinterpret_borrow<py::sequence>(object);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = what + "[" + std::to_string(i) + "]";
    const py::object item = list[i];
    if (!IsMapping(item)) throw py::type_error(where + ": expected a dict");
    const auto get = [&](const char* key) -> double {
      if (!item.contains(key)) Fail(where + ": no '" + key + "'");
      try {
        return item[key].cast<double>();
      } catch (const py::cast_error&) {
        throw py::type_error(where + "['" + key + "'] must be a number, got " + Repr(item[key]));
      }
    };
    const auto zero_or_one = [&](const char* key) {
      const double v = get(key);
      if (v != 0.0 && v != 1.0) Fail(where + "['" + key + "'] = " + Number(v) + " is not 0 or 1");
      return v == 1.0;
    };
    cradle::SlipEpisode e;
    const double contact = get("contact");
    if (contact != 1.0 && contact != 2.0) {
      Fail(where + "['contact'] = " + Number(contact) + " is not 1 or 2");
    }
    e.contact = static_cast<int>(contact) - 1;
    e.start_time_s = get("start");
    e.end_time_s = get("end");
    if (!std::isfinite(e.start_time_s) || !std::isfinite(e.end_time_s)) {
      Fail(where + ": an episode needs a finite start and end");
    }
    if (e.end_time_s < e.start_time_s) Fail(where + ": the episode ends before it starts");
    e.duration_s = get("duration");
    e.peak_slip_rate_mps = get("peak_slip_rate");
    e.peak_slip_rate_std_mps = get("peak_slip_rate_std");
    e.distance_m = get("distance");
    e.distance_std_m = get("distance_std");
    e.distance_std_is_bound = zero_or_one("distance_std_is_bound");
    e.peak_probability = get("peak_probability");
    e.open_at_end = zero_or_one("open_at_end");
    episodes.push_back(e);
  }
  return episodes;
}

// A slip-event file, or episodes (EpisodesFromList), read as
// ReadSlipEpisodeFile.
std::vector<cradle::SlipEpisode> EpisodesFrom(const py::handle& object, const std::string& what,
                                              std::string* name) {
  if (!AsPath(object, name)) {
    *name = what;
    return EpisodesFromList(object, what);
  }
  std::vector<cradle::SlipEpisode> episodes;
  std::string error;
  if (!cradle::ReadSlipEpisodeFile(*name, &episodes, &error)) Fail(error);
  return episodes;
}

// Writes `contents` to `path` as the tool writes its outputs: the output
// checks first, then atomically.
void WriteOutput(const std::string& path, const std::string& contents) {
  CheckOutputs({}, {{"path", path}});
  std::string error;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = cradle::internal::WriteFileAtomically(path, contents, &error);
  }
  if (!ok) Fail(error);
}

// The force file of M arms' rows of a dict as AddChainForceColumns writes
// it (t, N1..NM, ..., mu_least, mu_least_std, force_flags; M from the N
// columns), checked by CheckForceColumns.
int ChainForceContacts(const py::dict& columns) {
  int contacts = 0;
  while (contacts < cradle::kMaxLogContacts &&
         columns.contains("N" + std::to_string(contacts + 1))) {
    ++contacts;
  }
  return contacts;
}

std::vector<cradle::ChainForceRow> ChainForceRowsFromColumns(const py::dict& columns,
                                                             const std::string& what) {
  const int contacts = ChainForceContacts(columns);
  if (contacts < 2) Fail(what + ": a force file of M arms needs N1 and N2 columns");
  // A column of a contact beyond N{contacts}: a contact's N is missing, not
  // a file of fewer arms.
  for (int k = contacts + 1; k <= cradle::kMaxLogContacts; ++k) {
    for (const std::string& name :
         {"F" + std::to_string(k), "mu" + std::to_string(k) + "_required"}) {
      if (columns.contains(name)) {
        Fail(what + ": has '" + name + "' but no 'N" + std::to_string(contacts + 1) + "' column");
      }
    }
  }
  const CheckedForceColumns checked =
      CheckForceColumns(columns, cradle::ChainForceColumnNames(contacts), what);
  std::vector<cradle::ChainForceRow> rows(checked.values.size());
  const auto m = static_cast<std::ptrdiff_t>(contacts);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::vector<double>& values = checked.values[k];
    cradle::ChainForceRow& row = rows[k];
    row.t_s = values[0];
    row.normal_n.assign(values.begin() + 1, values.begin() + 1 + m);
    row.friction_n.assign(values.begin() + 1 + m, values.begin() + 1 + 2 * m);
    row.required_friction.assign(values.begin() + 1 + 2 * m, values.begin() + 1 + 3 * m);
    row.least_friction = values[values.size() - 2];
    row.least_friction_std = values.back();
    row.flags = checked.flags[k];
    row.solved = (row.flags & cradle::ChainForceFlag::kSingular) == 0;
  }
  return rows;
}

void WriteForces(const std::string& path, const py::dict& columns) {
  if (columns.contains("mu_least")) {
    // The force file of M arms (an object of N links whose contacted part
    // is not the paper's object).
    const std::vector<cradle::ChainForceRow> rows = ChainForceRowsFromColumns(columns, "columns");
    std::string text = cradle::FormatChainForceHeader(ChainForceContacts(columns));
    for (const cradle::ChainForceRow& row : rows) cradle::AppendChainForceRow(row, &text);
    WriteOutput(path, text);
    return;
  }
  const std::vector<cradle::ForceFileRow> rows = ForceRowsFromColumns(columns, "columns");
  std::string text = cradle::FormatForceHeader(columns.contains("p_slip1"));
  for (const cradle::ForceFileRow& row : rows) cradle::AppendForceRow(row, &text);
  WriteOutput(path, text);
}

void WriteSlipEvents(const std::string& path, const py::object& episodes) {
  WriteOutput(path, cradle::FormatSlipEpisodeFile(EpisodesFromList(episodes, "episodes")));
}

// `cradle estimate --model MODEL --log LOG --out OUT --mode MODE [--window N]`
// without the console: the same reader, EstimateLog and atomic writer, so
// OUT holds the tool's bytes (and nothing when it fails). Returns the tool's
// warnings, each prefixed with the log as the tool prints them.
std::vector<std::string> EstimateFile(const std::string& model_path, const std::string& log_path,
                                      const std::string& out_path, const std::string& mode_name,
                                      const py::object& window, const py::object& options_object) {
  const cradle::EstimationMode mode = CheckUsage(mode_name, window);
  const bool windowed = Windowed(mode);
  const bool window_given = !window.is_none();
  // Converted and checked here, with the GIL; None: the model file's.
  const bool options_given = !options_object.is_none();
  const Options given = OptionsFor(Options(), options_object, window);
  CheckOutputs({{"model", model_path}, {"log", log_path}}, {{"out", out_path}});
  std::vector<std::string> warnings;
  std::string error;
  bool ok = true;
  {
    py::gil_scoped_release release;
    cradle::Model model;
    cradle::EstimatorOptions options;
    cradle::TactileLog log;
    cradle::StateTrajectory estimate;
    cradle::ChainStateTrajectory chain_estimate;
    cradle::LogEstimationReport report;
    if (!cradle::LoadModel(model_path, &model, &options, &error) ||
        (!model.is_chain() && !model.IsEstimable(&error))) {
      ok = false;
    } else {
      if (options_given) options = given;
      if (window_given) options.window.size = given.window.size;
      if (!options.IsValid(&error)) {
        error = model_path + ": " + error;
        ok = false;
      }
    }
    // An object of N links on M arms: its log's M theta columns.
    const int contacts = model.is_chain() ? model.chain.contact_count() : 2;
    if (ok && !cradle::ReadTactileLog(log_path, contacts, &log, &error)) ok = false;
    if (ok && windowed && static_cast<std::size_t>(options.window.size) > log.samples.size()) {
      warnings.push_back("the window (" + std::to_string(options.window.size) + " samples, from " +
                         (window_given ? std::string("window") :
                                         "estimator.window_size in " + model_path) +
                         ") is longer than the log (" + std::to_string(log.samples.size()) +
                         " rows): every sample stays in the window");
    }
    if (ok && model.is_chain()) {
      // As `cradle estimate`: a refusal of the model names its line.
      if (!cradle::EstimateChainLog(model, log, mode, options, &chain_estimate, &report,
                                    &error)) {
        if (error.compare(0, model.chain.where.size(), model.chain.where) != 0) {
          error = log_path + ": " + error;
        }
        ok = false;
      }
      if (ok && !cradle::WriteChainStateFile(out_path, chain_estimate, &error)) ok = false;
    } else {
      if (ok && !cradle::EstimateLog(model, log, mode, options, &estimate, &report, &error)) {
        error = log_path + ": " + error;
        ok = false;
      }
      if (ok && !cradle::WriteStateFile(out_path, estimate, options.batch.threads, &error)) {
        ok = false;
      }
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
  PyWindowEstimator(const ModelFile& file, const py::object& window, const py::object& options,
                    bool forces, bool events)
      : model_(file.model),
        options_((CheckWindowRange(window), OptionsFor(file.estimator, options, window))),
        estimator_(model_, options_),
        forces_(forces),
        events_(events),
        has_slip_probability_(cradle::ForceFileHasSlipProbability(model_)),
        detector_(cradle::SlipEventOptionsFor(model_)) {
    std::string error;
    if (model_.is_chain()) {
      // An object of N links on two arms (the person's layout): its rows,
      // forces and episodes as `cradle estimate --mode online` writes them.
      if (!cradle::ChainWindowEstimator::Create(model_, options_, &chain_, &error)) Fail(error);
      // The person's layout: the paper's force columns from the contacted
      // part; any other: those of M arms from the row's angles.
      pair_forces_ = cradle::ChainForcesApply(model_, &error);
      if (events && model_.chain.contact_count() != 2) {
        Fail("events=True is for objects on two arms; this one rests on " +
             std::to_string(model_.chain.contact_count()));
      }
      pair_joint_ = cradle::internal::PairJoint(model_);
    } else if (!model_.IsEstimable(&error)) {
      Fail(error);
    }
    if (forces && !model_.has_object) Fail(NeedsObject("forces=True"));
    Configure();
  }

  py::dict Update(double t, double theta1, double theta2, double x_rl, double y_rl,
                  double theta3, double theta4) {
    cradle::TactileSample sample;
    sample.t = t;
    sample.theta1 = theta1;
    sample.theta2 = theta2;
    sample.theta3 = theta3;
    sample.theta4 = theta4;
    sample.arm_offset = Eigen::Vector2d(x_rl, y_rl);
    const int arms = model_.is_chain() ? model_.chain.contact_count() : 2;
    for (int k = arms; k < cradle::kMaxLogContacts; ++k) {
      if (sample.has_theta(k)) {
        Fail("theta" + std::to_string(k + 1) + " = " + Number(sample.theta(k)) +
             ": the object rests on " + std::to_string(arms) + " arms");
      }
    }
    std::string error;
    if (chain_) return UpdateChain(sample);
    if (!estimator_.Update(sample, &error)) Fail(error);
    cradle::SampleEstimate newest;
    if (!estimator_.CalculateEstimate(&newest)) throw std::runtime_error("no estimate after an update");
    py::dict row = RowToDict(newest.row);
    // As `cradle estimate --mode online --forces --events`: the row's forces
    // from its state and covariance, the causal detector fed the row.
    if (forces_) {
      AddForces(cradle::ComputeForceRow(model_, newest.t, newest.state, newest.covariance), &row);
    }
    if (events_) Detect(newest.row);
    return row;
  }

  // The force file's columns of `force` into `row`, as the tool writes them.
  void AddForces(const cradle::ForceRow& force, py::dict* row) const {
    const std::vector<std::string> names = cradle::ForceColumnNames(has_slip_probability_);
    const std::vector<double> values = cradle::ForceRowValues(force, has_slip_probability_);
    for (std::size_t c = 1; c < names.size(); ++c) (*row)[py::str(names[c])] = values[c];
    (*row)["force_flags"] = force.estimate.forces.flags;
  }

  // The causal detector fed `row`; the episodes it closes kept.
  void Detect(const cradle::StateRow& row) {
    cradle::SlipDetectorUpdate update;
    std::string error;
    if (!detector_.Add(cradle::SlipSamplesFromStateRows({row}, true).front(), &update, &error)) {
      Fail(error);
    }
    episodes_.insert(episodes_.end(), update.closed.begin(), update.closed.end());
  }

  // An object of N links: the layout's row, once per update (each row's
  // hanging links are solved from the previous row's), its contacted
  // part's forces, the causal detector fed the contacts' twelve columns.
  py::dict UpdateChain(const cradle::TactileSample& sample) {
    std::string error;
    if (!chain_->Update(sample, &error)) Fail(error);
    // The sample is in: a row it has none of is no row (not the one before).
    has_chain_row_ = chain_->CalculateEstimate(&chain_row_, &error);
    if (!has_chain_row_) Fail(error);
    py::dict row = ChainRowToDict(chain_row_);
    if (forces_ && !pair_forces_) {
      const cradle::ChainForceRow force = cradle::ComputeChainForceRowOfEstimate(
          model_, chain_->layout(), chain_row_.t, chain_row_.value, chain_row_.theta_covariance);
      const std::vector<std::string> names =
          cradle::ChainForceColumnNames(model_.chain.contact_count());
      const std::vector<double> values = cradle::ChainForceRowValues(force);
      for (std::size_t c = 1; c < names.size(); ++c) row[py::str(names[c])] = values[c];
      row["force_flags"] = force.flags;
    } else if (forces_) {
      cradle::SampleEstimate part;
      if (!chain_->contacted_part().CalculateEstimate(&part)) {
        throw std::runtime_error("no estimate after an update");
      }
      AddForces(cradle::ComputeChainForceRow(model_, part.t, part.state, part.covariance), &row);
    }
    if (events_) {
      Detect(cradle::internal::PairRow(chain_->layout(), pair_joint_, chain_row_.t,
                                       chain_row_.value, &chain_row_.std, chain_row_.flags));
    }
    return row;
  }

  py::dict ChainRowToDict(const cradle::ChainStateRow& row) const {
    const cradle::StateLayout& layout = chain_->layout();
    py::dict out;
    out["t"] = row.t;
    for (int c = 0; c < layout.columns(); ++c) out[py::str(layout.column_name(c))] = row.value[c];
    for (int c = 0; c < layout.columns(); ++c) {
      out[py::str(layout.column_name(c) + "_std")] = row.std[c];
    }
    out["flags"] = row.flags;
    return out;
  }

  // The window samples' smoothed estimates are the contacted part's alone
  // (its joints and hanging links are solved row by row, for the newest).
  void NewestOnlyForChains(const char* what) const {
    if (chain_) {
      Fail(std::string(what) + ": an object of " + std::to_string(model_.chain.links()) +
           " links has the newest sample's estimate only (estimate() without i)");
    }
  }

  py::list Episodes() const {
    if (!events_) Fail("episodes: this estimator was made without events=True");
    return EpisodesToList(episodes_);
  }

  // At the end of a log: the episodes still open are closed (open_at_end).
  py::list Finish() {
    if (!events_) Fail("finish: this estimator was made without events=True");
    std::vector<cradle::SlipEpisode> open;
    detector_.Finish(&open);
    episodes_.insert(episodes_.end(), open.begin(), open.end());
    return EpisodesToList(episodes_);
  }

  py::dict EstimateAt(const py::object& index) const {
    if (chain_) {
      if (!index.is_none()) NewestOnlyForChains("estimate(i)");
      if (!has_chain_row_) Fail("no estimate: no sample has been accepted yet");
      return ChainRowToDict(chain_row_);
    }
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

  // CalculateEstimateAt: the window sample nearest to t within tolerance_s.
  py::dict EstimateAtTime(double t, double tolerance_s) const {
    NewestOnlyForChains("estimate_at");
    if (!std::isfinite(t)) Fail("t = " + Number(t) + " is not a finite time");
    if (!std::isfinite(tolerance_s) || tolerance_s < 0) {
      Fail("tolerance: " + Number(tolerance_s) + " s must be a finite time >= 0");
    }
    cradle::SampleEstimate estimate;
    if (!estimator_.CalculateEstimateAt(t, &estimate, tolerance_s)) {
      throw py::key_error("no window sample within " + Number(tolerance_s) + " s of t = " +
                          Number(t) + " s");
    }
    return RowToDict(estimate.row);
  }

  const cradle::WindowEstimator& Estimator() const {
    return chain_ ? chain_->contacted_part() : estimator_;
  }
  std::size_t WindowSamples() const {
    return chain_ ? chain_->window_samples() : estimator_.window_samples();
  }
  bool Initialized() const { return chain_ ? chain_->initialized() : estimator_.initialized(); }

  void Reset() {
    estimator_.Reset();
    if (chain_) {
      std::string error;
      chain_.reset();
      if (!cradle::ChainWindowEstimator::Create(model_, options_, &chain_, &error)) Fail(error);
      has_chain_row_ = false;
    }
    detector_ = cradle::SlipEventDetector(cradle::SlipEventOptionsFor(model_));
    episodes_.clear();
    Configure();
  }

  py::dict Summary() const {
    if (chain_ && !chain_->has_contacted_part()) {
      // The M-contact window smoother: per skin its prior, no costs.
      cradle::ChainWindowSummary s;
      std::string error;
      if (!chain_->summary(&s, &error)) Fail("summary(): " + error);
      py::dict out;
      out["iterations"] = s.iterations;
      out["termination"] = cradle::SolveTerminationName(s.termination);
      out["solve_time_us"] = s.solve_time_us;
      out["window_samples"] = s.window_samples;
      py::list models, psd, reading_std, at_limit;
      for (std::size_t j = 0; j < s.motion_model.size(); ++j) {
        models.append(cradle::MotionModelName(s.motion_model[j]));
        psd.append(s.motion_psd[j]);
        reading_std.append(s.reading_std[j]);
        at_limit.append(static_cast<bool>(s.motion_psd_at_limit[j]));
      }
      out["motion_model"] = py::tuple(models);
      out["motion_psd"] = py::tuple(psd);
      out["reading_std"] = py::tuple(reading_std);
      out["motion_psd_at_limit"] = py::tuple(at_limit);
      out["report"] = s.BriefReport();
      return out;
    }
    const cradle::SolveSummary& s = Estimator().summary();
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
    out["restarted"] = py::make_tuple(s.restarted[0], s.restarted[1]);
    out["report"] = s.BriefReport();
    return out;
  }

 private:
  // As EstimateLog's online mode (the estimator reads the options itself).
  void Configure() {}

  const cradle::Model model_;
  cradle::EstimatorOptions options_;
  cradle::WindowEstimator estimator_;
  const bool forces_, events_, has_slip_probability_;
  bool pair_forces_ = false;
  cradle::SlipEventDetector detector_;
  std::vector<cradle::SlipEpisode> episodes_;  // closed so far
  // An object of N links on two arms: its estimator, the joint contact 1
  // measures to, the newest row.
  std::unique_ptr<cradle::ChainWindowEstimator> chain_;
  int pair_joint_ = 0;
  cradle::ChainStateRow chain_row_;
  bool has_chain_row_ = false;
};

}  // namespace

PYBIND11_MODULE(_cradle, m) {
  m.doc() =
      "cradle: how a two-link object held in both arms lies and slips, estimated from the\n"
      "contact angles of the arms' tactile skins. Results equal the cradle tool's.";
  m.attr("__version__") = CRADLE_VERSION_STRING;
  DefineColumns(m);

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

  py::class_<Options> options_class(
      m, "EstimatorOptions",
      "The estimator settings: a model file's estimator: section, one attribute per key "
      "(window_size, motion_psd, ..., motion_model, incremental, estimate_theta_std). "
      "EstimatorOptions(**keys) starts from the defaults; a value the estimators refuse "
      "raises ValueError with the library's message (and is not kept), one of the wrong "
      "type TypeError. Also a mapping: options['window_size'], keys(), to_dict().");
  options_class
      .def(py::init([](const py::kwargs& keys) {
             Options options;
             SetOptions(&options, keys);
             return options;
           }))
      .def("to_dict", &OptionsToDict, "Every key and its value, as a plain dict.")
      .def("keys", [](const Options&) {
        py::list keys;
        for (const OptionField& field : OptionFields()) keys.append(field.name);
        return keys;
      }, "The keys, in the order a model file lists them.")
      .def("__getitem__", [](const Options& o, const std::string& key) {
        return FindOptionField<py::key_error>(key).get(o);
      })
      .def("__setitem__", [](Options* o, const std::string& key, const py::object& value) {
        py::dict one;
        one[py::str(key)] = value;
        SetOptions(o, one);
      })
      .def("__iter__", [](const Options&) {
        py::list keys;
        for (const OptionField& field : OptionFields()) keys.append(field.name);
        return keys.attr("__iter__")();
      })
      .def("__len__", [](const Options&) { return OptionFields().size(); })
      .def("__eq__", [](const Options& a, const py::object& b) {
        return py::isinstance<Options>(b) &&
               OptionsToDict(a).equal(OptionsToDict(b.cast<const Options&>()));
      })
      .def("__repr__", &OptionsRepr)
      .def(py::pickle([](const Options& o) { return OptionsToDict(o); },
                      [](const py::dict& keys) {
                        Options options;
                        SetOptions(&options, keys);
                        return options;
                      }));
  options_class.attr("__hash__") = py::none();
  for (const OptionField& field : OptionFields()) {
    const std::string name = field.name;
    options_class.def_property(
        field.name, [name](const Options& o) { return FindOptionField(name).get(o); },
        [name](Options* o, const py::object& value) {
          py::dict one;
          one[py::str(name)] = value;
          SetOptions(o, one);
        });
  }

  py::class_<ModelFile>(m, "Model", "A model file: arm and link geometry, sensor noise, "
                                        "estimator settings (see load_model; the estimator "
                                        "settings can be changed)")
      .def_property_readonly("arm_radius", [](const ModelFile& x) { return x.model.arm_radius; })
      .def_property_readonly("arm_offset", [](const ModelFile& x) {
        return py::make_tuple(x.model.arm_offset(0), x.model.arm_offset(1));
      })
      .def_property_readonly(
          "link_lengths",
          [](const ModelFile& x) {
            if (!x.model.is_chain()) {
              return py::make_tuple(x.model.link_lengths(0), x.model.link_lengths(1));
            }
            py::tuple out(x.model.chain.link_lengths.size());
            for (std::size_t j = 0; j < x.model.chain.link_lengths.size(); ++j) {
              out[j] = x.model.chain.link_lengths[j];
            }
            return out;
          },
          "The links' lengths (m): (a1, a2) for the paper's object, one per link for an object of N links.")
      .def_property_readonly(
          "contacts",
          [](const ModelFile& x) {
            py::list out;
            for (int k = 0; k < x.model.chain.contact_count(); ++k) {
              const cradle::ModelContact& c = x.model.chain.contacts[k];
              py::dict entry;
              entry["link"] = c.link + 1;
              entry["side"] = c.side;
              entry["radius"] = c.radius;
              entry["offset"] = py::make_tuple(c.offset(0), c.offset(1));
              entry["theta_std"] = x.model.skin_theta_std(k);
              entry["radius_std"] = c.radius_std;
              entry["offset_std"] = py::make_tuple(c.offset_std(0), c.offset_std(1));
              entry["theta_bias_std"] = c.theta_bias_std;
              out.append(entry);
            }
            return out;
          },
          "An object of N links' arms, one dict per contact in the log's column order: link (counted from 1), side, radius, offset, theta_std (its skin's stated std) and the calibration tolerances radius_std, offset_std, theta_bias_std; empty for the paper's object.")
      .def_property_readonly("theta_std", [](const ModelFile& x) { return x.model.theta_std; })
      .def_property_readonly(
          "skin_theta_std",
          [](const ModelFile& x) {
            const int skins = x.model.is_chain() ? x.model.chain.contact_count() : 2;
            py::tuple out(skins);
            for (int k = 0; k < skins; ++k) out[k] = x.model.skin_theta_std(k);
            return out;
          },
          "Each skin's stated reading std (rad), one per arm: its own where the model gives one (sensor.arm_theta_std, a contact's theta_std), else theta_std.")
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
      .def_property(
          "estimator", [](ModelFile& x) -> Options& { return x.estimator; },
          [](ModelFile& x, const py::object& options) { x.estimator = OptionsFrom(options); },
          py::return_value_policy::reference_internal,
          "The model file's estimator: section, an EstimatorOptions that this model's "
          "estimates use: model.estimator.window_size = 20 changes it, model.estimator = "
          "EstimatorOptions(...) (or a dict) replaces it.")
      .def("__str__", [](const ModelFile& x) { return cradle::FormatModel(x.model, x.estimator); })
      .def("__repr__", [](const ModelFile& x) {
        return "<cradle.Model r_a=" + Number(x.model.arm_radius) + " m, a=(" +
               Number(x.model.link_lengths(0)) + ", " + Number(x.model.link_lengths(1)) +
               ") m, theta_std=" + Number(x.model.theta_std) + " rad" +
               (x.model.has_object ? ", with object" : "") + ">";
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
      [](const std::string& path, int contacts) {
        cradle::TactileLog log;
        std::string error;
        if (!cradle::ReadTactileLog(path, contacts, &log, &error)) Fail(error);
        return AsColumns(LogToDict(log));
      },
      py::arg("path"), py::kw_only(), py::arg("contacts") = 2,
      "Reads a tactile log (CSV): a dict of numpy arrays t, theta1, theta2 (NaN: no reading) "
      "and, when the file has them, x_rl, y_rl; with contacts=3 or 4 (an object on that many "
      "arms) theta3 and theta4 as well.");

  m.def(
      "read_state",
      [](const std::string& path) {
        cradle::StateTrajectory trajectory;
        std::string error;
        if (!cradle::ReadStateFile(path, &trajectory, &error)) Fail(error);
        return AsColumns(TrajectoryToDict(trajectory));
      },
      py::arg("path"),
      "Reads a state file (a truth or an estimate): a dict of numpy arrays, one per column.");

  m.def(
      "write_state",
      [](const std::string& path, const py::dict& estimate) {
        const cradle::StateTrajectory trajectory = TrajectoryFromDict(estimate, "estimate");
        std::vector<double> t;
        for (const cradle::StateRow& row : trajectory.rows) t.push_back(row.t);
        CheckTimes(t, "estimate");  // what read_state and cradle evaluate would refuse
        CheckOutputs({}, {{"path", path}});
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

  // For estimate_files (cradle/_archive.py): the tool's output checks, and
  // its atomic writer for the manifests.
  m.def(
      "_check_outputs",
      [](const std::vector<std::pair<std::string, std::string>>& inputs,
         const std::vector<std::pair<std::string, std::string>>& outputs) {
        CheckOutputs(NamedPaths(inputs), NamedPaths(outputs));
      },
      py::arg("inputs"), py::arg("outputs"));
  m.def(
      "_check_outputs_are_not_inputs",
      [](const std::vector<std::pair<std::string, std::string>>& inputs,
         const std::vector<std::pair<std::string, std::string>>& outputs) {
        std::string error;
        if (!cradle::internal::CheckOutputsAreNotInputs(NamedPaths(inputs), NamedPaths(outputs),
                                                        &error)) {
          Fail(error);
        }
      },
      py::arg("inputs"), py::arg("outputs"));
  m.def(
      "_check_usage",
      [](const std::string& mode, const py::object& window) { CheckUsage(mode, window); },
      py::arg("mode"), py::arg("window"));
  m.def(
      "_write_file_atomically",
      [](const std::string& path, const std::string& contents) {
        CheckOutputs({}, {{"path", path}});
        std::string error;
        if (!cradle::internal::WriteFileAtomically(path, contents, &error)) Fail(error);
      },
      py::arg("path"), py::arg("contents"));

  m.def("estimate_file", &EstimateFile, py::arg("model"), py::arg("log"), py::arg("out"),
        py::kw_only(), py::arg("mode") = "batch", py::arg("window") = py::none(),
        py::arg("options") = py::none(),
        "Estimates one log file into a state file, as `cradle estimate --model MODEL --log LOG "
        "--out OUT --mode MODE [--window N]` does: the same bytes, written atomically (a "
        "failure leaves no file and raises ValueError with the tool's message). Returns the "
        "warnings the tool would print (a list of str). Releases the GIL while it runs. options (an EstimatorOptions or a dict of estimator: keys) replaces the model file's estimator settings and window then sets window_size; a window with mode batch or direct raises ValueError, as the tool's usage error. A model of N links on M arms ('contacts:') reads the log's M theta columns and writes its layout's state file, as the tool does.");

  m.def("estimate", &Estimate, py::arg("model"), py::arg("t"), py::arg("theta1"),
        py::arg("theta2"), py::kw_only(), py::arg("mode") = "batch",
        py::arg("window") = py::none(), py::arg("x_rl") = py::none(),
        py::arg("y_rl") = py::none(), py::arg("forces") = false, py::arg("options") = py::none(),
        py::arg("theta3") = py::none(), py::arg("theta4") = py::none(),
        "Estimates every row of a log given as arrays (NaN: no reading), as "
        "`cradle estimate --mode MODE [--window N]` does: mode is batch, fixed-lag, online or "
        "direct; window overrides the model's estimator.window_size; x_rl, y_rl (both or "
        "neither) are the arm offset per row (NaN: keep the last). Returns a dict of numpy "
        "arrays: t, the state columns, their _std columns and flags. What the tool prints "
        "as warnings (a reading std far from the model's, batch joins beyond their "
        "tolerance) is issued as RuntimeWarning. forces=True (the model needs an 'object:' "
        "section) adds the columns of `cradle estimate --forces` with the same names (N1, "
        "N1_std, ..., mu2_required_std, p_slip1, p_slip2 when the object gives friction; inf: "
        "a contact that would open, NaN: a singular row) and their flags as force_flags. options (an EstimatorOptions or a dict of estimator: keys) replaces the model's estimator settings and window then sets window_size; a window with mode batch or direct raises ValueError, as the tool's usage error. A model of N links on M arms ('contacts:') takes theta3 (and theta4) for its arms beyond two and returns its layout's columns (joint{j}_x, joint{j}_y, phi{j}, each with _std), as `cradle estimate` writes them; forces=True takes a window mode on the person's layout (the forces of its two contacted links, the hanging links' weights as loads); on other layouts, in every mode, it adds the columns of their force file of M arms (N1..NM, F1..FM, mu1_required..muM_required, mu_least, mu_least_std; force_flags), as `cradle estimate --forces` writes it.");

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
      .def(py::init<const ModelFile&, const py::object&, const py::object&, bool, bool>(),
           py::arg("model"), py::arg("window") = py::none(), py::kw_only(),
           py::arg("options") = py::none(), py::arg("forces") = false,
           py::arg("events") = false,
           "forces=True (the model needs an 'object:' section) adds to each row of update() "
           "the columns of `cradle estimate --mode online --forces` (N1, ..., force_flags); "
           "events=True runs that mode's causal slip detector on each row (episodes(), "
           "finish()). A model of N links on M arms ('contacts:') gives its layout's columns, "
           "as `cradle estimate --mode online` writes them (update() takes theta3, theta4 for "
           "arms beyond two), and the newest sample's estimate only (estimate(i) and "
           "estimate_at raise ValueError); where its contacted part is not the paper's object "
           "(data/person.yaml's is), summary() has no costs, bounds, readings or restarts "
           "(ValueError before the first update) and one entry per skin in its motion prior's tuples, forces=True adds the columns "
           "of the force file of M arms (N1..NM, ..., mu_least, mu_least_std, force_flags) and "
           "events=True is refused on more than two arms.")
      .def("episodes", &PyWindowEstimator::Episodes,
           "The slip episodes closed so far (events=True), as slip_events() gives them: what "
           "`cradle estimate --mode online --events` has written by this row.")
      .def("finish", &PyWindowEstimator::Finish,
           "At the end of a log: closes the episodes still open (open_at_end) and returns "
           "every episode, the whole of `cradle estimate --mode online --events`'s file.")
      .def("update", &PyWindowEstimator::Update, py::arg("t"), py::arg("theta1"),
           py::arg("theta2"), py::arg("x_rl") = std::nan(""), py::arg("y_rl") = std::nan(""),
           py::arg("theta3") = std::nan(""), py::arg("theta4") = std::nan(""),
           "Adds one sample (NaN: no reading; arm offset NaN: keep the last; theta3, theta4 "
           "the readings of arms 3 and 4 of an object on that many) and returns the newest "
           "sample's estimate as a dict (the keys of estimate()). A rejected sample raises "
           "ValueError and leaves the estimator as it was.")
      .def("estimate", &PyWindowEstimator::EstimateAt, py::arg("i") = py::none(),
           "The newest sample's estimate, or with i that of window sample i (0: the oldest), "
           "smoothed by the whole window.")
      .def("estimate_at", &PyWindowEstimator::EstimateAtTime, py::arg("t"),
           py::arg("tolerance") = cradle::WindowEstimator::kDefaultTimeTolerance,
           "The estimate of the window sample nearest to time t (s) within tolerance (s; "
           "default 1e-6, so a time computed as k * dt finds its sample), smoothed by the "
           "whole window. KeyError when no window sample is that close (it has left the "
           "window); ValueError for a negative tolerance.")
      .def_property_readonly("window_samples", &PyWindowEstimator::WindowSamples)
      .def_property_readonly("initialized", &PyWindowEstimator::Initialized)
      .def("summary", &PyWindowEstimator::Summary, "What the last update's solve did.")
      .def("reset", &PyWindowEstimator::Reset, "Forgets every sample.");

  m.def(
      "simulate",
      [](const std::string& path, const py::object& seed, bool forces) {
        unsigned long long s = 0;
        if (!seed.is_none()) {
          if (py::isinstance<py::bool_>(seed) || !PyIndex_Check(seed.ptr())) {
            throw py::type_error("seed must be an integer, got " + Repr(seed));
          }
          const py::int_ value(seed);
          if (value < py::int_(0) || value > py::int_(ULLONG_MAX)) {
            Fail("seed: " + Repr(value) +
                 " is not in range 0 to " + std::to_string(ULLONG_MAX));
          }
          s = value.cast<unsigned long long>();
        }
        cradle::Scenario scenario;
        std::string error;
        if (!cradle::LoadScenario(path, &scenario, &error)) Fail(error);
        if (seed.is_none()) s = scenario.seed;
        if (scenario.model.is_chain()) return SimulateChain(path, scenario, s, forces);
        if (forces && !scenario.model.has_object) {
          Fail(NeedsObject("forces=True", "scenario", path));
        }
        cradle::SimulationResult result;
        bool ok;
        std::vector<cradle::ForceRow> force_rows;
        std::vector<cradle::SlipEpisode> episodes;
        {
          py::gil_scoped_release release;
          ok = cradle::Simulate(scenario, s, &result, &error);
          // What `cradle simulate --forces-truth --events-truth` writes.
          if (ok && forces) {
            force_rows = cradle::TrueForceRows(scenario.model, result.truth);
            episodes = cradle::TrueSlipEpisodes(scenario.model, result.truth);
          }
        }
        if (!ok) Fail(path + ": " + error);
        py::object truth = AsColumns(TrajectoryToDict(result.truth));
        py::object log = AsColumns(LogToDict(result.log));
        if (!forces) return py::make_tuple(truth, log);
        return py::make_tuple(
            truth, log,
            TrueForcesColumns(force_rows, cradle::ForceFileHasSlipProbability(scenario.model)),
            EpisodesToList(episodes));
      },
      py::arg("scenario"), py::arg("seed") = py::none(), py::kw_only(),
      py::arg("forces") = false,
      "Simulates a scenario file as `cradle simulate` does (seed: the scenario's if None). "
      "Returns (truth, log), dicts of numpy arrays. forces=True (the scenario needs an "
      "'object:' section) returns (truth, log, true_forces, true_episodes) as `cradle "
      "simulate --forces-truth --events-truth` writes them: true_forces a dict of t and the "
      "force columns of estimate(..., forces=True) (every _std 0) with force_flags, "
      "true_episodes a list of episode dicts as slip_events() returns. A scenario of N "
      "links on M arms ('contacts:') returns its layout's truth columns and a log of t, "
      "theta1..thetaM; with forces=True, true_forces holds the force file of M arms' "
      "columns for a layout other than the person's, and true_episodes is None on more than "
      "two arms (slip episodes are of two contacts).");

  m.def(
      "write_forces",
      &WriteForces, py::arg("path"), py::arg("columns"),
      "Writes a force file as `cradle estimate --forces` (or `cradle simulate "
      "--forces-truth`) writes it, byte for byte, atomically (a failed write leaves no "
      "file), through the output checks of write_state. columns: a dict with t, the force "
      "columns (N1, N1_std, ..., mu2_required_std, and p_slip1, p_slip2 both or neither) "
      "and force_flags, as estimate(..., forces=True) or simulate(..., forces=True) "
      "return; other keys are ignored. Columns with mu_least (an object on M arms: N1..NM, "
      "F1..FM, mu1_required..muM_required, mu_least, mu_least_std, force_flags) write the "
      "force file of M arms.");

  m.def(
      "write_slip_events",
      &WriteSlipEvents, py::arg("path"), py::arg("episodes"),
      "Writes a slip-event file as `cradle estimate --events` (or `cradle simulate "
      "--events-truth`) writes it, byte for byte, atomically, through the output checks of "
      "write_state. episodes: a list of episode dicts as slip_events(), "
      "WindowEstimator.finish() or simulate(..., forces=True) return.");

  m.def(
      "evaluate_forces",
      [](const py::object& truth_object, const py::object& estimate_object) {
        std::string truth_name, estimate_name, error;
        const cradle::ForceFile truth = ForceFileFrom(truth_object, "truth", &truth_name);
        const cradle::ForceFile estimate =
            ForceFileFrom(estimate_object, "estimate", &estimate_name);
        cradle::ForceEvaluationReport report;
        if (!cradle::EvaluateForces(truth, estimate, &report, &error)) {
          Fail(estimate_name + " against " + truth_name + ": " + error);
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
      "Scores estimated forces against the true ones, as `cradle evaluate --forces-truth TRUTH "
      "--forces ESTIMATE --json` does under 'forces': {'rows': int, 'skipped': {'singular', "
      "'opening', 'non_finite'}, 'groups': {name: metrics}, 'columns': {name: metrics}} (groups N, "
      "F, mu_required, forces; columns N1, N2, F1, F2, mu1_required, mu2_required). Each of truth "
      "and estimate is a force file's path or force columns (a dict as simulate(..., forces=True) "
      "or estimate(..., forces=True) return). A bad file raises ValueError 'FILE:LINE: problem'.");

  m.def(
      "evaluate_slip_events",
      [](const py::object& truth_object, const py::object& estimate_object,
         const py::object& log_duration, const py::object& truth_state, double min_duration) {
        cradle::SlipEventEvaluationOptions options;
        options.min_duration_s = min_duration;
        std::string error;
        if (!options.IsValid(&error)) Fail("min_duration: " + error);
        if (log_duration.is_none() == truth_state.is_none()) {
          Fail("evaluate_slip_events: give log_duration (s) or truth_state (the state truth, "
               "whose time span `cradle evaluate --events` uses), not " +
               std::string(log_duration.is_none() ? "neither" : "both"));
        }
        std::string truth_name, estimate_name;
        const std::vector<cradle::SlipEpisode> truth =
            EpisodesFrom(truth_object, "truth", &truth_name);
        const std::vector<cradle::SlipEpisode> estimate =
            EpisodesFrom(estimate_object, "estimate", &estimate_name);
        double duration_s;
        if (!log_duration.is_none()) {
          if (!PyFloat_Check(log_duration.ptr()) && !PyIndex_Check(log_duration.ptr())) {
            throw py::type_error("log_duration must be a number (s), got " + Repr(log_duration));
          }
          duration_s = log_duration.cast<double>();
        } else {
          // As the tool: the span of the log the truth covers.
          std::string state_path;
          cradle::StateTrajectory state;
          if (AsPath(truth_state, &state_path)) {
            if (!cradle::ReadStateFile(state_path, &state, &error)) Fail(error);
          } else {
            if (!IsMapping(truth_state)) {
              throw py::type_error("truth_state: expected a state file's path or a dict of "
                                   "its columns (simulate(), read_state())");
            }
            state = TrajectoryFromDict(py::dict(truth_state), "truth_state");
          }
          if (state.rows.empty()) Fail("truth_state: no rows");
          duration_s = state.rows.back().t - state.rows.front().t;
        }
        cradle::SlipEventEvaluationReport r;
        if (!cradle::EvaluateSlipEvents(truth, estimate, duration_s, options, &r, &error)) {
          Fail(estimate_name + " against " + truth_name + ": " + error);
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
      py::arg("truth"), py::arg("estimate"), py::arg("log_duration") = py::none(),
      py::kw_only(), py::arg("truth_state") = py::none(), py::arg("min_duration") = 0.2,
      "Scores estimated slip episodes against the true ones, as `cradle evaluate --events-truth "
      "TRUTH --events ESTIMATE --json` does under 'events': a dict with hits, hit_rate, "
      "false_episodes, false_per_minute, onset_delay_median_s, onset_delay_max_s, merged_onsets, "
      "distance_rmse_m, ... and the per-hit lists onset_delays_s and distance_errors_m. Each of "
      "truth and estimate is a slip-event file's path or a list of episode dicts (slip_events(), "
      "simulate(..., forces=True)). The false-episode rate is per minute of log_duration (s), or, "
      "as the tool takes it, of the time span of truth_state (the state truth: its path or "
      "columns, last t - first t); give one of the two. min_duration (s): the true episodes longer "
      "than it are scored (--min-episode-duration).");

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
