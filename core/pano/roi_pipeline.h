// The one ROI path (issue 20; docs/method.md 7 main loop): a rig::MeasurementSource's stream in,
// ROI frames out. The same code runs on a recorded dataset (io::DatasetSource, `panoptes pano`),
// on the simulator's stream (the demo's pano stage) and on the drivers (`panoptes live`):
//   horizon  the IMU's samples through the incremental attitude filter (imu::AttitudeTracker),
//            slerped at the reference frame's rig time, and the rig's camera-IMU rotation;
//   depth    the lidar's revolution that contains the frame (each point turned back to the
//            frame's time with the attitude at its own firing time: rotational deskew), or the
//            rangefinder's readings within the sync tolerance, or none (10 km);
//   layers   every camera's frame within the sync tolerance of the reference's, through its
//            calibration in the rig file (eq. 10-12);
//   fusion   the visible layers blended, the first LWIR layer fused (core/pano/fusion.h);
//   registration  the image-based estimate per overlapping pair (core/pano/registration.h),
//            watched by the calibration monitor (core/pano/registration_monitor.h).
// A reference frame is rendered once the stream has passed it by the hold (the sync tolerance
// and two IMU periods: every camera's frame and the IMU sample after it are in), its revolution
// has come and the stream has passed its last firing by two IMU periods (its deskew) — or a
// lidar period has gone by without it —, and the filter has left its rest. Everything buffered is bounded (frames, readings, revolutions, the track).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/imu/accel_calibration.h"
#include "core/imu/gyro_attitude.h"
#include "core/pano/fusion.h"
#include "core/pano/registration.h"
#include "core/pano/registration_monitor.h"
#include "core/pano/roi.h"
#include "core/rig/rig.h"
#include "core/rig/source.h"

namespace panoptes::pano {

enum class RangeSource { kLidar, kRangefinder, kNone };
bool ParseRangeSource(const std::string& name, RangeSource* source);  // "lidar" | "lrf" | "none"
const char* RangeSourceName(RangeSource source);
// The rig's first sensor of `kind` (the ROI path uses one IMU and one range sensor); null if none.
const rig::Sensor* FirstOfKind(const rig::Rig& rig, rig::SensorKind kind);

struct RoiPipelineOptions {
  RoiSpec roi;
  RangeSource range = RangeSource::kLidar;
  DepthMethod depth = DepthMethod::kContinuous;
  double max_edge_deg = 3;  // continuous depth: the VLP-16's rings are 2 deg apart
  bool deskew = true;       // each lidar point turned to the frame's time with the attitude
  FusionMode fusion = FusionMode::kThermalPriority;
  int blend_bands = 0;      // the visible layers' blend: 0 feather, > 0 multi-band with this many bands
  double sync_ms = 5;       // a camera's frame belongs to the reference's within this
  double rest_s = 1;        // the IMU record's rest at its start (the attitude filter's start)
  double gravity_mps2 = 9.80665;  // the IMU's specific force at rest, in its units
  std::string imu_source;         // what the IMU's errors name (its record's file; empty: the sensor)
  double imu_rate_hz = 0;         // 0: from the first samples' median interval
  double lidar_rate_hz = 10;      // a revolution contains a frame within one period of its start
  bool registration = true;       // the image-based estimate per pair (pano.json), watched by the monitor
  RegistrationOptions registration_options;
  RegistrationMonitorOptions monitor;
  // The accelerometer's calibration (calibrate accel / calibrate rig), applied to each sample
  // before the attitude filter; `accel_gravity`: the gravity its scale is per. None: the
  // readings as recorded (an uncalibrated MEMS accelerometer tilts the horizon by its bias).
  std::optional<imu::AccelCalibration> accel_calibration;
  double accel_gravity = 1;
  // Which reference frames to render (null: every one); the others are passed over.
  std::function<bool(int64_t t_ns)> wanted;
  // A live view: of the frames ready at once only the newest is rendered (the rest passed over,
  // never queued behind a slow render), and the registration estimate runs on every Nth.
  bool newest_only = false;
  int registration_every = 1;
  // A live view: the estimate on a worker thread (at a lower priority) from the frame's sources,
  // so that no frame waits for it; its pairs join the monitor, and the `image_registration` of
  // the next frame rendered after it (each pair with the estimated frame's `t_ns`; those still
  // running at Finish() go with its last frame, or to the monitor alone when it has none). An
  // estimate due while the worker is busy, or sooner after the last than keeps the worker busy
  // at most `registration_duty` of the time, is passed over (registration_passed_over()). Off:
  // on the frame itself, in order (`pano`: the same result every run).
  bool registration_in_background = false;
  double registration_duty = 0.1;
  // Every camera's layer in each frame (RoiFrame::layers: `pano`'s outputs, the scoring). Off
  // (a live view): the visible frames are blended straight from the sources and only the other
  // bands' layers are kept, except on the frames the registration estimate runs.
  bool keep_layers = true;

