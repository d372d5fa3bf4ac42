// The time-ordered measurement stream that every source gives alike (issue 19; OpenVINS's
// feed_measurement_* with its simulator and ROS-bag reader as siblings): a recorded dataset
// (io::DatasetSource), the simulator and the device drivers. Each measurement carries three
// times: the device's own (-1 where it has none or the recording kept none), the host's receive
// time (-1 likewise) and the rig time the stream is ordered by: the device time mapped to the
// host's clock (rig::ClockSync), or the host time less the sensor's latency, plus the rig file's
// time_offset_ns (rig::Sensor: sensor clock + offset = rig clock). The offset is applied here,
// where a measurement enters, and nowhere downstream; the payload's own t_ns is the rig time.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "core/rig/measurements.h"

namespace panoptes::rig {

struct Stamp {
  int64_t device_ns = -1;
  int64_t host_ns = -1;
  int64_t rig_ns = 0;
};

using Payload = std::variant<ImageFrame, ImuSample, LidarScan, RangeReading>;

struct Measurement {
  std::string sensor;  // the rig file's name
  Stamp stamp;
  Payload data;
};

class MeasurementSource {
 public:
  virtual ~MeasurementSource() = default;
  // The next measurement, in rig-time order across sensors; nullopt at the end of the stream.
  // Errors in the underlying data are InputErrors naming the file or device.
  virtual std::optional<Measurement> Next() = 0;
};

}  // namespace panoptes::rig
