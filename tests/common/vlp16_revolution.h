// A synthetic VLP-16 revolution for the packet, listener and emulator tests: 10 Hz, every firing
// on the sensor's 55.296 / 2.304 us grid from t0_ns, ranges 2-30 m varying with azimuth and
// laser, one firing in seven without a return, intensities 0..100.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/rig/measurements.h"
#include "core/rig/vlp16.h"

namespace panoptes::testing {

inline rig::LidarScan SyntheticVlp16Revolution(int64_t t0_ns, const std::string& sensor = "lidar0") {
  rig::LidarScan s;
  s.t_ns = t0_ns;
  s.sensor = sensor;
  const int seqs = int(1e6 / (10 * rig::kVlp16CyclePeriodUs));
  for (int c = 0; c < seqs; ++c)
    for (int k = 0; k < 16; ++k) {
      if ((c * 16 + k) % 7 == 3) continue;
      const double t_us = c * rig::kVlp16CyclePeriodUs + k * rig::kVlp16FiringPeriodUs;
      const double az = 2 * M_PI * 10 * t_us * 1e-6, el = rig::kVlp16ElevationDeg[k] * M_PI / 180;
      const double r = 2 + 28 * (0.5 + 0.5 * std::sin(3 * az + k));
      rig::LidarPoint p;
      p.xyz = Eigen::Vector3f(float(r * std::cos(el) * std::sin(az)), float(r * std::cos(el) * std::cos(az)), float(r * std::sin(el)));
      p.intensity = float((c + k) % 101);
      p.ring = uint16_t(rig::Vlp16Ring(k));
      p.t_ns = t0_ns + std::llround(t_us * 1e3);
      s.points.push_back(p);
    }
  return s;
}

}  // namespace panoptes::testing
