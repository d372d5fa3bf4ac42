// A recorded dataset sequence as a rig::MeasurementSource: every stream of the sequence (frames,
// IMU samples, lidar revolutions, range readings) merged into one stream in rig-time order, each
// frame or scan read from its file as it is reached. Replayed as fast as possible or at the
// recorded pace (scaled by `speed`).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include "core/io/dataset.h"
#include "core/rig/band.h"
#include "core/rig/rig.h"
#include "core/rig/source.h"

namespace panoptes::io {

struct DatasetSourceOptions {
  std::set<std::string> sensors;  // only these (empty: every sensor of the sequence but targets)
  bool recorded_pace = false;     // sleep so that measurements come at their recorded spacing
  double speed = 1;               // with recorded_pace: 2 = twice as fast
  // Frames and revolutions for which this is false are passed over unread (null: all are read).
  std::function<bool(const std::string& sensor, int64_t rig_ns)> read_file;
  bool IsValid(std::string* why) const;
};

class DatasetSource : public rig::MeasurementSource {
 public:
  // `rig` (may be null: offsets 0) gives each sensor's time_offset_ns, applied to every
  // timestamp of that sensor. `dataset` and `rig` must outlive the source. Reads every data.csv
  // of the sequence up front (InputError naming the file and line).
  DatasetSource(const DatasetReader& dataset, const std::string& sequence, const rig::Rig* rig, DatasetSourceOptions options = {});
  std::optional<rig::Measurement> Next() override;
  // The file the last frame or revolution came from (empty before the first): what an error
  // about that measurement names.
  const std::string& last_file() const { return last_file_; }

 private:
  struct Stream {
    std::string sensor;
    SensorYaml info;
    int64_t offset_ns = 0;
    rig::Band band = rig::Band::kVis;        // cameras
    std::vector<StreamFile> files;           // cameras and lidars
    std::vector<rig::ImuSample> imu;
    std::vector<rig::RangeReading> ranges;
    size_t next = 0;
    size_t size() const { return files.size() + imu.size() + ranges.size(); }
    int64_t TimeAt(size_t i) const;          // the sensor's own time of item i
  };
  struct Head {
    int64_t rig_ns;
    size_t stream;
    bool operator>(const Head& o) const { return rig_ns != o.rig_ns ? rig_ns > o.rig_ns : stream > o.stream; }
  };
  void Push(size_t stream);
  DatasetSourceOptions o_;
  std::vector<Stream> streams_;
  std::priority_queue<Head, std::vector<Head>, std::greater<Head>> heads_;
  std::optional<int64_t> first_rig_ns_;
  std::chrono::steady_clock::time_point start_;
  std::string last_file_;
};

}  // namespace panoptes::io
