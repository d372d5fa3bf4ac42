#include "core/pano/replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"
#include "core/io/dataset_source.h"
#include "core/io/images.h"
#include "core/io/pcd.h"

namespace panoptes::pano {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A sensor's listed files on the rig clock (rig::Sensor: sensor clock + time_offset_ns), the
// offset applied here, where its timestamps enter (core/rig/source.h).
std::vector<io::StreamFile> InRigTime(std::vector<io::StreamFile> files, const rig::Sensor& sensor) {
  for (auto& f : files) f.t_ns += sensor.time_offset_ns;
  return files;
}

// The entry of `files` nearest t_ns, if within tol_ns.
const io::StreamFile* Nearest(const std::vector<io::StreamFile>& files, int64_t t_ns, int64_t tol_ns) {
  auto it = std::lower_bound(files.begin(), files.end(), t_ns, [](const io::StreamFile& f, int64_t t) { return f.t_ns < t; });
  const io::StreamFile* best = nullptr;
  for (auto c : {it, it == files.begin() ? it : it - 1})
    if (c != files.end() && std::llabs(c->t_ns - t_ns) <= tol_ns && (!best || std::llabs(c->t_ns - t_ns) < std::llabs(best->t_ns - t_ns)))
      best = &*c;
  return best;
}

const rig::Sensor* OnlyOfKind(const rig::Rig& rig, rig::SensorKind kind) {
  for (const auto& s : rig.sensors)
    if (s.kind == kind) return &s;
  return nullptr;
}

}  // namespace

bool ParseRangeSource(const std::string& name, RangeSource* source) {
  if (name == "lidar") *source = RangeSource::kLidar;
  else if (name == "lrf") *source = RangeSource::kRangefinder;
  else if (name == "none") *source = RangeSource::kNone;
  else return false;
  return true;
}

bool ReplayOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (sequence.empty()) os << "the sequence name is empty";
  else if (!roi.IsValid(why)) return false;
  else if (!(max_edge_deg > 0 && max_edge_deg <= 180)) os << "max_edge_deg must be within (0, 180]";
  else if (!(sync_ms > 0 && sync_ms < 1000)) os << "sync must be within (0, 1000) ms";
  else if (!(rest_s > 0 && rest_s < 600)) os << "rest must be within (0, 600) s";
  else if (blend_bands < 0 || blend_bands > 12) os << "blend bands must be within 0..12";
  else if (!registration.IsValid(why)) return false;
  else return true;
  *why = os.str();
  return false;
}

