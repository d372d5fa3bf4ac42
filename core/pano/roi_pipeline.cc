#include "core/pano/roi_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include <sys/resource.h>
#include <unistd.h>

#include "core/common/error.h"
#include "core/io/images.h"
#include "core/common/units.h"
#include "core/common/statistics.h"

namespace panoptes::pano {
namespace {

// Bounds: about 8 s of frames at 30 Hz for a replay (frames wait while the filter is still in
// its rest), 1 s for a live view (it renders only the newest); revolutions as many as frames.
constexpr size_t kMaxFramesReplay = 256, kMaxFramesLive = 32, kMaxScans = 64;

// The frame of `frames` nearest t_ns, if within tol_ns.
const rig::ImageFrame* Nearest(const std::deque<rig::ImageFrame>& frames, int64_t t_ns, int64_t tol_ns) {
  const rig::ImageFrame* best = nullptr;
  for (const auto& f : frames)
    if (std::llabs(f.t_ns - t_ns) <= tol_ns && (!best || std::llabs(f.t_ns - t_ns) < std::llabs(best->t_ns - t_ns))) best = &f;
  return best;
}

nlohmann::json RegistrationJson(const PairRegistration& reg) {
  nlohmann::json j = {{"a", reg.a}, {"b", reg.b}, {"tiles_in_overlap", reg.tiles_in_overlap}, {"tiles", reg.tiles.size()}};
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  auto vec = [](const std::optional<cv::Point2d>& v) { return v ? nlohmann::json({v->x, v->y}) : nlohmann::json(nullptr); };
  j["tile_arcmin_median"] = opt(reg.tile_arcmin_median);
  j["tile_arcmin_p95"] = opt(reg.tile_arcmin_p95);
  j["consistent_shift_px"] = vec(reg.consistent_shift_px);
  j["consistent_shift_std_px"] = vec(reg.consistent_shift_std_px);
  j["consistent_arcmin"] = opt(reg.consistent_arcmin);
  if (!reg.consistent_arcmin) j["why_null"] = reg.why_null;
  return j;
}

}  // namespace

bool ParseRangeSource(const std::string& name, RangeSource* source) {
  if (name == "lidar") *source = RangeSource::kLidar;
  else if (name == "lrf") *source = RangeSource::kRangefinder;
  else if (name == "none") *source = RangeSource::kNone;
  else return false;
  return true;
}

const rig::Sensor* FirstOfKind(const rig::Rig& rig, rig::SensorKind kind) {
  for (const auto& s : rig.sensors)
    if (s.kind == kind) return &s;
  return nullptr;
}

const char* RangeSourceName(RangeSource source) {
  return source == RangeSource::kLidar ? "lidar" : source == RangeSource::kRangefinder ? "lrf" : "none";
}

bool RoiPipelineOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!roi.IsValid(why)) return false;
  else if (!(max_edge_deg > 0 && max_edge_deg <= 180)) os << "max_edge_deg must be within (0, 180]";
  else if (!(sync_ms > 0 && sync_ms < 1000)) os << "sync must be within (0, 1000) ms";
  else if (!(rest_s > 0 && rest_s < 600)) os << "rest must be within (0, 600) s";
  else if (!(gravity_mps2 > 0)) os << "gravity must be > 0";
  else if (!(imu_rate_hz >= 0 && imu_rate_hz <= 1e5)) os << "the IMU rate must be within 0..1e5 Hz (0: from the samples)";
  else if (!(lidar_rate_hz > 0 && lidar_rate_hz <= 100)) os << "the lidar rate must be within (0, 100] Hz";
  else if (blend_bands < 0 || blend_bands > 12) os << "blend bands must be within 0..12";
  else if (accel_calibration && !(accel_gravity > 0)) os << "the accelerometer calibration's gravity must be > 0";
  else if (registration_every < 1 || registration_every > 100000) os << "registration_every must be within 1..100000";
  else if (!(registration_duty > 0 && registration_duty <= 1)) os << "registration_duty must be within (0, 1]";
  else if (!registration_options.IsValid(why) || !monitor.IsValid(why)) return false;
  else return true;
  *why = os.str();
  return false;
}

const RoiPipelineOptions& RoiPipeline::Checked(const RoiPipelineOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "pano options", why);
  return o;
}

