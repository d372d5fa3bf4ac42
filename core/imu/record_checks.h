// Checks of a raw 3-axis record before calibration.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace panoptes::imu {

// Samples that sit at an axis's extreme value in runs of >= 3 equal readings: the signature of a
// sensor clipped at its full scale (a real signal does not repeat its extreme exactly).
// Returns the count; `message` gets a one-line warning when it is non-zero.
size_t CountSaturatedSamples(const std::vector<Eigen::Vector3d>& readings, std::string* message);

}  // namespace panoptes::imu