DatasetReplay::DatasetReplay(const io::DatasetReader& d, rig::Rig rig, ReplayOptions o) : d_(d), rig_(std::move(rig)), o_(std::move(o)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), "pano options", why);
  PANOPTES_INPUT_CHECK(d.description().Find(o_.sequence), d.dir() + "/dataset.yaml", "has no sequence '" << o_.sequence << "'");
  const auto sensors = d.Sensors(o_.sequence);
  const std::string& ref = d.description().reference;
  const std::string where = d.dir() + "/" + o_.sequence;
  for (const rig::Sensor* c : rig_.Cameras()) {
    if (!sensors.count(c->name)) continue;
    PANOPTES_INPUT_CHECK(c->intrinsics, "rig", "camera " << c->name << " has no intrinsics");
    cameras_.push_back({c, InRigTime(d.Frames(o_.sequence, c->name), *c)});
  }
  PANOPTES_INPUT_CHECK(!cameras_.empty(), where, "records none of the rig's cameras");
  PANOPTES_INPUT_CHECK(sensors.count(ref) && rig_.Find(ref), where, "has no frames of the reference camera " << ref << " (or the rig lacks it)");
  for (const auto& c : cameras_)  // the reference's frames, as listed above (data.csv read once)
    if (c.sensor->name == ref)
      for (const auto& f : c.frames) times_.push_back(f.t_ns);
  PANOPTES_INPUT_CHECK(!times_.empty(), where, "has no frames of the reference camera " << ref);

  // The attitude filter over the whole IMU record, from its rest.
  imu_ = OnlyOfKind(rig_, rig::SensorKind::kImu);
  PANOPTES_INPUT_CHECK(imu_, "rig", "has no IMU (the horizon needs its attitude)");
  PANOPTES_INPUT_CHECK(sensors.count(imu_->name), where, "has no record of the rig's IMU " << imu_->name);
  PANOPTES_INPUT_CHECK(!o_.accel_calibration || o_.accel_gravity > 0, "pano options", "the accelerometer calibration's gravity must be > 0");
  const double to_mps2 = d.description().gravity_mps2 / o_.accel_gravity;
  attitude_.emplace(o_.rest_s, d.description().gravity_mps2, d.SensorDir(o_.sequence, imu_->name) + "/data.csv");
  io::DatasetSourceOptions imu_only;
  imu_only.sensors = {imu_->name};
  io::DatasetSource imu_stream(d, o_.sequence, &rig_, imu_only);  // the IMU as a live rig's filter sees it
  while (auto m = imu_stream.Next()) {
    auto s = std::get<rig::ImuSample>(m->data);
    if (o_.accel_calibration) s.accel = o_.accel_calibration->Apply(s.accel) * to_mps2;  // into m/s^2 (the dataset's gravity)
    attitude_->Feed(s);
  }
  attitude_->Finish();
  const double rate = sensors.at(imu_->name).rate_hz;
  attitude_gap_ns_ = int64_t(2e9 / (rate > 0 ? rate : 100));  // two sample periods

  if (o_.range == RangeSource::kLidar) {
    range_sensor_ = OnlyOfKind(rig_, rig::SensorKind::kLidar);
    PANOPTES_INPUT_CHECK(range_sensor_, "rig", "has no lidar (--range lidar)");
    PANOPTES_INPUT_CHECK(sensors.count(range_sensor_->name), where, "has no scans of the lidar " << range_sensor_->name);
    scans_ = InRigTime(d.Frames(o_.sequence, range_sensor_->name), *range_sensor_);
    if (sensors.at(range_sensor_->name).rate_hz > 0) lidar_rate_hz_ = sensors.at(range_sensor_->name).rate_hz;
  } else if (o_.range == RangeSource::kRangefinder) {
    range_sensor_ = OnlyOfKind(rig_, rig::SensorKind::kRangefinder);
    PANOPTES_INPUT_CHECK(range_sensor_, "rig", "has no rangefinder (--range lrf)");
    PANOPTES_INPUT_CHECK(sensors.count(range_sensor_->name), where, "has no readings of the rangefinder " << range_sensor_->name);
    ranges_ = d.Ranges(o_.sequence, range_sensor_->name);
    for (auto& r : ranges_) r.t_ns += range_sensor_->time_offset_ns;
  }
}

