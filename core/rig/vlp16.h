// The Velodyne VLP-16's geometry and timing (datasheet; user manual 63-9243 Rev. E), in one
// place for the simulator (sim/lidar.h) and the packet codec (core/io/vlp16_pcap.h).
#pragma once

#include <array>

namespace panoptes::rig {

// One firing every 2.304 us; 16 firings and a recharge make a 55.296 us sequence.
constexpr double kVlp16FiringPeriodUs = 2.304, kVlp16CyclePeriodUs = 55.296;
// Laser elevations in firing order (laser id 0..15), degrees.
constexpr std::array<double, 16> kVlp16ElevationDeg = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
// Ring (bottom to top) of laser id k: ids 0, 2, ..., 14 hold -15..-1 deg, ids 1, 3, ..., 15 hold 1..15.
constexpr int Vlp16Ring(int laser_id) { return laser_id % 2 == 0 ? laser_id / 2 : 8 + laser_id / 2; }

}  // namespace panoptes::rig