const rig::Sensor& RoiPipeline::TheImu(const rig::Rig& rig) {
  const rig::Sensor* imu = FirstOfKind(rig, rig::SensorKind::kImu);
  PANOPTES_INPUT_CHECK(imu, "rig", "has no IMU (the horizon needs its attitude)");
  return *imu;
}

RoiPipeline::RoiPipeline(rig::Rig rig, std::string reference, RoiPipelineOptions o)
    : rig_(std::move(rig)), reference_(std::move(reference)), o_(Checked(o)), imu_(&TheImu(rig_)),
      attitude_(o_.rest_s, o_.gravity_mps2, o_.imu_source.empty() ? imu_->name : o_.imu_source), monitor_(o_.monitor) {
  bool has_reference = false;
  for (const rig::Sensor* c : rig_.Cameras()) {
    PANOPTES_INPUT_CHECK(c->intrinsics, "rig", "camera " << c->name << " has no intrinsics");
    cameras_.push_back({c, {}});
    has_reference |= c->name == reference_;
  }
  PANOPTES_INPUT_CHECK(has_reference, "rig", "has no reference camera " << reference_);
  if (o_.range == RangeSource::kLidar) {
    range_sensor_ = FirstOfKind(rig_, rig::SensorKind::kLidar);
    PANOPTES_INPUT_CHECK(range_sensor_, "rig", "has no lidar (--range lidar)");
  } else if (o_.range == RangeSource::kRangefinder) {
    range_sensor_ = FirstOfKind(rig_, rig::SensorKind::kRangefinder);
    PANOPTES_INPUT_CHECK(range_sensor_, "rig", "has no rangefinder (--range lrf)");
  }
  if (o_.imu_rate_hz > 0) attitude_gap_ns_ = int64_t(2e9 / o_.imu_rate_hz);  // two sample periods
}

std::vector<RoiFrame> RoiPipeline::Feed(const rig::Measurement& m, bool render) {
  now_ns_ = std::max(now_ns_, m.stamp.rig_ns);
  if (const auto* s = std::get_if<rig::ImuSample>(&m.data); s && m.sensor == imu_->name) {
    rig::ImuSample x = *s;
    if (o_.accel_calibration) x.accel = o_.accel_calibration->Apply(x.accel) * (o_.gravity_mps2 / o_.accel_gravity);
    attitude_.Feed(x);
    if (attitude_gap_ns_ == 0) {  // the rate from the median of the first 16 intervals
      if (last_imu_ns_) imu_intervals_.push_back(x.t_ns - *last_imu_ns_);
      if (imu_intervals_.size() == 16) {
        attitude_gap_ns_ = int64_t(std::llround(2 * Median(imu_intervals_)));
      }
    }
    last_imu_ns_ = x.t_ns;
  } else if (const auto* f = std::get_if<rig::ImageFrame>(&m.data)) {
    auto it = std::find_if(cameras_.begin(), cameras_.end(), [&](const Camera& c) { return c.sensor->name == m.sensor; });
    if (it != cameras_.end()) {
      const auto& K = *it->sensor->intrinsics;
      PANOPTES_INPUT_CHECK(f->image.cols == K.width && f->image.rows == K.height, m.sensor + " frame at " + std::to_string(f->t_ns) + " ns",
                           "is " << f->image.cols << "x" << f->image.rows << " but the rig's intrinsics are " << K.width << "x" << K.height);
      // The visible layers are blended pixel by pixel: their frames must agree in channels and depth.
      if (it->sensor->band == rig::Band::kVis) {
        if (vis_sensor_.empty()) vis_sensor_ = m.sensor, vis_type_ = f->image.type();
        PANOPTES_INPUT_CHECK(f->image.type() == vis_type_, m.sensor + " frame at " + std::to_string(f->t_ns) + " ns",
                             "is " << io::DescribePixels(f->image) << " but " << vis_sensor_ << "'s are " << io::DescribePixels(cv::Mat(1, 1, vis_type_))
                                   << ": the visible cameras' frames must share channels and bit depth to be blended");
      }
      auto& q = it->frames;
      q.push_back(*f);
      const size_t cap = o_.newest_only ? kMaxFramesLive : kMaxFramesReplay;
      if (q.size() > cap) q.pop_front();
      if (m.sensor == reference_) {
        pending_.push_back(f->t_ns);
        if (pending_.size() > cap) pending_.pop_front(), ++passed_over_;
      }
    }
  } else if (const auto* scan = std::get_if<rig::LidarScan>(&m.data)) {
    if (o_.range == RangeSource::kLidar && m.sensor == range_sensor_->name) {
      scans_.push_back(*scan);
      if (scans_.size() > kMaxScans) scans_.pop_front();
    }
  } else if (const auto* r = std::get_if<rig::RangeReading>(&m.data)) {
    if (o_.range == RangeSource::kRangefinder && m.sensor == range_sensor_->name) readings_.push_back(*r);
  }
  if (!render) {
    Prune();
    return {};
  }
  return Ready(false);
}

