#include "core/imu/gyro_attitude.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/common/error.h"
#include "core/imu/record_checks.h"

namespace panoptes::imu {

std::vector<RotationSegment> DetectRotationSegments(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& w,
                                                    const Eigen::Vector3d& bias, double threshold, double margin_s) {
  CheckRecord(t, w);
  std::vector<RotationSegment> out;
  size_t i = 0;
  while (i < t.size()) {
    const Eigen::Vector3d d = w[i] - bias;
    int axis;
    if (d.cwiseAbs().maxCoeff(&axis) <= threshold) { ++i; continue; }
    const int sign = d[axis] > 0 ? 1 : -1;
    size_t j = i;
    while (j < t.size() && sign * (w[j][axis] - bias[axis]) > threshold) ++j;
    const RotationSegment seg{std::max(t.front(), t[i] - margin_s), std::min(t.back(), t[j - 1] + margin_s), axis, sign};
    // Noise can cross the threshold briefly at the start of a ramp: segments of one turn that
    // overlap once widened are merged.
    if (!out.empty() && out.back().axis == axis && out.back().sign == sign && out.back().t1_s >= seg.t0_s)
      out.back().t1_s = std::max(out.back().t1_s, seg.t1_s);
    else
      out.push_back(seg);
    i = j;
  }
  return out;
}

Eigen::Vector3d GyroScaleFromTurntable(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& w,
                                       const std::vector<RotationSegment>& segments, const Eigen::Vector3d& bias,
                                       double angle, const Eigen::Vector3d& noise_sigma, Eigen::Vector3d* scale_std) {
  PANOPTES_INPUT_CHECK(angle > 0, "calibration", "turn angle " << angle << " must be > 0");
  Eigen::Vector3d plus = Eigen::Vector3d::Zero(), minus = Eigen::Vector3d::Zero();
  Eigen::Vector3d var_plus = Eigen::Vector3d::Zero(), var_minus = Eigen::Vector3d::Zero();
  Eigen::Vector3i n_plus = Eigen::Vector3i::Zero(), n_minus = Eigen::Vector3i::Zero();
  for (const auto& s : segments) {
    double integral = 0, var = 0;  // trapezoid of the bias-free rate over the segment
    for (size_t k = 1; k < t.size(); ++k) {
      if (t[k - 1] < s.t0_s || t[k] > s.t1_s) continue;
      const double dt = t[k] - t[k - 1];
      integral += 0.5 * (w[k][s.axis] + w[k - 1][s.axis] - 2 * bias[s.axis]) * dt;
      var += dt * dt;  // white samples: var(sum of w_k dt) = sigma^2 sum dt^2
    }
    (s.sign > 0 ? plus : minus)[s.axis] += std::abs(integral);
    (s.sign > 0 ? var_plus : var_minus)[s.axis] += var * noise_sigma[s.axis] * noise_sigma[s.axis];
    (s.sign > 0 ? n_plus : n_minus)[s.axis] += 1;
  }
  Eigen::Vector3d k;
  for (int a = 0; a < 3; ++a) {
    PANOPTES_INPUT_CHECK(n_plus[a] > 0 && n_minus[a] > 0, "calibration",
                         "axis " << "xyz"[a] << " needs a + and a - rotation (found " << n_plus[a] << " + and "
                                 << n_minus[a] << " -)");
    k[a] = 0.5 * (plus[a] / n_plus[a] + minus[a] / n_minus[a]) / angle;  // eq. (3)
    if (scale_std)
      (*scale_std)[a] = 0.5 * std::sqrt(var_plus[a] / (n_plus[a] * n_plus[a]) + var_minus[a] / (n_minus[a] * n_minus[a])) / angle;
  }
  return k;
}

Eigen::Vector2d LevelFromGravity(const Eigen::Vector3d& g) {
  return {std::atan2(g.y(), g.z()), -std::atan2(g.x(), std::hypot(g.y(), g.z()))};  // eq. (4)
}

bool MahonyOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(kp >= 0)) os << "kp = " << kp << " must be >= 0";
  else if (!(ki >= 0)) os << "ki = " << ki << " must be >= 0";
  else if (!(accel_gate > 0)) os << "accel_gate = " << accel_gate << " must be > 0";
  else return true;
  if (why) *why = os.str();
  return false;
}

MahonyFilter::MahonyFilter(const MahonyOptions& o) : o_(o) {
  std::string why;
  PANOPTES_CHECK_MSG(o.IsValid(&why), why);
}

void MahonyFilter::Initialise(const Eigen::Vector3d& f) {
  const Eigen::Vector2d rp = LevelFromGravity(f);
  q_ = Eigen::AngleAxisd(rp.y(), Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(rp.x(), Eigen::Vector3d::UnitX());
  bias_.setZero();
}

void MahonyFilter::Update(const Eigen::Vector3d& gyro, const Eigen::Vector3d& f, double g0, double dt) {
  Eigen::Vector3d omega = gyro - bias_;
  const double fn = f.norm();
  if (fn > 0 && std::abs(fn / g0 - 1) < o_.accel_gate) {
    const Eigen::Vector3d up_est = q_.conjugate() * Eigen::Vector3d::UnitZ();  // world up in the IMU frame
    const Eigen::Vector3d e = (f / fn).cross(up_est);  // rotates the estimate toward the measurement
    omega += o_.kp * e;
    bias_ -= o_.ki * e * dt;
  }
  const double angle = omega.norm() * dt;
  if (angle > 0) q_ = (q_ * Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega.normalized()))).normalized();
}

