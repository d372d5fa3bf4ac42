// Laser rangefinder by ray casting (issue 8; the paper's Leica Disto D2, docs/method.md 6 and 8):
// one beam along the sensor's +z, the first surface along it, within a working range, with a
// spot of finite divergence: the spot's rays land on whatever they meet, and the reading is the
// energy-weighted mean of their distances (a phase-shift rangefinder's mixed return at an
// edge), plus Gaussian noise. No return on sky, beyond the range, or when too little of the
// spot comes back.
#pragma once

#include <cstdint>
#include <string>

#include "core/geometry/pose.h"
#include "core/rig/measurements.h"
#include "sim/embree_scene.h"

namespace panoptes::sim {

struct RangefinderModel {
  // Leica Disto D2 class: 0.05-60 m, "typical +-1.5 mm" (ISO 16331-1: a 2-sigma figure).
  double range_min_m = 0.05;
  double range_max_m = 60;
  double noise_sigma_m = 0.00075;
  // Full divergence angle of the spot (D2: ~6 mm at 10 m): 0.6 mrad; 0 = a single ray.
  double divergence_rad = 6e-4;
  int spot_rings = 3;           // concentric rings of 8 rays each, plus the centre ray
  // Below this fraction of the spot's energy coming back there is no reading.
  double min_return_fraction = 0.5;

  bool IsValid(std::string* why) const;
};

// What the beam met (truth for scoring), beside the reading.
struct RangefinderTruth {
  double centre_range_m = 0;   // the centre ray's first surface; NaN when it misses
  double returned_fraction = 0;
};

// One reading of a rangefinder at T_world_lrf (beam from its origin along its +z). `seed` and
// `index` key the noise (counter-based: the same reading for the same key).
rig::RangeReading MeasureRange(const EmbreeScene& scene, const geometry::Pose& T_world_lrf, const RangefinderModel& model,
                               uint64_t seed, uint64_t index, int64_t t_ns, const std::string& sensor,
                               RangefinderTruth* truth = nullptr);

}  // namespace panoptes::sim
