#include "core/pano/replay.h"

#include "core/common/error.h"
#include "core/io/dataset_source.h"

namespace panoptes::pano {
namespace {

// The sensors the ROI path reads from the sequence: the rig's cameras it records, its IMU and
// the range sensor `range` names (each checked to have a record).
std::set<std::string> Streams(const io::DatasetReader& d, const rig::Rig& rig, const ReplayOptions& o) {
  PANOPTES_INPUT_CHECK(d.description().Find(o.sequence), d.dir() + "/dataset.yaml", "has no sequence '" << o.sequence << "'");
  const auto sensors = d.Sensors(o.sequence);
  const std::string where = d.dir() + "/" + o.sequence, &ref = d.description().reference;
  std::set<std::string> out;
  for (const rig::Sensor* c : rig.Cameras())
    if (sensors.count(c->name)) out.insert(c->name);
  PANOPTES_INPUT_CHECK(!out.empty(), where, "records none of the rig's cameras");
  PANOPTES_INPUT_CHECK(out.count(ref), where, "has no frames of the reference camera " << ref << " (or the rig lacks it)");
  const rig::Sensor* imu = FirstOfKind(rig, rig::SensorKind::kImu);
  PANOPTES_INPUT_CHECK(imu, "rig", "has no IMU (the horizon needs its attitude)");
  PANOPTES_INPUT_CHECK(sensors.count(imu->name), where, "has no record of the rig's IMU " << imu->name);
  out.insert(imu->name);
  const auto range = o.pipeline.range;
  if (range != RangeSource::kNone) {
    const bool lidar = range == RangeSource::kLidar;
    const rig::Sensor* r = FirstOfKind(rig, lidar ? rig::SensorKind::kLidar : rig::SensorKind::kRangefinder);
    PANOPTES_INPUT_CHECK(r, "rig", (lidar ? "has no lidar (--range lidar)" : "has no rangefinder (--range lrf)"));
    PANOPTES_INPUT_CHECK(sensors.count(r->name), where, (lidar ? "has no scans of the lidar " : "has no readings of the rangefinder ") << r->name);
    out.insert(r->name);
  }
  return out;
}

}  // namespace

std::vector<int64_t> ReferenceFrameTimes(const io::DatasetReader& d, const rig::Rig& rig, const ReplayOptions& o) {
  Streams(d, rig, o);
  const std::string& ref = d.description().reference;
  const int64_t offset = rig.Get(ref, "rig").time_offset_ns;
  std::vector<int64_t> times;
  for (const auto& f : d.Frames(o.sequence, ref)) times.push_back(f.t_ns + offset);
  PANOPTES_INPUT_CHECK(!times.empty(), d.dir() + "/" + o.sequence, "has no frames of the reference camera " << ref);
  return times;
}

RegistrationMonitor ReplayDataset(const io::DatasetReader& d, const rig::Rig& rig, const ReplayOptions& o, const std::function<void(RoiFrame&&)>& sink) {
  io::DatasetSourceOptions so;
  so.sensors = Streams(d, rig, o);
  const auto sensors = d.Sensors(o.sequence);
  RoiPipelineOptions p = o.pipeline;
  p.gravity_mps2 = d.description().gravity_mps2;
  const rig::Sensor* imu = FirstOfKind(rig, rig::SensorKind::kImu);  // checked by Streams
  p.imu_source = d.SensorDir(o.sequence, imu->name) + "/data.csv";
  p.imu_rate_hz = sensors.at(imu->name).rate_hz > 0 ? sensors.at(imu->name).rate_hz : 100;
  if (const rig::Sensor* lidar = FirstOfKind(rig, rig::SensorKind::kLidar); lidar && sensors.count(lidar->name) && sensors.at(lidar->name).rate_hz > 0)
    p.lidar_rate_hz = sensors.at(lidar->name).rate_hz;
  if (o.pipeline.wanted) {  // read only the frames and revolutions a wanted frame can use
    const auto times = ReferenceFrameTimes(d, rig, o);
    std::vector<int64_t> wanted;
    for (int64_t t : times)
      if (o.pipeline.wanted(t)) wanted.push_back(t);
    const int64_t reach = std::max(int64_t(o.pipeline.sync_ms * 1e6), int64_t(1e9 / p.lidar_rate_hz)) + 1;
    so.read_file = [wanted, reach](const std::string&, int64_t t) {
      const auto it = std::lower_bound(wanted.begin(), wanted.end(), t - reach);
      return it != wanted.end() && *it <= t + reach;
    };
  }
  io::DatasetSource source(d, o.sequence, &rig, so);
  RoiPipeline pipeline(rig, d.description().reference, p);
  while (auto m = source.Next()) {
    std::vector<RoiFrame> done;
    try {
      done = pipeline.Feed(*m);
    } catch (const InputError& e) {  // about the frame just read ("<camera> frame at ..."): name its file
      if (std::holds_alternative<rig::ImageFrame>(m->data) && e.source().rfind(m->sensor + " frame at ", 0) == 0) throw InputError(source.last_file(), e.what());
      throw;
    }
    for (auto& f : done) sink(std::move(f));
  }
  for (auto& f : pipeline.Finish()) sink(std::move(f));
  return pipeline.monitor();
}

}  // namespace panoptes::pano
