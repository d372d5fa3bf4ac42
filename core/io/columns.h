// Numeric column files: whitespace- or comma-separated, '#' comment lines and blank lines
// skipped. Used for IMU records and Allan input.
#pragma once

#include <string>
#include <vector>

namespace panoptes::io {

// Rows of numbers. Throws InputError("<path>:<line>") on a token that is not a number or a row
// whose column count differs from the first row.
std::vector<std::vector<double>> ReadNumericColumns(const std::string& path);

}  // namespace panoptes::io
