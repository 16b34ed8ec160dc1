#include "cradle/tactile_log.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <array>
#include <system_error>
#include <utility>

#include "util/atomic_file.h"
#include "util/csv.h"

namespace cradle {

namespace internal {

// Where a log's columns are in its header.
struct TactileColumns {
  int t = -1, x = -1, y = -1;
  int contacts = 2;
  std::array<int, kMaxLogContacts> theta{-1, -1, -1, -1};
  std::array<std::string, kMaxLogContacts> theta_name{"theta1", "theta2", "theta3", "theta4"};
  bool Resolve(const std::string& path, const std::vector<std::string>& header,
               std::string* error);
};

bool TactileColumns::Resolve(const std::string& path, const std::vector<std::string>& header,
                             std::string* error) {
  const auto index = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    return -1;
  };
  t = index("t");
  for (int k = 0; k < contacts; ++k) theta[k] = index(theta_name[k]);
  x = index("x_rl");
  y = index("y_rl");
  std::vector<std::pair<std::string, int>> required = {{"t", t}};
  for (int k = 0; k < contacts; ++k) required.emplace_back(theta_name[k], theta[k]);
  for (const auto& [name, col] : required) {
    if (col < 0) {
      *error = path + ": missing required column '" + name + "' in the header";
      return false;
    }
  }
  if ((x < 0) != (y < 0)) {
    *error = path + ": the header has only one of 'x_rl', 'y_rl'; give both or neither";
    return false;
  }
  return true;
}

bool ParseTactileRow(const std::string& path, const TactileColumns& columns,
                     const CsvTable::Row& row, const TactileSample* previous,
                     TactileSample* sample, std::string* error) {
  // "path:line: ", built only for an error.
  const auto where = [&]() { return path + ":" + std::to_string(row.line) + ": "; };
  auto cell = [&](int col, const char* name, double* value, bool* missing) {
    std::string problem;
    if (!ParseCell(row.cells[col], value, missing, &problem)) {
      *error = where() + "column '" + name + "' (" + std::to_string(col + 1) + "): " + problem;
      return false;
    }
    return true;
  };
  *sample = TactileSample();
  bool missing = false;
  if (!cell(columns.t, "t", &sample->t, &missing)) return false;
  if (missing) {
    *error = where() + (row.cells[columns.t].empty() ? "t is empty" : "t is nan") +
             "; every row needs a finite time";
    return false;
  }
  if (previous != nullptr && !(sample->t > previous->t)) {
    *error = where() + "time " + FormatNumber(sample->t) +
             (sample->t == previous->t
                  ? " repeats the previous row's time"
                  : " is before the previous row's " + FormatNumber(previous->t)) +
             "; t must be strictly increasing";
    return false;
  }
  const std::array<double*, kMaxLogContacts> values = {&sample->theta1, &sample->theta2,
                                                         &sample->theta3, &sample->theta4};
  for (int k = 0; k < columns.contacts; ++k) {
    const int col = columns.theta[k];
    const char* name = columns.theta_name[k].c_str();
    double* value = values[k];
    if (!cell(col, name, value, &missing)) return false;
    if (!missing && std::abs(*value) > kMaxAbsTheta) {
      *error = where() + "column '" + name + "': " + row.cells[col] +
               " rad is outside +-4 pi; angles are in radians (degrees given?)";
      return false;
    }
  }
  if (columns.x >= 0) {
    bool x_missing = false, y_missing = false;
    if (!cell(columns.x, "x_rl", &sample->arm_offset(0), &x_missing) ||
        !cell(columns.y, "y_rl", &sample->arm_offset(1), &y_missing)) {
      return false;
    }
    if (x_missing != y_missing) {
      *error = where() + "give both x_rl and y_rl or leave both empty";
      return false;
    }
    if (!x_missing && sample->arm_offset.norm() > 20.0) {
      *error = where() + "arm offset is more than 20 m long; lengths are in metres";
      return false;
    }
  }
  return true;
}

}  // namespace internal

namespace {

// Row by row as they are read (TactileLogStream), not through a table of
// every cell's text first: about twice as fast (1.9e6 rows/s on a 60 000-row
// log), and a file's text is never held whole. `expected_rows`: room made
// up front (growing the vector copies it at every doubling).
bool ReadStream(std::istream* in, const std::string& name, int contacts,
                std::size_t expected_rows, TactileLog* log, std::string* error) {
  if (contacts < 2 || contacts > kMaxLogContacts) {
    *error = name + ": a log has the readings of 2 to " + std::to_string(kMaxLogContacts) +
             " arms, not " + std::to_string(contacts);
    return false;
  }
  TactileLogStream stream(in, name, contacts);
  TactileLog parsed;
  parsed.samples.reserve(expected_rows);
  TactileSample sample;
  bool end = false;
  while (true) {
    if (!stream.Next(&sample, &end, error)) return false;
    if (end) break;
    parsed.samples.push_back(sample);
  }
  parsed.has_arm_offset_columns = stream.has_arm_offset_columns();
  parsed.contacts = contacts;
  *log = std::move(parsed);
  return true;
}

}  // namespace

