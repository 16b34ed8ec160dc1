#include "util/csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

namespace cradle {
namespace internal {
namespace {

// Splits `line` at its commas into `cells`, each trimmed of surrounding
// blanks; the strings of `cells` are reused (no allocation per row).
void SplitCells(const std::string& line, std::vector<std::string>* cells) {
  std::size_t count = 0;
  const char* at = line.data();
  const char* const end = at + line.size();
  while (true) {
    const char* comma = static_cast<const char*>(std::memchr(at, ',', static_cast<std::size_t>(end - at)));
    const char* cell_end = comma == nullptr ? end : comma;
    const char* first = at;
    while (first < cell_end && (*first == ' ' || *first == '\t')) ++first;
    const char* last = cell_end;
    while (last > first && (last[-1] == ' ' || last[-1] == '\t')) --last;
    if (count == cells->size()) cells->emplace_back();
    (*cells)[count++].assign(first, static_cast<std::size_t>(last - first));
    if (comma == nullptr) break;
    at = comma + 1;
  }
  cells->resize(count);
}

bool BlankOrComment(const std::string& line) {
  for (const char c : line) {
    if (c == ' ' || c == '\t') continue;
    return c == '#';
  }
  return true;
}

std::string Where(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

// A cell as quoted in an error: whole when short, else its start and length.
std::string Excerpt(const std::string& cell) {
  if (cell.size() <= 40) return "'" + cell + "'";
  return "'" + cell.substr(0, 24) + "...' (" + std::to_string(cell.size()) + " characters)";
}

}  // namespace

int CsvTable::ColumnIndex(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

bool CsvStreamReader::NextLine(std::vector<std::string>* cells, std::string* error,
                               bool* failed) {
  *failed = false;
  std::string& line = line_;  // reused: no allocation per row
  while (std::getline(*in_, line)) {
    ++line_number_;
    if (line_number_ == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) {
      line.erase(0, 3);  // UTF-8 byte-order mark
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (std::memchr(line.data(), '\0', line.size()) != nullptr) {
      *error = Where(path_, line_number_) + "binary data (NUL byte); not a CSV text file";
      *failed = true;
      return false;
    }
    if (BlankOrComment(line)) continue;
    SplitCells(line, cells);
    return true;
  }
  if (in_->bad()) {
    *error = path_ + ": read error";
    *failed = true;
  }
  return false;
}

bool CsvStreamReader::ReadHeader(std::string* error) {
  std::vector<std::string> cells;
  bool failed = false;
  if (!NextLine(&cells, error, &failed)) {
    if (!failed) *error = path_ + ": empty file (no header row)";
    return false;
  }
  // One column whose name holds a ';' or a tab: a file of another
  // delimiter, which would otherwise read as "missing column 't'".
  if (cells.size() == 1) {
    for (const auto& [delimiter, name] : {std::pair<char, const char*>{';', "';'"},
                                          {'\t', "tabs"}}) {
      if (cells[0].find(delimiter) == std::string::npos) continue;
      *error = Where(path_, line_number_) + "the header's columns are separated by " + name +
               "; cradle reads comma-separated files";
      return false;
    }
  }
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (cells[i].empty()) {
      *error = Where(path_, line_number_) + "header column " + std::to_string(i + 1) +
               " has no name";
      return false;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (cells[j] == cells[i]) {
        *error = Where(path_, line_number_) + "column '" + cells[i] +
                 "' appears twice in the header";
        return false;
      }
    }
  }
  header_ = std::move(cells);
  return true;
}

bool CsvStreamReader::Next(CsvTable::Row* row, bool* end, std::string* error) {
  const CsvTable::Row* next = nullptr;
  if (!NextRow(&next, end, error)) return false;
  if (!*end) *row = *next;
  return true;
}

bool CsvStreamReader::NextRow(const CsvTable::Row** row, bool* end, std::string* error) {
  *end = false;
  bool failed = false;
  if (!NextLine(&row_.cells, error, &failed)) {
    *end = !failed;
    return !failed;
  }
  if (row_.cells.size() != header_.size()) {
    *error = Where(path_, line_number_) + "expected " + std::to_string(header_.size()) +
             " cells as in the header, found " + std::to_string(row_.cells.size()) +
             (in_->eof() ? " (truncated last line?)" : "");
    return false;
  }
  row_.line = line_number_;
  *row = &row_;
  return true;
}

namespace {

bool ParseStream(const std::string& path, std::istream& in, CsvTable* table,
                 std::string* error) {
  *table = CsvTable();
  CsvStreamReader reader(&in, path);
  if (!reader.ReadHeader(error)) return false;
  table->header = reader.header();
  while (true) {
    const CsvTable::Row* row = nullptr;
    bool end = false;
    if (!reader.NextRow(&row, &end, error)) return false;
    if (end) return true;
    table->rows.push_back(*row);
  }
}

}  // namespace

bool ReadCsv(const std::string& path, CsvTable* table, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open file for reading";
    return false;
  }
  return ParseStream(path, in, table, error);
}

bool ParseCsv(const std::string& name, const std::string& text, CsvTable* table,
              std::string* error) {
  std::istringstream in(text);
  return ParseStream(name, in, table, error);
}

bool ParseCell(const std::string& cell, double* value, bool* missing,
               std::string* problem) {
  *missing = false;
  const auto is_nan = [&cell]() {
    if (cell.size() != 3) return false;
    for (int i = 0; i < 3; ++i) {
      if (std::tolower(static_cast<unsigned char>(cell[i])) != "nan"[i]) return false;
    }
    return true;
  };
  if (cell.empty() || is_nan()) {
    *missing = true;
    *value = std::nan("");
    return true;
  }
  const char* begin = cell.data();
  const char* end = begin + cell.size();
  if (*begin == '+') ++begin;  // from_chars rejects a leading '+'
  double parsed = 0.0;
  const auto result = std::from_chars(begin, end, parsed);
  if (result.ec == std::errc::result_out_of_range) {
    *problem = Excerpt(cell) + " is out of the range of a double";
    return false;
  }
  if (result.ec != std::errc() || result.ptr != end) {
    *problem = Excerpt(cell) + " is not a number";
    return false;
  }
  if (!std::isfinite(parsed)) {
    *problem = Excerpt(cell) + " is not finite";
    return false;
  }
  *value = parsed;
  return true;
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

}  // namespace internal
}  // namespace cradle
