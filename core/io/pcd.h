// Lidar scans as PCD files (PCL's Point Cloud Data, v0.7, DATA binary) that PCL, Open3D and
// CloudCompare open: fields x y z intensity (float32, metres, 0-255), ring (uint16, laser
// index bottom to top), t (float64, seconds since the scan's start). The scan's start on the
// rig clock and its sensor are kept in a leading comment line
//   # panoptes scan t0_ns=<int64> sensor=<name>
// which PCL skips. Reading is strict: a header that is not exactly this layout, a truncated
// body or a non-finite coordinate is an InputError naming the file and what was wrong.
#pragma once

#include <string>

#include "core/rig/measurements.h"

namespace panoptes::io {

void WritePcd(const std::string& path, const rig::LidarScan& scan);
rig::LidarScan ReadPcd(const std::string& path);

// The same scan as CSV for spreadsheets and scripts (write only): the PCD's comment line, then
// `x_m,y_m,z_m,intensity,ring,t_s` and one row per point (coordinates to float precision, t to
// the nanosecond).
void WriteScanCsv(const std::string& path, const rig::LidarScan& scan);

}  // namespace panoptes::io
