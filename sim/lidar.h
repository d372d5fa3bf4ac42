// Velodyne VLP-16 by ray casting (issue 8; docs/method.md 6's lidar): 16 lasers at -15..+15 deg in
// the datasheet's interleaved firing order, one firing every 2.304 us, 16 firings and a
// recharge in a 55.296 us cycle, the head turning at 5-20 Hz (10 Hz: 0.2 deg per cycle); each
// return with its own firing time (a moving rig deskews with it). Lidar frame as Velodyne's:
// x right, y forward, z up; azimuth clockwise from +y seen from above.
// Each laser's footprint (3.0 x 1.5 mrad, the datasheet's divergence) is sampled by a centre
// ray and four rays at its edges; their hits group into returns by distance, and the mode keeps
// the strongest, the last, or both (dual). Range noise grows with range and incidence; the
// intensity is the VLP-16's calibrated reflectivity (0-100 for diffuse targets) from the
// surface's near-infrared reflectance (the material's SWIR reflectance) and the incidence.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "core/geometry/pose.h"
#include "core/rig/measurements.h"
#include "core/rig/vlp16.h"
#include "sim/embree_scene.h"

namespace panoptes::sim {

using ReturnMode = rig::LidarReturnMode;

struct Vlp16Model {
  double rotation_hz = 10;              // 5..20 (datasheet)
  double range_min_m = 0.5, range_max_m = 100;
  // 1 sigma at normal incidence and short range (datasheet: +-3 cm "typical accuracy"); grows as
  // sigma0 (1 + range / range_max_m) / cos(incidence).
  double range_sigma_m = 0.015;
  double max_incidence_deg = 85;        // no return at more grazing incidence
  double divergence_h_rad = 3.0e-3, divergence_v_rad = 1.5e-3;  // 0 = one ray per firing
  double return_separation_m = 1.0;     // hits closer than this are one return
  ReturnMode mode = ReturnMode::kStrongest;

  bool IsValid(std::string* why) const;
};

using rig::kVlp16CyclePeriodUs;
using rig::kVlp16ElevationDeg;
using rig::kVlp16FiringPeriodUs;
using rig::Vlp16Ring;

// One revolution starting at t0_ns with the lidar at T_world_lidar (a still rig). `seed` and
// `scan_index` key the noise (counter-based).
rig::LidarScan SimulateVlp16Scan(const EmbreeScene& scene, const geometry::Pose& T_world_lidar, const Vlp16Model& model,
                                 uint64_t seed, uint64_t scan_index, int64_t t0_ns, const std::string& sensor);
// The same from a moving sensor: each firing cycle (55.296 us) cast from T_world_lidar_at(its
// time), its points in the lidar's frame at that time (as a real revolution from a moving rig).
rig::LidarScan SimulateVlp16Scan(const EmbreeScene& scene, const std::function<geometry::Pose(int64_t t_ns)>& T_world_lidar_at,
                                 const Vlp16Model& model, uint64_t seed, uint64_t scan_index, int64_t t0_ns, const std::string& sensor);

}  // namespace panoptes::sim