bool ReadTactileLog(const std::string& path, TactileLog* log, std::string* error) {
  return ReadTactileLog(path, 2, log, error);
}

bool ReadTactileLog(const std::string& path, int contacts, TactileLog* log, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open file for reading";
    return false;
  }
  // A row is at least 4 bytes, most are over 12: room for the file's rows
  // (pages never touched cost nothing).
  std::error_code size_error;
  const std::uintmax_t bytes = std::filesystem::file_size(path, size_error);
  const std::size_t expected_rows =
      size_error ? 0
                 : static_cast<std::size_t>(std::min<std::uintmax_t>(bytes / 12 + 16, 1u << 22));
  return ReadStream(&in, path, contacts, expected_rows, log, error);
}

bool ReadTactileLog(std::istream* in, const std::string& name, TactileLog* log,
                    std::string* error) {
  return ReadStream(in, name, 2, 0, log, error);
}

bool ReadTactileLog(std::istream* in, const std::string& name, int contacts, TactileLog* log,
                    std::string* error) {
  return ReadStream(in, name, contacts, 0, log, error);
}

bool ParseTactileLog(const std::string& text, const std::string& name, TactileLog* log,
                     std::string* error) {
  std::istringstream in(text);
  return ReadStream(&in, name, 2, text.size() / 12 + 16, log, error);
}

// The reader, the header's columns and the previous row (times must increase).
class TactileLogStream::Impl {
 public:
  Impl(std::istream* in, const std::string& name, int contacts) : reader_(in, name) {
    columns_.contacts = std::clamp(contacts, 2, kMaxLogContacts);
  }

  bool Next(TactileSample* sample, bool* end, std::string* error) {
    *end = false;
    if (!started_) {
      started_ = true;
      if (!reader_.ReadHeader(error) || !columns_.Resolve(reader_.path(), reader_.header(), error)) {
        failed_ = true;
        return false;
      }
    }
    if (failed_) {
      *error = reader_.path() + ": the log could not be read further";
      return false;
    }
    const internal::CsvTable::Row* row = nullptr;
    if (!reader_.NextRow(&row, end, error)) {
      failed_ = true;
      return false;
    }
    if (*end) {
      if (rows_ == 0) {
        *error = reader_.path() + ": no data rows after the header";
        failed_ = true;
        return false;
      }
      return true;
    }
    if (!internal::ParseTactileRow(reader_.path(), columns_, *row, rows_ > 0 ? &previous_ : nullptr,
                                   sample, error)) {
      failed_ = true;
      return false;
    }
    previous_ = *sample;
    ++rows_;
    return true;
  }

  bool has_arm_offset_columns() const { return columns_.x >= 0; }

 private:
  internal::CsvStreamReader reader_;
  internal::TactileColumns columns_;
  TactileSample previous_;
  std::size_t rows_ = 0;
  bool started_ = false;
  bool failed_ = false;
};

TactileLogStream::TactileLogStream(std::istream* in, const std::string& name, int contacts)
    : impl_(std::make_unique<Impl>(in, name, contacts)) {}
TactileLogStream::~TactileLogStream() = default;

bool TactileLogStream::Next(TactileSample* sample, bool* end, std::string* error) {
  return impl_->Next(sample, end, error);
}

bool TactileLogStream::has_arm_offset_columns() const { return impl_->has_arm_offset_columns(); }

std::string FormatTactileLog(const TactileLog& log) {
  using internal::FormatNumber;
  const int contacts = std::clamp(log.contacts, 2, kMaxLogContacts);
  std::string out = "t";
  for (int k = 0; k < contacts; ++k) out += ",theta" + std::to_string(k + 1);
  out += log.has_arm_offset_columns ? ",x_rl,y_rl\n" : "\n";
  auto optional = [](double v) { return std::isnan(v) ? std::string() : FormatNumber(v); };
  for (const TactileSample& s : log.samples) {
    out += FormatNumber(s.t);
    for (int k = 0; k < contacts; ++k) out += "," + optional(s.theta(k));
    if (log.has_arm_offset_columns) {
      out += "," + optional(s.arm_offset(0)) + "," + optional(s.arm_offset(1));
    }
    out += "\n";
  }
  return out;
}

bool WriteTactileLog(const std::string& path, const TactileLog& log,
                     std::string* error) {
  return internal::WriteFileAtomically(path, FormatTactileLog(log), error);
}

}  // namespace cradle
