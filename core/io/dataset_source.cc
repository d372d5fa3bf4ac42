#include "core/io/dataset_source.h"

#include <thread>

#include "core/common/error.h"
#include "core/io/images.h"
#include "core/io/pcd.h"

namespace panoptes::io {

bool DatasetSourceOptions::IsValid(std::string* why) const {
  if (!(speed >= 1e-3) || speed > 1e6) return *why = "speed must be in [0.001, 1e6]", false;
  return true;
}

int64_t DatasetSource::Stream::TimeAt(size_t i) const {
  if (!files.empty()) return files[i].t_ns;
  if (!imu.empty()) return imu[i].t_ns;
  return ranges[i].t_ns;
}

DatasetSource::DatasetSource(const DatasetReader& d, const std::string& sequence, const rig::Rig* rig, DatasetSourceOptions options)
    : o_(std::move(options)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), "dataset source options", why);
  PANOPTES_INPUT_CHECK(d.description().Find(sequence), d.dir() + "/dataset.yaml", "has no sequence '" << sequence << "'");
  const auto sensors = d.Sensors(sequence);
  for (const auto& name : o_.sensors)
    PANOPTES_INPUT_CHECK(sensors.count(name), d.dir() + "/" + sequence, "has no sensor " << name);
  for (const auto& [name, info] : sensors) {
    if (info.type == SensorType::kTarget || (!o_.sensors.empty() && !o_.sensors.count(name))) continue;
    Stream s;
    s.sensor = name;
    s.info = info;
    if (rig)
      if (const auto* r = rig->Find(name)) s.offset_ns = r->time_offset_ns;
    if (info.type == SensorType::kCamera) s.band = rig::BandFromName(info.band, d.SensorDir(sequence, name) + "/sensor.yaml");
    if (info.type == SensorType::kCamera || info.type == SensorType::kLidar) s.files = d.Frames(sequence, name);
    if (info.type == SensorType::kImu) s.imu = d.Imu(sequence, name);
    if (info.type == SensorType::kRangefinder) s.ranges = d.Ranges(sequence, name);
    streams_.push_back(std::move(s));
  }
  for (size_t i = 0; i < streams_.size(); ++i) Push(i);
}

void DatasetSource::Push(size_t i) {
  const Stream& s = streams_[i];
  if (s.next < s.size()) heads_.push({s.TimeAt(s.next) + s.offset_ns, i});
}

std::optional<rig::Measurement> DatasetSource::Next() {
  Head h;
  size_t k = 0;
  for (;;) {
    if (heads_.empty()) return std::nullopt;
    h = heads_.top();
    heads_.pop();
    k = streams_[h.stream].next++;
    Push(h.stream);
    const Stream& s = streams_[h.stream];
    if (s.files.empty() || !o_.read_file || o_.read_file(s.sensor, h.rig_ns)) break;
  }
  Stream& s = streams_[h.stream];
  if (!s.files.empty()) last_file_ = s.files[k].path;
  if (o_.recorded_pace) {
    if (!first_rig_ns_) first_rig_ns_ = h.rig_ns, start_ = std::chrono::steady_clock::now();
    std::this_thread::sleep_until(start_ + std::chrono::nanoseconds(int64_t(double(h.rig_ns - *first_rig_ns_) / o_.speed)));
  }
  rig::Measurement m;
  m.sensor = s.sensor;
  m.stamp.rig_ns = h.rig_ns;
  if (s.info.type == SensorType::kCamera) {
    const auto& f = s.files[k];
    rig::ImageFrame frame;
    frame.t_ns = h.rig_ns;
    frame.sensor = s.sensor;
    frame.meta = f.meta;
    frame.image = ReadCameraFrame(f.path, s.sensor, s.band, s.info.width, s.info.height);
    m.stamp.device_ns = f.meta.device_t_ns;
    m.stamp.host_ns = f.meta.host_t_ns;
    m.data = std::move(frame);
  } else if (s.info.type == SensorType::kLidar) {
    rig::LidarScan scan = ReadPcd(s.files[k].path);
    scan.sensor = s.sensor;
    for (auto& p : scan.points) p.t_ns += s.offset_ns;
    scan.t_ns = h.rig_ns;
    m.data = std::move(scan);
  } else if (s.info.type == SensorType::kImu) {
    rig::ImuSample x = s.imu[k];
    x.t_ns = h.rig_ns;
    m.data = x;
  } else {
    rig::RangeReading r = s.ranges[k];
    r.t_ns = h.rig_ns;
    r.sensor = s.sensor;
    m.data = r;
  }
  return m;
}

}  // namespace panoptes::io
