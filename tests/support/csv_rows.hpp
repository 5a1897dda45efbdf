// A CSV text as rows of cells, for the tests that read the report's and the client's CSV files.
// Plain commas only (the files these tests read quote nothing); a trailing empty cell counts.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace granular::testing {

inline std::vector<std::vector<std::string>> csv_rows(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(csv);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');)
      cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}

}  // namespace granular::testing
