// The ROI on recorded data (issue 9): frames of a dataset sequence (core/io/dataset.h, a
// `flight` recorded by a rig or simulated) with a rig file's calibration. The same renderer
// as the simulation's: horizon from the IMU through the attitude filter (imu::TrackAttitude)
// and the rig's camera-IMU rotation, depth from the lidar's revolution at the frame, the
// rangefinder's readings or none, one layer per camera, fusion and the image-based
// registration estimate per pair of layers.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/imu/accel_calibration.h"
#include "core/imu/gyro_attitude.h"
#include "core/io/dataset.h"
#include "core/pano/fusion.h"
#include "core/pano/registration.h"
#include "core/pano/roi.h"
#include "core/rig/rig.h"

namespace panoptes::pano {

enum class RangeSource { kLidar, kRangefinder, kNone };
bool ParseRangeSource(const std::string& name, RangeSource* source);  // "lidar" | "lrf" | "none"

struct ReplayOptions {
  std::string sequence = "flight";
  RoiSpec roi;
  RangeSource range = RangeSource::kLidar;
  DepthMethod depth = DepthMethod::kContinuous;
  double max_edge_deg = 3;  // continuous depth: the VLP-16's rings are 2 deg apart
  FusionMode fusion = FusionMode::kThermalPriority;
  int blend_bands = 0;      // the visible layers' blend: 0 feather, > 0 multi-band with this many bands
  double sync_ms = 5;       // a camera's frame belongs to the reference's within this
  double rest_s = 1;        // the IMU record's rest at its start (the attitude filter's start)
  RegistrationOptions registration;
  // The accelerometer's calibration (calibrate accel / calibrate rig), applied to the record
  // before the attitude filter; `accel_gravity`: the gravity its scale is per. None: the
  // readings as recorded (an uncalibrated MEMS accelerometer tilts the horizon by its bias).
  std::optional<imu::AccelCalibration> accel_calibration;
  double accel_gravity = 1;

  bool IsValid(std::string* why) const;
};

struct ReplayFrame {
  int64_t t_ns = 0;  // the reference camera's frame
  std::vector<RoiLayer> layers;
  cv::Mat fused;     // CV_8UC3
  nlohmann::json info;  // docs/formats.md (pano.json's frames[])
};

class DatasetReplay {
 public:
  // Reads the sequence's streams (frames listed, IMU record filtered, scans listed); throws
  // InputError naming the file or sensor that is missing or wrong.
  // `dataset` must outlive the replay.
  DatasetReplay(const io::DatasetReader& dataset, rig::Rig rig, ReplayOptions options);
  DatasetReplay(const DatasetReplay&) = delete;
  DatasetReplay& operator=(const DatasetReplay&) = delete;
  // The reference camera's frames, in order.
  const std::vector<int64_t>& FrameTimes() const { return times_; }
  ReplayFrame Render(int64_t t_ns) const;

 private:
  struct Camera {
    const rig::Sensor* sensor;
    std::vector<io::StreamFile> frames;
  };
  const io::DatasetReader& d_;
  rig::Rig rig_;
  ReplayOptions o_;
  std::vector<Camera> cameras_;
  std::vector<int64_t> times_;
  std::optional<imu::AttitudeTracker> attitude_;  // interpolated at each frame
  int64_t attitude_gap_ns_ = 0;
  const rig::Sensor* imu_ = nullptr;
  const rig::Sensor* range_sensor_ = nullptr;
  std::vector<io::StreamFile> scans_;
  std::vector<rig::RangeReading> ranges_;
  double lidar_rate_hz_ = 10;
};

}  // namespace panoptes::pano
