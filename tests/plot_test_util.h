// The plot tests' reader of the data files cradle plot hands gnuplot.
#ifndef CRADLE_TESTS_PLOT_TEST_UTIL_H_
#define CRADLE_TESTS_PLOT_TEST_UTIL_H_

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.h"

namespace cradle {
namespace testing {

// Data rows of a whitespace-separated file, as numbers ("NaN" as NaN).
inline std::vector<std::vector<double>> DataRows(const std::string& path) {
  std::vector<std::vector<double>> rows;
  std::istringstream text(ReadText(path));
  for (std::string line; std::getline(text, line);) {
    std::istringstream cells(line);
    std::vector<double> row;
    for (std::string cell; cells >> cell;) {
      row.push_back(cell == "NaN" ? std::nan("") : std::stod(cell));
    }
    rows.push_back(row);
  }
  return rows;
}

}  // namespace testing
}  // namespace cradle

#endif  // CRADLE_TESTS_PLOT_TEST_UTIL_H_
