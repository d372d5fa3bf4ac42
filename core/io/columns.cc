#include "core/io/columns.h"

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "core/common/error.h"

namespace panoptes::io {

std::vector<std::vector<double>> ReadNumericColumns(const std::string& path) {
  std::ifstream in(path);
  PANOPTES_INPUT_CHECK(in.good(), path, "cannot open file");
  std::vector<std::vector<double>> rows;
  std::string line;
  for (long lineno = 1; std::getline(in, line); ++lineno) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<double> row;
    const char* p = line.c_str();
    while (*p) {
      while (*p == ' ' || *p == '\t' || *p == ',' || *p == '\r' || *p == ';') ++p;
      if (!*p) break;
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p) {
        // A header row of names (e.g. EuRoC's "#timestamp [ns],w_RS_S_x ...") is allowed first.
        PANOPTES_INPUT_CHECK(rows.empty() && row.empty(), path + ":" + std::to_string(lineno),
                             "'" << std::string(p).substr(0, 20) << "' is not a number");
        row.clear();
        break;
      }
      row.push_back(v);
      p = end;
    }
    if (row.empty()) continue;
    PANOPTES_INPUT_CHECK(rows.empty() || row.size() == rows[0].size(), path + ":" + std::to_string(lineno),
                         "has " << row.size() << " columns, the first row has " << rows[0].size());
    rows.push_back(std::move(row));
  }
  PANOPTES_INPUT_CHECK(!rows.empty(), path, "holds no numeric rows");
  return rows;
}

void ReadTriadRecord(const std::string& path, const std::string& layout, std::vector<double>* t_s,
                     std::vector<Eigen::Vector3d>* xyz) {
  const auto rows = ReadNumericColumns(path);
  PANOPTES_INPUT_CHECK(rows[0].size() == 4, path, "expected 4 columns '" << layout << "', got " << rows[0].size());
  t_s->clear();
  xyz->clear();
  for (const auto& r : rows) {
    t_s->push_back(r[0]);
    xyz->emplace_back(r[1], r[2], r[3]);
  }
}

}  // namespace panoptes::io
