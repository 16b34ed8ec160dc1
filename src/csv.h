// Internal: a strict reader for the project's CSV files (header row, columns
// by name, '#' comment lines, CRLF and a UTF-8 BOM accepted) and a writer of
// shortest round-trip numbers.
#ifndef CRADLE_SRC_CSV_H_
#define CRADLE_SRC_CSV_H_

#include <cstddef>
#include <istream>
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
