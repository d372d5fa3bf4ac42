// A procedural urban scene for the panorama (issue 9; docs/method.md 8: buildings with windows, roof
// edges and ridges near the flight line): ground, a street along the flight line and cross
// streets, buildings from `near_m` to `far_m` off the line with window grids (warm glass in
// LWIR), flat and gabled roofs (sun-heated), street poles and trees. Seeded and deterministic.
//
// World frame (glTF's, y up): x along the flight line, y up, z to the right of the line,
// metres; the ground is y = 0 and the flight line runs above z = 0 from x = 0 to x = length_m.
// "Left" below is the -z side.
#pragma once

#include <cstdint>
#include <string>

#include "scenes/scene.h"

namespace panoptes::scenes {

struct CityOptions {
  uint64_t seed = 1;
  double length_m = 1000;           // along the flight line
  double near_m = 15, far_m = 500;  // building fronts' distance from the line (both sides)
  int buildings = 90;
  double street_width_m = 14;       // the street under the flight line
  double ambient_temperature_K = 288.15;
  double window_temperature_K = 295.15;  // heated interiors behind glass
  double roof_heating_K = 18;            // sun-heated roofs above ambient
  double ground_heating_K = 8;           // sun-heated asphalt above ambient

  bool IsValid(std::string* why) const;
};

Scene MakeCity(const CityOptions& options);

}  // namespace panoptes::scenes