ReplayFrame DatasetReplay::Render(int64_t t) const {
  const auto t_start = std::chrono::steady_clock::now();
  const int64_t sync = int64_t(o_.sync_ms * 1e6);
  ReplayFrame out;
  out.t_ns = t;
  auto& info = out.info;
  info["t_ns"] = t;
  info["warnings"] = nlohmann::json::array();

  // Horizon (METHOD.md 7 step 1).
  const auto q_world_imu = attitude_->At(t, attitude_gap_ns_);
  PANOPTES_INPUT_CHECK(q_world_imu, d_.SensorDir(o_.sequence, imu_->name) + "/data.csv",
                       "has no samples within 2 periods around the frame at " << t << " ns");
  const Eigen::Matrix3d R_world_imu = q_world_imu->toRotationMatrix();
  const Eigen::Matrix3d R_ref_H = HorizonToReference(R_world_imu, imu_->T_rig_sensor.linear());
  const Eigen::Vector2d rp = imu::LevelFromGravity(R_world_imu.transpose() * Eigen::Vector3d::UnitZ());
  info["imu_roll_deg"] = rp.x() / kDeg;
  info["imu_pitch_deg"] = rp.y() / kDeg;
  const Eigen::Vector3d up_ref = R_ref_H * Eigen::Vector3d(0, -1, 0);  // H's y is down
  info["up_ref"] = {up_ref.x(), up_ref.y(), up_ref.z()};

  // Range points in H.
  std::vector<Eigen::Vector3d> points_H;
  if (o_.range == RangeSource::kLidar) {
    // The revolution that contains the frame (its start within one period before it).
    const int64_t period = int64_t(1e9 / lidar_rate_hz_);
    const io::StreamFile* scan = nullptr;
    for (const auto& f : scans_)
      if (f.t_ns <= t && t - f.t_ns <= period) scan = &f;
    if (scan) {
      for (const auto& p : io::ReadPcd(scan->path).points)
        points_H.push_back(R_ref_H.transpose() * (range_sensor_->T_rig_sensor * p.xyz.cast<double>()));
      info["lidar_scan_t_ns"] = scan->t_ns;
    } else {
      info["lidar_scan_t_ns"] = nullptr;
      info["warnings"].push_back("no lidar revolution contains the frame: depth at the fallback");
    }
  } else if (o_.range == RangeSource::kRangefinder) {
    for (const auto& r : ranges_)
      if (r.valid && std::llabs(r.t_ns - t) <= sync)
        points_H.push_back(R_ref_H.transpose() * (range_sensor_->T_rig_sensor * Eigen::Vector3d(0, 0, r.range_m)));
  }
  info["range_points"] = points_H.size();

  // Each camera's frame within the sync tolerance.
  std::vector<RoiSource> sources;
  const io::StreamFile* first_vis = nullptr;
  cv::Mat first_vis_image;
  nlohmann::json missing = nlohmann::json::array();
  for (const auto& c : cameras_) {
    const io::StreamFile* f = Nearest(c.frames, t, sync);
    if (!f) {
      missing.push_back(c.sensor->name);
      continue;
    }
    const auto& K = *c.sensor->intrinsics;
    cv::Mat image = io::ReadCameraFrame(f->path, c.sensor->name, c.sensor->band.value_or(rig::Band::kVis), K.width, K.height);
    // The visible layers are blended pixel by pixel: their frames must agree in channels and depth.
    if (c.sensor->band == rig::Band::kVis) {
      if (!first_vis) first_vis = f, first_vis_image = image;
      PANOPTES_INPUT_CHECK(image.type() == first_vis_image.type(), f->path,
                           "is " << io::DescribePixels(image) << " but " << first_vis->path << " is " << io::DescribePixels(first_vis_image)
                                 << ": the visible cameras' frames must share channels and bit depth to be blended");
    }
    sources.push_back({c.sensor->name, K, c.sensor->T_rig_sensor.inverse(), image});
  }
  info["cameras_missing"] = missing;
  const cv::Mat depth = RoiDepth(o_.roi, points_H, o_.depth, kNoRangeDepthM, o_.max_edge_deg);
  out.layers = RenderRoiLayers(o_.roi, R_ref_H, depth, sources);

  // Fusion: the visible layers blended; the first LWIR layer.
  std::vector<const RoiLayer*> vis;
  const RoiLayer* lwir = nullptr;
  for (const auto& L : out.layers) {
    const auto band = rig_.Get(L.name, "rig").band;
    if (band == rig::Band::kVis) vis.push_back(&L);
    else if (band == rig::Band::kLwir && !lwir) lwir = &L;
  }
  cv::Mat vis_img, vis_cov;
  if (!vis.empty()) vis_img = o_.blend_bands > 0 ? BlendLayersMultiBand(vis, o_.blend_bands, &vis_cov) : BlendLayers(vis, &vis_cov);
  FusionMode mode = o_.fusion;
  if (mode != FusionMode::kVisible && !lwir) mode = FusionMode::kVisible, info["warnings"].push_back("no LWIR layer in the ROI: visible only");
  if (mode != FusionMode::kColormap && vis.empty()) mode = FusionMode::kColormap, info["warnings"].push_back("no visible layer in the ROI: LWIR only");
  PANOPTES_INPUT_CHECK(!vis.empty() || lwir, d_.dir(), "no camera sees the ROI at " << t << " ns");
  out.fused = Fuse(vis_img, vis_cov, lwir ? lwir->image : cv::Mat(), lwir ? lwir->valid : cv::Mat(), mode);
  info["fusion"] = FusionModeName(mode);

  // The image-based registration estimate for every pair of layers that overlap.
  nlohmann::json pairs = nlohmann::json::array();
  for (size_t i = 0; i < out.layers.size(); ++i)
    for (size_t k = i + 1; k < out.layers.size(); ++k) {
      if (cv::countNonZero(out.layers[i].valid & out.layers[k].valid) == 0) continue;
      const auto reg = EstimatePairRegistration(o_.roi, out.layers[i], out.layers[k], o_.registration);
      nlohmann::json j = {{"a", reg.a}, {"b", reg.b}, {"tiles_in_overlap", reg.tiles_in_overlap}, {"tiles", reg.tiles.size()}};
      auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
      auto vec = [](const std::optional<cv::Point2d>& v) { return v ? nlohmann::json({v->x, v->y}) : nlohmann::json(nullptr); };
      j["tile_arcmin_median"] = opt(reg.tile_arcmin_median);
      j["tile_arcmin_p95"] = opt(reg.tile_arcmin_p95);
      j["consistent_shift_px"] = vec(reg.consistent_shift_px);
      j["consistent_shift_std_px"] = vec(reg.consistent_shift_std_px);
      j["consistent_arcmin"] = opt(reg.consistent_arcmin);
      if (!reg.consistent_arcmin) j["why_null"] = reg.why_null;
      pairs.push_back(j);
    }
  info["image_registration"] = pairs;
  info["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace panoptes::pano