Eigen::Vector2d MahonyFilter::RollPitch() const {
  return LevelFromGravity(q_.conjugate() * Eigen::Vector3d::UnitZ());
}

AttitudeTracker::AttitudeTracker(double rest_s, double g0, std::string source, MahonyOptions options)
    : rest_s_(rest_s), g0_(g0), source_(std::move(source)), filter_(options) {
  PANOPTES_INPUT_CHECK(g0 > 0 && rest_s > 0, source_, "gravity and the rest must be > 0");
}

void AttitudeTracker::Feed(const rig::ImuSample& s) {
  PANOPTES_INPUT_CHECK(s.gyro.allFinite() && s.accel.allFinite(), source_, "recording: sample " << fed_ << " is not finite");
  if (fed_ == 0) t0_ns_ = s.t_ns;
  const double t = rig::NsToSeconds(s.t_ns - t0_ns_);
  PANOPTES_INPUT_CHECK(fed_ == 0 || t > t_last_s_, source_,
                       "recording: timestamps not strictly increasing at sample " << fed_ << " (" << t_last_s_ << " then " << t << ")");
  ++fed_;
  if (started_) {
    filter_.Update(s.gyro - gyro_bias_, s.accel, g0_, t - t_last_s_);
    track_.push_back({s.t_ns, filter_.q_world_imu()});
  } else {
    pending_.push_back(s);
    if (t > rest_s_) Start();
  }
  t_last_s_ = t;
}

void AttitudeTracker::Finish() {
  if (!started_) Start();
}

void AttitudeTracker::Start() {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> w, f;
  for (const auto& s : pending_) t.push_back(rig::NsToSeconds(s.t_ns - t0_ns_)), w.push_back(s.gyro), f.push_back(s.accel);
  PANOPTES_INPUT_CHECK(t.size() >= 3, source_, "recording: needs >= 3 samples with timestamps, got " << t.size());
  RestStatistics gyro, force;
  try {
    gyro = StatisticsAtRest(t, w, rest_s_);
    force = StatisticsAtRest(t, f, rest_s_);
  } catch (const InputError& e) {
    throw InputError(source_, std::string("the first ") + std::to_string(rest_s_) + " s (the rest): " + e.what());
  }
  // Motion shows as spread: a still sensor's specific force and rate scatter by noise alone
  // (0.05 g0 and 0.02 rad/s are far above a MEMS IMU's). Its mean is only checked against a
  // unit mistake (counts, or g for m/s^2): an uncalibrated MEMS accelerometer reads g0 to within
  // its scale tolerance and zero-g offset (MPU-9150: 3 % and up to 150 mg), so 25 %.
  PANOPTES_INPUT_CHECK(std::abs(force.mean.norm() / g0_ - 1) < 0.25, source_,
                       "the specific force at rest is " << force.mean.norm() << " against gravity " << g0_
                                                        << " m/s^2: not m/s^2 (or calibrate the accelerometer)");
  PANOPTES_INPUT_CHECK(force.sigma.maxCoeff() < 0.05 * g0_ && gyro.sigma.maxCoeff() < 0.02, source_,
                       "the IMU is not at rest in the first " << rest_s_ << " s (specific force " << force.mean.norm() << " m/s^2 against "
                                                              << g0_ << ", spread " << force.sigma.maxCoeff() << " m/s^2, gyro spread "
                                                              << gyro.sigma.maxCoeff() << " rad/s)");
  started_ = true;
  gyro_bias_ = gyro.mean;
  filter_.Initialise(force.mean);
  for (size_t k = 0; k < pending_.size(); ++k) {
    if (k) filter_.Update(pending_[k].gyro - gyro_bias_, pending_[k].accel, g0_, t[k] - t[k - 1]);
    track_.push_back({pending_[k].t_ns, filter_.q_world_imu()});
  }
  pending_.clear();
  pending_.shrink_to_fit();
}

std::optional<Eigen::Quaterniond> AttitudeTracker::At(int64_t t_ns, int64_t max_gap_ns) const {
  auto it = std::upper_bound(track_.begin(), track_.end(), t_ns, [](int64_t t, const AttitudeSample& a) { return t < a.t_ns; });
  if (it == track_.begin()) return std::nullopt;
  const auto& a = *(it - 1);
  if (t_ns == a.t_ns) return a.q_world_imu;
  if (it == track_.end()) return t_ns - a.t_ns <= max_gap_ns ? std::optional(a.q_world_imu) : std::nullopt;
  const auto& b = *it;
  if (b.t_ns - a.t_ns > max_gap_ns) return std::nullopt;
  return a.q_world_imu.slerp(double(t_ns - a.t_ns) / double(b.t_ns - a.t_ns), b.q_world_imu);
}

void AttitudeTracker::Forget(int64_t t_ns) {
  auto it = std::upper_bound(track_.begin(), track_.end(), t_ns, [](int64_t t, const AttitudeSample& a) { return t < a.t_ns; });
  if (it - track_.begin() < 4096) return;  // in batches: erasing the front is linear
  track_.erase(track_.begin(), it - 1);
}

std::vector<AttitudeSample> TrackAttitude(const std::vector<rig::ImuSample>& samples, double rest_s, double g0,
                                          const std::string& source, const MahonyOptions& options) {
  AttitudeTracker tracker(rest_s, g0, source, options);
  for (const auto& s : samples) tracker.Feed(s);
  tracker.Finish();
  return tracker.track();
}

}  // namespace panoptes::imu
