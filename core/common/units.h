// The project's angle units (docs/conventions.md): radians inside, degrees and arcminutes at
// the edges (options, reports). One definition for every file.
#pragma once

#include <numbers>

namespace panoptes {

inline constexpr double kDeg = std::numbers::pi / 180;  // one degree, in radians
inline constexpr double kArcmin = kDeg / 60;             // one arcminute, in radians

}  // namespace panoptes
