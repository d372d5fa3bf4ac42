// Gyroscope calibration and attitude from the IMU (docs/method.md 3-4).
//  - Bias: the mean of the gyro at rest.
//  - Scale (eq. 3): k_i = 0.5 (|M{w_i+}| + |M{w_i-}|) / w0 over rotations at +w0 and -w0 about
//    axis i; written in integral form, k_i = 0.5 (|int w_i+| + |int w_i-|) / angle, which is the
//    same for a constant rate and holds for any rate profile once the whole rotation is included.
//  - Levelling (eq. 4): phi = atan2(g_y, g_z), theta = -atan2(g_x, sqrt(g_y^2 + g_z^2)).
//  - Mahony complementary filter on SO(3) for roll and pitch over time.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/rig/measurements.h"

namespace panoptes::imu {

struct RotationSegment {
  double t0_s = 0, t1_s = 0;
  int axis = 0;  // 0 x, 1 y, 2 z
  int sign = 1;  // direction of rotation about the axis
};

// Runs where one bias-free axis rate exceeds `threshold` (rad/s), widened by `margin_s` at both
// ends so the ramps are included; runs of one axis and direction that then overlap are merged. Throws InputError("recording") on bad timestamps.
std::vector<RotationSegment> DetectRotationSegments(const std::vector<double>& t_s,
                                                    const std::vector<Eigen::Vector3d>& gyro,
                                                    const Eigen::Vector3d& bias, double threshold, double margin_s);

struct GyroCalibration {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();   // rad/s (or the input's unit)
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // measured per true
  Eigen::Vector3d bias_std = Eigen::Vector3d::Zero();
};

// Eq. (3) in integral form: needs, for every axis, one + and one - segment. Throws InputError.
// With the per-sample white-noise sigma of each axis (e.g. the spread at rest), `scale_std`
// receives the standard deviation this noise gives the estimate (the bias cancels between the
// + and - turns, so its error does not enter).
Eigen::Vector3d GyroScaleFromTurntable(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& gyro,
                                       const std::vector<RotationSegment>& segments, const Eigen::Vector3d& bias,
                                       double turn_angle_rad, const Eigen::Vector3d& noise_sigma = Eigen::Vector3d::Zero(),
                                       Eigen::Vector3d* scale_std = nullptr);

// Roll and pitch (rad) of eq. (4) from a calibrated specific force (any unit).
Eigen::Vector2d LevelFromGravity(const Eigen::Vector3d& g);

struct MahonyOptions {
  // Gains for flight: a 50 s time constant (1 / kp) averages out the uncoordinated lateral
  // accelerations of a weaving flight (0.1 g at a 20 s period tilts the apparent vertical by up
  // to 5.7 deg; at kp = 0.5 the filter followed it to 3.5 deg RMS of roll), and the gyro,
  // bias-corrected at rest, carries the attitude in between.
  double kp = 0.02;   // proportional gain, rad/s per unit of attitude error: time constant ~1/kp s
  double ki = 2e-4;   // integral gain (gyro-bias tracking), rad/s^2
  // Accelerometer corrections are skipped when | |f| / g0 - 1 | exceeds this (manoeuvres).
  double accel_gate = 0.1;

  bool IsValid(std::string* why) const;
};

// Mahony, Hamel & Pflimlin (2008) explicit complementary filter. Frame: IMU z up when level.
class MahonyFilter {
 public:
  explicit MahonyFilter(const MahonyOptions& o = {});
  void Initialise(const Eigen::Vector3d& f);  // level from eq. (4), yaw 0
  void Update(const Eigen::Vector3d& gyro_rad_s, const Eigen::Vector3d& f, double g0, double dt_s);
  Eigen::Vector2d RollPitch() const;  // rad
  const Eigen::Quaterniond& q_world_imu() const { return q_; }

 private:
  MahonyOptions o_;
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();
};

// The attitude along a record that starts at rest (docs/method.md 7 main loop step 1, the attitude
// the ROI is stabilised with): the gyro bias is the mean over the first `rest_s` seconds, the
// filter starts level from the mean specific force there and runs over every sample after.
// World frame: level (z up), heading that of the IMU at the start. The samples as the device
// gave them, or already corrected by a calibration. Throws InputError(source) on a record too
// short or disordered, one that moves during its rest (the rest's gyro or specific-force
// spread beyond a still sensor's noise), or one whose specific force at rest is not g0 to 25 %
// (a unit mistake).
struct AttitudeSample {
  int64_t t_ns = 0;
  Eigen::Quaterniond q_world_imu = Eigen::Quaterniond::Identity();
};
// The same, incrementally (a live rig's IMU, or a recording streamed through rig::Source): Feed
// the samples in time order; the rest is collected until the first sample after `rest_s`, then
// checked, and the filter starts on it and runs over every sample from then on. Finish() starts
// a record that never left its rest. The batch TrackAttitude is a loop over it (same numbers).
class AttitudeTracker {
 public:
  AttitudeTracker(double rest_s, double g0, std::string source, MahonyOptions options = {});
  void Feed(const rig::ImuSample& sample);  // InputError(source) on a disordered or non-finite sample
  void Finish();
  bool Started() const { return started_; }
  const std::vector<AttitudeSample>& track() const { return track_; }
  // The attitude at t_ns, interpolated on SO(3) (slerp) between the tracked samples around it;
  // null before the first, past the last by more than `max_gap_ns`, or inside a gap between two
  // samples wider than `max_gap_ns`.
  std::optional<Eigen::Quaterniond> At(int64_t t_ns, int64_t max_gap_ns) const;
  // Drops the tracked samples before t_ns but the last of them (a live view's bounded memory);
  // At() earlier than that is then null.
  void Forget(int64_t t_ns);

 private:
  void Start();
  double rest_s_, g0_;
  std::string source_;
  MahonyFilter filter_;
  bool started_ = false;
  std::vector<rig::ImuSample> pending_;  // the rest, until it is over
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  int64_t t0_ns_ = 0;
  double t_last_s_ = 0;
  size_t fed_ = 0;
  std::vector<AttitudeSample> track_;
};
std::vector<AttitudeSample> TrackAttitude(const std::vector<rig::ImuSample>& samples, double rest_s, double g0,
                                          const std::string& source, const MahonyOptions& options = {});

}  // namespace panoptes::imu
