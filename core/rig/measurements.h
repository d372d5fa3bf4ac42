// The measurement types every source emits alike — the simulator, a recorded dataset, a live
// driver — behind one interface, rig::MeasurementSource (core/rig/source.h; OpenVINS's
// simulator vs its ROS reader). Time is int64 nanoseconds on the rig's clock
// (docs/conventions.md); SI units.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace panoptes::rig {

// What a camera reports with a frame; NaN or -1 where it reports nothing.
struct FrameMetadata {
  int64_t device_t_ns = -1;  // the camera's own timestamp, on its clock
  int64_t host_t_ns = -1;    // when the host received the frame (CLOCK_REALTIME)
  double exposure_us = std::numeric_limits<double>::quiet_NaN();
  double gain_db = std::numeric_limits<double>::quiet_NaN();
  double temperature_c = std::numeric_limits<double>::quiet_NaN();  // the sensor's
  int64_t frame_counter = -1;  // the device's, gaps show lost frames
  bool Empty() const {
    return device_t_ns < 0 && host_t_ns < 0 && std::isnan(exposure_us) && std::isnan(gain_db) && std::isnan(temperature_c) &&
           frame_counter < 0;
  }
};

// One camera frame: 8/16-bit, 1 or 3 channels as the camera delivers it.
struct ImageFrame {
  int64_t t_ns = 0;    // rig time
  std::string sensor;  // the rig's name of the camera, e.g. "cam0"
  cv::Mat image;
  FrameMetadata meta;
};

// One IMU sample in the IMU frame: angular rate (rad/s) and specific force (m/s^2), or raw
// sensor units where a recording has no scale yet.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero(), accel = Eigen::Vector3d::Zero();
  bool saturated = false;  // a reading at the full-scale limit
};

// One lidar return in the lidar frame, with its own firing time (a moving rig deskews with it).
struct LidarPoint {
  Eigen::Vector3f xyz = Eigen::Vector3f::Zero();  // metres
  float intensity = 0;                            // 0..255
  uint16_t ring = 0;                              // laser index, bottom to top
  int64_t t_ns = 0;
};

// Which returns a lidar reports per firing (the VLP-16's modes).
enum class LidarReturnMode { kStrongest, kLast, kDual };

struct LidarScan {
  int64_t t_ns = 0;  // start of the revolution
  std::string sensor;
  std::vector<LidarPoint> points;
};

// One laser rangefinder reading along its beam; `valid` false where no return came back.
struct RangeReading {
  int64_t t_ns = 0;
  std::string sensor;
  double range_m = 0;
  bool valid = false;
};

// Seconds <-> the rig clock's nanoseconds (for the algorithms written in seconds).
constexpr double NsToSeconds(int64_t t_ns) { return double(t_ns) * 1e-9; }
int64_t SecondsToNs(double t_s);  // rounded to the nearest ns; |t_s| < 9.2e9 s

}  // namespace panoptes::rig