  bool IsValid(std::string* why) const;
};

struct RoiFrame {
  int64_t t_ns = 0;  // the reference camera's frame, rig time
  Eigen::Matrix3d R_ref_H = Eigen::Matrix3d::Identity();  // the horizon it was rendered in
  std::vector<RoiLayer> layers;  // every camera's, or those RoiPipelineOptions::keep_layers says
  cv::Mat fused;        // CV_8UC3
  nlohmann::json info;  // docs/formats.md (pano.json's frames[])
};

class RoiPipeline {
 public:
  // The rig must hold the reference camera (`reference`) with intrinsics and one IMU; the range
  // sensor `options.range` names. InputError naming what is missing.
  RoiPipeline(rig::Rig rig, std::string reference, RoiPipelineOptions options);
  RoiPipeline(const RoiPipeline&) = delete;  // holds pointers into its rig
  RoiPipeline& operator=(const RoiPipeline&) = delete;
  ~RoiPipeline();  // waits for an estimate in the background to end
  // One measurement of the stream (rig-time order; a sensor the rig lacks is passed over).
  // Returns the frames it completed, in time order. InputError on a frame that does not match
  // its camera's calibration, or an IMU that is not at rest at the start.
  // render = false: the measurement is only taken in (a live view behind its devices renders
  // once it has caught up; the frames due meanwhile are passed over then, but the newest).
  std::vector<RoiFrame> Feed(const rig::Measurement& m, bool render = true);
  // The end of the stream: every frame still waiting (the filter started on a record that never
  // left its rest).
  std::vector<RoiFrame> Finish();
  const rig::Rig& rig() const { return rig_; }
  int64_t frames_passed_over() const { return passed_over_; }  // buffers full, not `wanted`, a newer one due (live)
  int64_t frames_without_attitude() const { return without_attitude_; }  // live: passed over, the IMU not covering them
  const RegistrationMonitor& monitor() const { return monitor_; }
  int64_t registration_estimates() const { return estimates_; }        // estimates made (their frames)
  int64_t registration_passed_over() const { return estimates_passed_over_; }  // due while it was busy or resting
  // A live view's controls, from the next frame on (InputError for an invalid line of sight).
  void SetLook(double az_deg, double el_deg);
  void SetFusion(FusionMode mode) { o_.fusion = mode; }
  const RoiPipelineOptions& options() const { return o_; }

 private:
  struct Camera {
    const rig::Sensor* sensor;
    std::deque<rig::ImageFrame> frames;  // the latest, in time order
  };
  static const RoiPipelineOptions& Checked(const RoiPipelineOptions& o);
  static const rig::Sensor& TheImu(const rig::Rig& rig);
  std::vector<RoiFrame> Ready(bool all);
  RoiFrame Render(int64_t t);
  bool Due(int64_t t) const;
  const rig::LidarScan* ScanAt(int64_t t) const;
  int64_t ScanEnd(int64_t t) const;
  std::vector<Eigen::Vector3d> RangePoints(int64_t t, const Eigen::Matrix3d& R_ref_H, nlohmann::json* info) const;
  void Prune();
  // The image-based registration (RoiPipelineOptions::registration).
  struct Estimate {
    int64_t t_ns = 0;
    std::vector<PairRegistration> pairs;
  };
  static Estimate EstimateRegistration(const RoiSpec& roi, int64_t t, const std::vector<RoiLayer>& layers, const RegistrationOptions& o);
  void StartEstimate(int64_t t, const Eigen::Matrix3d& R_ref_H, const std::vector<RoiSource>& sources);
  void TakeEstimate(const Estimate& e, nlohmann::json* info);  // into the monitor and the frame's info
  std::vector<Estimate> FinishedEstimates(bool wait);

  rig::Rig rig_;
  std::string reference_;
  RoiPipelineOptions o_;
  std::vector<Camera> cameras_;  // in the rig's order (the layers' order)
  const rig::Sensor* imu_;
  const rig::Sensor* range_sensor_ = nullptr;
  imu::AttitudeTracker attitude_;
  std::vector<int64_t> imu_intervals_;  // the first few, for the rate
  std::optional<int64_t> last_imu_ns_;
  int64_t attitude_gap_ns_ = 0;
  int64_t now_ns_ = INT64_MIN;  // the stream's latest rig time
  std::deque<int64_t> pending_;  // reference frames waiting
  std::deque<rig::LidarScan> scans_;
  std::deque<rig::RangeReading> readings_;
  int64_t passed_over_ = 0, rendered_ = 0, without_attitude_ = 0;
  RegistrationMonitor monitor_;
  cv::Mat depth_;  // the last frame's (its buffer reused)
  std::string vis_sensor_;  // the first visible frame's camera and type: every other must match
  int vis_type_ = -1;
  int64_t estimates_ = 0, estimates_passed_over_ = 0;
  // The worker of registration_in_background: one estimate at a time.
  struct Background;
  std::unique_ptr<Background> background_;
};

}  // namespace panoptes::pano