void RoiPipeline::SetLook(double az_deg, double el_deg) {
  RoiSpec r = o_.roi;
  r.look_az_deg = az_deg, r.look_el_deg = el_deg;
  std::string why;
  PANOPTES_INPUT_CHECK(r.IsValid(&why), "line of sight", why);
  o_.roi = r;
}

std::vector<RoiFrame> RoiPipeline::Finish() {
  attitude_.Finish();
  std::vector<RoiFrame> frames = Ready(true);
  nlohmann::json after = {{"t_ns", -1}, {"image_registration", nlohmann::json::array()}, {"warnings", nlohmann::json::array()}};
  for (const auto& e : FinishedEstimates(true)) TakeEstimate(e, frames.empty() ? &after : &frames.back().info);
  return frames;
}

// ---- The image-based registration -----------------------------------------------------------

// A frame whose estimate the worker makes: its own copies (a driver may reuse its buffers).
struct RegistrationJob {
  RoiSpec roi;
  int64_t t_ns;
  Eigen::Matrix3d R_ref_H;
  cv::Mat depth;
  std::vector<RoiSource> sources;
};

struct RoiPipeline::Background {
  std::mutex m;
  std::condition_variable cv;
  bool busy = false, stop = false;
  std::chrono::steady_clock::time_point next_start;  // the duty cycle's: the last one's end and rest
  std::optional<RegistrationJob> job;
  std::vector<Estimate> done;
  std::exception_ptr error;
  std::thread worker;
};

RoiPipeline::~RoiPipeline() {
  if (!background_) return;
  {
    std::lock_guard<std::mutex> lock(background_->m);
    background_->stop = true;
  }
  background_->cv.notify_all();
  background_->worker.join();
}

RoiPipeline::Estimate RoiPipeline::EstimateRegistration(const RoiSpec& roi, int64_t t, const std::vector<RoiLayer>& layers,
                                                        const RegistrationOptions& o) {
  Estimate e;
  e.t_ns = t;
  std::vector<cv::Mat> feature(layers.size());  // each layer's, made for its first pair
  auto feature_of = [&](size_t i) -> const cv::Mat& {
    if (feature[i].empty()) feature[i] = RegistrationFeature(layers[i].image);
    return feature[i];
  };
  for (size_t i = 0; i < layers.size(); ++i)
    for (size_t k = i + 1; k < layers.size(); ++k)
      if (cv::countNonZero(layers[i].valid & layers[k].valid) > 0)
        e.pairs.push_back(EstimatePairRegistration(roi, layers[i], layers[k], feature_of(i), feature_of(k), o));
  return e;
}

void RoiPipeline::TakeEstimate(const Estimate& e, nlohmann::json* info) {
  const double arcmin_per_px = 1 / o_.roi.fx() / kArcmin;  // at the ROI centre
  ++estimates_;
  for (const auto& reg : e.pairs) {
    nlohmann::json j = RegistrationJson(reg);
    if (o_.registration_in_background) j["t_ns"] = e.t_ns;
    (*info)["image_registration"].push_back(std::move(j));
    if (const auto w = monitor_.Add(e.t_ns, reg, arcmin_per_px)) (*info)["warnings"].push_back(w->message);
  }
}

