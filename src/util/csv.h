// Internal: a strict reader for the project's CSV files (header row, columns
// by name, '#' comment lines, CRLF and a UTF-8 BOM accepted) and a writer of
// shortest round-trip numbers.
#ifndef CRADLE_SRC_CSV_H_
#define CRADLE_SRC_CSV_H_

#include <cstddef>
#include <istream>
#include <utility>
#include <string>
#include <vector>

namespace cradle {
namespace internal {

struct CsvTable {
  std::vector<std::string> header;
  // One entry per data row: its 1-based line number in the file and its cells
  // (trimmed of surrounding blanks), as many as the header has.
  struct Row {
    int line = 0;
    std::vector<std::string> cells;
  };
  std::vector<Row> rows;

  // Index of a header column, or -1.
  int ColumnIndex(const std::string& name) const;
};

// Reads `path`. Fails on an unreadable or empty file, a missing or duplicated
// header name, a row whose cell count differs from the header's, or a NUL
// byte (binary data). Error messages start with "path:line:".
bool ReadCsv(const std::string& path, CsvTable* table, std::string* error);
// The same for text already in memory; `name` stands for the path in errors.
bool ParseCsv(const std::string& name, const std::string& text, CsvTable* table,
              std::string* error);

// Reads a CSV text row by row from a stream (standard input, a pipe), with
// the checks of ReadCsv; ReadCsv and ParseCsv are built on it.
class CsvStreamReader {
 public:
  CsvStreamReader(std::istream* in, std::string path) : in_(in), path_(std::move(path)) {}
  // Reads up to and including the header row.
  bool ReadHeader(std::string* error);
  // The next data row; *end at the end of the input.
  bool Next(CsvTable::Row* row, bool* end, std::string* error);
  // The same without a copy: *row points into the reader, valid until the
  // next call (its strings are reused from row to row).
  bool NextRow(const CsvTable::Row** row, bool* end, std::string* error);
  const std::vector<std::string>& header() const { return header_; }
  const std::string& path() const { return path_; }

 private:
  // The next line that is not blank or a comment; false at the end.
  bool NextLine(std::vector<std::string>* cells, std::string* error, bool* failed);
  std::istream* in_;
  std::string path_;
  std::vector<std::string> header_;
  std::string line_;     // the line read last
  CsvTable::Row row_;    // the row NextRow gave last
  int line_number_ = 0;
};

// Parses a cell. An empty cell or "nan" (any case) gives NaN with
// *missing = true. Anything else must be a complete finite decimal number.
// On failure fills *problem with a short description.
bool ParseCell(const std::string& cell, double* value, bool* missing,
               std::string* problem);

// Shortest decimal text that reads back as exactly `value`; "nan" for NaN.
std::string FormatNumber(double value);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CSV_H_
