// The tactile log: timed contact-angle readings from the two arms' skins.
//
// CSV with a header row; columns by name in any order; '#' lines are comments;
// CRLF line ends and a UTF-8 byte-order mark are accepted.
//   t          s, strictly increasing (required)
//   theta1     rad, contact angle on the right arm (required column)
//   theta2     rad, contact angle on the left arm (required column)
//   theta3, theta4
//              rad, the third and fourth arms' contact angles: required
//              for an object on that many arms (model.h's `contacts:`),
//              ignored otherwise
//   x_rl, y_rl m, arm offset at that time (optional, both or neither)
// An empty cell or `nan` in theta1/theta2 means no reading from that sensor at
// that time (asynchronous sensors, dropouts). An empty x_rl/y_rl cell holds the
// last offset given (the model's arm_offset before the first). Other columns
// are ignored, so a truth file is also a valid log.
#ifndef CRADLE_TACTILE_LOG_H_
#define CRADLE_TACTILE_LOG_H_

#include <cmath>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/export.h"

namespace cradle {

struct TactileSample {
  double t = 0.0;
  double theta1 = 0.0;  // NaN: no reading
  double theta2 = 0.0;  // NaN: no reading
  // Arms 3 and 4 of an object on that many arms; NaN: no reading (or no
  // such arm).
  double theta3 = std::nan("");
  double theta4 = std::nan("");
  // Arm offset (x_rl, y_rl) at t; NaN when the log gives none for this row.
  Eigen::Vector2d arm_offset = Eigen::Vector2d::Constant(std::nan(""));

  bool has_theta1() const { return !std::isnan(theta1); }
  bool has_theta2() const { return !std::isnan(theta2); }
  bool has_arm_offset() const { return !std::isnan(arm_offset(0)); }
  // Arm k's reading, k = 0..3 (0-based: theta1 is k = 0).
  double theta(int k) const { return k == 0 ? theta1 : k == 1 ? theta2 : k == 2 ? theta3 : theta4; }
  bool has_theta(int k) const { return !std::isnan(theta(k)); }
};

// Arms a log can have readings of (theta1 .. theta4).
inline constexpr int kMaxLogContacts = 4;

struct TactileLog {
  std::vector<TactileSample> samples;
  bool has_arm_offset_columns = false;  // written back as x_rl, y_rl columns
  int contacts = 2;                     // the theta columns read and written
};

// Largest |theta| accepted in a log, rad. Contact angles beyond two turns are
// taken to be a unit mistake (degrees written as radians).
inline constexpr double kMaxAbsTheta = 4.0 * 3.14159265358979323846;

// Reads and validates a log. Errors read "path:line: problem".
CRADLE_EXPORT bool ReadTactileLog(const std::string& path, TactileLog* log, std::string* error);
// The same with the readings of `contacts` arms (2 to kMaxLogContacts):
// theta1 .. theta<contacts> required, each checked as theta1 is.
CRADLE_EXPORT bool ReadTactileLog(const std::string& path, int contacts, TactileLog* log,
                                  std::string* error);
// The same from a stream (standard input, a pipe); `name` stands for the
// path in errors.
CRADLE_EXPORT bool ReadTactileLog(std::istream* in, const std::string& name, TactileLog* log,
                                  std::string* error);
// The same for a log already in memory.
CRADLE_EXPORT bool ParseTactileLog(const std::string& text, const std::string& name,
                                   TactileLog* log, std::string* error);
CRADLE_EXPORT bool ReadTactileLog(std::istream* in, const std::string& name, int contacts,
                                  TactileLog* log, std::string* error);

// A log read row by row as it arrives (standard input, a pipe from a sensor
// driver), with every check of ReadTactileLog:
//
//   cradle::TactileLogStream stream(&std::cin, "stdin");
//   cradle::TactileSample sample;
//   bool end = false;
//   while (stream.Next(&sample, &end, &error) && !end) { ... }
class CRADLE_EXPORT TactileLogStream {
 public:
  // `name` stands for the path in errors. `in` must outlive the stream.
  // `contacts`: the arms whose theta columns are read (2 to
  // kMaxLogContacts).
  TactileLogStream(std::istream* in, const std::string& name, int contacts = 2);
  ~TactileLogStream();
  // The next sample; *end (and true) at the end of the input. The header
  // is read with the first call. Errors read "name:line: problem".
  bool Next(TactileSample* sample, bool* end, std::string* error);
  // Whether the log has x_rl, y_rl columns (known after the first call).
  bool has_arm_offset_columns() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes atomically (temporary file, then rename).
CRADLE_EXPORT bool WriteTactileLog(const std::string& path, const TactileLog& log,
                                   std::string* error);
CRADLE_EXPORT std::string FormatTactileLog(const TactileLog& log);

}  // namespace cradle

#endif  // CRADLE_TACTILE_LOG_H_