void RoiPipeline::StartEstimate(int64_t t, const Eigen::Matrix3d& R_ref_H, const std::vector<RoiSource>& sources) {
  if (!background_) {
    auto background = std::make_unique<Background>();
    background->worker = std::thread([b = background.get(), ro = o_.registration_options, rest = 1 / o_.registration_duty - 1] {
      setpriority(PRIO_PROCESS, pid_t(gettid()), 10);  // below the view's threads (best effort: unprivileged may lower only)
      const SerialRoiScope serial;  // the view keeps OpenCV's one parallel region (OpenCV's own calls here still take it briefly)
      std::unique_lock<std::mutex> lock(b->m);
      for (;;) {
        b->cv.wait(lock, [&] { return b->stop || b->job; });
        if (!b->job) return;
        const RegistrationJob job = std::move(*b->job);
        b->job.reset();
        lock.unlock();
        const auto begin = std::chrono::steady_clock::now();
        std::optional<Estimate> e;
        std::exception_ptr error;
        try {
          e = EstimateRegistration(job.roi, job.t_ns, RenderRoiLayers(job.roi, job.R_ref_H, job.depth, job.sources), ro);
        } catch (...) {
          error = std::current_exception();
        }
        const auto end = std::chrono::steady_clock::now();
        lock.lock();
        b->next_start = end + std::chrono::duration_cast<std::chrono::steady_clock::duration>((end - begin) * rest);
        try {
          if (e) b->done.push_back(std::move(*e));
        } catch (...) {
          error = std::current_exception();
        }
        if (error) b->error = error;
        b->busy = false;
        b->cv.notify_all();
      }
    });
    background_ = std::move(background);  // only with its thread running (the destructor joins it)
  }
  std::lock_guard<std::mutex> lock(background_->m);
  if (background_->busy || std::chrono::steady_clock::now() < background_->next_start) {
    ++estimates_passed_over_;
    return;
  }
  RegistrationJob job{o_.roi, t, R_ref_H, depth_.clone(), sources};
  for (auto& s : job.sources) s.image = s.image.clone();
  background_->job = std::move(job);
  background_->busy = true;
  background_->cv.notify_all();
}

std::vector<RoiPipeline::Estimate> RoiPipeline::FinishedEstimates(bool wait) {
  if (!background_) return {};
  std::unique_lock<std::mutex> lock(background_->m);
  if (wait) background_->cv.wait(lock, [&] { return !background_->busy; });
  if (background_->error) std::rethrow_exception(std::exchange(background_->error, nullptr));
  return std::exchange(background_->done, {});
}

// A frame is due once the stream has passed it by the hold (every camera's frame and the IMU
// sample after it are in), its revolution has come (a live lidar delivers it a period after its
// start) and passed its last firing by the hold (the deskew), or a period has gone by without it.
bool RoiPipeline::Due(int64_t t) const {
  if (!attitude_.Started() || attitude_gap_ns_ == 0) return false;
  const int64_t hold = std::max(int64_t(o_.sync_ms * 1e6), attitude_gap_ns_);
  if (now_ns_ <= t + hold) return false;
  if (o_.range != RangeSource::kLidar) return true;
  if (ScanAt(t)) return now_ns_ > ScanEnd(t) + attitude_gap_ns_;
  return now_ns_ > t + int64_t(1e9 / o_.lidar_rate_hz) + hold;
}

std::vector<RoiFrame> RoiPipeline::Ready(bool all) {
  std::vector<RoiFrame> out;
  while (!pending_.empty() && (all || Due(pending_.front()))) {
    const int64_t t = pending_.front();
    pending_.pop_front();
    const bool newer_due = o_.newest_only && !pending_.empty() && (all || Due(pending_.front()));
    // A live view passes over a frame the IMU does not cover (a FIFO gap, the IMU ended first)
    // with a warning; a replay's is an error naming the record.
    const bool no_attitude = o_.newest_only && !attitude_.At(t, attitude_gap_ns_);
    if ((o_.wanted && !o_.wanted(t)) || newer_due || no_attitude) {
      ++passed_over_;
      if (no_attitude && !newer_due) ++without_attitude_;
      continue;
    }
    out.push_back(Render(t));
  }
  Prune();
  return out;
}

