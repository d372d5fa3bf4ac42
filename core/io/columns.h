// Numeric column files: whitespace- or comma-separated, '#' comment lines and blank lines
// skipped. Used for IMU records and Allan input.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace panoptes::io {

// Rows of numbers. Throws InputError("<path>:<line>") on a token that is not a number or a row
// whose column count differs from the first row.
std::vector<std::vector<double>> ReadNumericColumns(const std::string& path);

// A 3-axis time series in rows 't x y z' (t in seconds). `layout` names the columns in the error
// message, e.g. "t ax ay az".
void ReadTriadRecord(const std::string& path, const std::string& layout, std::vector<double>* t_s,
                     std::vector<Eigen::Vector3d>* xyz);

}  // namespace panoptes::io