// Drops what no frame still to come can use: frames and readings more than the sync tolerance
// before the oldest frame waiting (or the stream's time), attitude samples a second before it.
void RoiPipeline::Prune() {
  const int64_t sync = int64_t(o_.sync_ms * 1e6), period = int64_t(1e9 / o_.lidar_rate_hz);
  const int64_t oldest = pending_.empty() ? now_ns_ : std::min(pending_.front(), now_ns_);
  if (oldest == INT64_MIN) return;
  for (auto& c : cameras_)
    while (!c.frames.empty() && c.frames.front().t_ns < oldest - 2 * sync) c.frames.pop_front();
  while (!readings_.empty() && readings_.front().t_ns < oldest - 2 * sync) readings_.pop_front();
  while (!scans_.empty() && scans_.front().t_ns + period < oldest - 2 * sync) scans_.pop_front();
  attitude_.Forget(oldest - 1'000'000'000);
}

const rig::LidarScan* RoiPipeline::ScanAt(int64_t t) const {
  if (o_.range != RangeSource::kLidar) return nullptr;
  // The revolution that contains the frame (its start within one period before it).
  const int64_t period = int64_t(1e9 / o_.lidar_rate_hz);
  const rig::LidarScan* scan = nullptr;
  for (const auto& s : scans_)
    if (s.t_ns <= t && t - s.t_ns <= period) scan = &s;
  return scan;
}

// The last firing of the revolution that contains t (t where none does): its deskew needs the
// attitude up to there.
int64_t RoiPipeline::ScanEnd(int64_t t) const {
  const rig::LidarScan* scan = ScanAt(t);
  if (!scan) return t;
  int64_t end = t;
  for (const auto& p : scan->points) end = std::max(end, p.t_ns);
  return end;
}

std::vector<Eigen::Vector3d> RoiPipeline::RangePoints(int64_t t, const Eigen::Matrix3d& R_ref_H, nlohmann::json* info) const {
  std::vector<Eigen::Vector3d> points_H;
  if (o_.range == RangeSource::kLidar) {
    const rig::LidarScan* scan = ScanAt(t);
    if (!scan) {
      (*info)["lidar_scan_t_ns"] = nullptr;
      (*info)["warnings"].push_back("no lidar revolution contains the frame: depth at the fallback");
      return points_H;
    }
    (*info)["lidar_scan_t_ns"] = scan->t_ns;
    // Rotational deskew: a point fired at t_p, in the rig at t_p, is R_rig(t)^T R_rig(t_p) x in
    // the rig at t, with R_world_rig = R_world_imu R_imu_rig (the rig's translation within a
    // revolution is not known from the IMU's attitude and is left in).
    const Eigen::Matrix3d R_rig_imu = imu_->T_rig_sensor.linear();
    const auto q_t = attitude_.At(t, attitude_gap_ns_);
    int deskewed = 0;
    for (const auto& p : scan->points) {
      Eigen::Vector3d x = range_sensor_->T_rig_sensor * p.xyz.cast<double>();
      if (o_.deskew && q_t && p.t_ns != t) {
        if (const auto q_p = attitude_.At(p.t_ns, attitude_gap_ns_)) {
          x = R_rig_imu * (q_t->conjugate() * *q_p).toRotationMatrix() * R_rig_imu.transpose() * x;
          ++deskewed;
        }
      }
      points_H.push_back(R_ref_H.transpose() * x);
    }
    (*info)["lidar_points_deskewed"] = deskewed;
  } else if (o_.range == RangeSource::kRangefinder) {
    const int64_t sync = int64_t(o_.sync_ms * 1e6);
    for (const auto& r : readings_)
      if (r.valid && std::llabs(r.t_ns - t) <= sync)
        points_H.push_back(R_ref_H.transpose() * (range_sensor_->T_rig_sensor * Eigen::Vector3d(0, 0, r.range_m)));
  }
  return points_H;
}

RoiFrame RoiPipeline::Render(int64_t t) {
  const auto t_start = std::chrono::steady_clock::now();
  const int64_t sync = int64_t(o_.sync_ms * 1e6);
  RoiFrame out;
  out.t_ns = t;
  auto& info = out.info;
  info["t_ns"] = t;
  info["warnings"] = nlohmann::json::array();

  // Horizon (docs/method.md 7 step 1).
  const auto q_world_imu = attitude_.At(t, attitude_gap_ns_);
  PANOPTES_INPUT_CHECK(q_world_imu, imu_->name, "has no samples within 2 periods around the frame at " << t << " ns");
  const Eigen::Matrix3d R_world_imu = q_world_imu->toRotationMatrix();
  out.R_ref_H = HorizonToReference(R_world_imu, imu_->T_rig_sensor.linear());
  const Eigen::Vector2d rp = imu::LevelFromGravity(R_world_imu.transpose() * Eigen::Vector3d::UnitZ());
  info["imu_roll_deg"] = rp.x() / kDeg;
  info["imu_pitch_deg"] = rp.y() / kDeg;
  const Eigen::Vector3d up_ref = out.R_ref_H * Eigen::Vector3d(0, -1, 0);  // H's y is down
  info["up_ref"] = {up_ref.x(), up_ref.y(), up_ref.z()};

  const std::vector<Eigen::Vector3d> points_H = RangePoints(t, out.R_ref_H, &info);
  info["range_points"] = points_H.size();

  // Each camera's frame within the sync tolerance.
  std::vector<RoiSource> sources;
  nlohmann::json missing = nlohmann::json::array();
  for (const auto& c : cameras_) {
    const std::string& name = c.sensor->name;
    const rig::ImageFrame* f = Nearest(c.frames, t, sync);
    if (!f) {
      missing.push_back(name);
      continue;
    }
    sources.push_back({name, *c.sensor->intrinsics, c.sensor->T_rig_sensor.inverse(), f->image});
  }
  info["cameras_missing"] = missing;
  RoiDepthInto(o_.roi, points_H, o_.depth, kNoRangeDepthM, o_.max_edge_deg, &depth_);
  const bool estimate_due = o_.registration && rendered_++ % o_.registration_every == 0;
  const bool estimate_here = estimate_due && !o_.registration_in_background;
  // The visible frames blended straight from the sources where no layer of theirs is kept
  // (a live view's frames between the registration estimates), else from their layers.
  auto band = [&](const std::string& name) { return rig_.Get(name, "rig").band; };
  const bool vis_direct = !o_.keep_layers && !estimate_here && o_.blend_bands == 0;
  std::vector<RoiSource> vis_sources, layer_sources;
  for (auto& src : sources) (vis_direct && band(src.name) == rig::Band::kVis ? vis_sources : layer_sources).push_back(src);
  const RoiFrameGeometry geometry(o_.roi, out.R_ref_H, depth_, sources);  // one for every band's cameras
  // A live view's layers between the estimates feed only the fusion: their frames sampled and valid.
  if (!layer_sources.empty()) RenderRoiLayersInto(geometry, layer_sources, &out.layers, vis_direct ? LayerParts::kNativeAndValid : LayerParts::kAll);

  // Fusion: the visible layers blended; the first LWIR layer.
  std::vector<const RoiLayer*> vis;
  const RoiLayer* lwir = nullptr;
  for (const auto& L : out.layers) {
    if (band(L.name) == rig::Band::kVis) vis.push_back(&L);
    else if (band(L.name) == rig::Band::kLwir && !lwir) lwir = &L;
  }
  cv::Mat vis_img, vis_cov;
  if (!vis_sources.empty()) BlendSourcesInto(geometry, vis_sources, &vis_img, &vis_cov);
  else if (!vis.empty()) vis_img = o_.blend_bands > 0 ? BlendLayersMultiBand(vis, o_.blend_bands, &vis_cov) : BlendLayers(vis, &vis_cov);
  const bool any_vis = !vis_img.empty();
  FusionMode mode = o_.fusion;
  if (mode != FusionMode::kVisible && !lwir) mode = FusionMode::kVisible, info["warnings"].push_back("no LWIR layer in the ROI: visible only");
  if (mode != FusionMode::kColormap && !any_vis) mode = FusionMode::kColormap, info["warnings"].push_back("no visible layer in the ROI: LWIR only");
  PANOPTES_INPUT_CHECK(any_vis || lwir, "pano", "no camera sees the ROI at " << t << " ns");
  FusionOptions fo;  // the LWIR frame's own noise, not its resampled layer's
  for (const auto& src : sources)
    if (lwir && src.name == lwir->name) fo.noise_std = ImageNoiseStd(src.image);
  // The LWIR layer in its own type (the same values as its float image: counted statistics).
  out.fused = Fuse(vis_img, vis_cov, lwir ? lwir->native : cv::Mat(), lwir ? lwir->valid : cv::Mat(), mode, fo);
  info["fusion"] = FusionModeName(mode);

  // The image-based registration estimate for every pair of layers that overlap: here, or on the
  // worker (those it finished meanwhile go with this frame).
  info["image_registration"] = nlohmann::json::array();
  if (estimate_here) TakeEstimate(EstimateRegistration(o_.roi, t, out.layers, o_.registration_options), &info);
  for (const auto& e : FinishedEstimates(false)) TakeEstimate(e, &info);
  if (estimate_due && o_.registration_in_background) StartEstimate(t, out.R_ref_H, sources);
  info["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace panoptes::pano
