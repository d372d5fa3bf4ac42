#include "sim/imu_trajectory.h"

#include <cmath>

#include "core/common/counter_rng.h"

namespace panoptes::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

SegmentTrajectory::SegmentTrajectory(const Eigen::Matrix3d& R0, std::vector<Segment> segments, double gravity)
    : segments_(std::move(segments)), g_(gravity) {
  Eigen::Matrix3d R = R0;
  double t = 0;
  for (const auto& s : segments_) {
    R_start_.push_back(R);
    t += s.duration_s;
    t_end_.push_back(t);
    if (s.angle_rad != 0) R = R * Eigen::AngleAxisd(s.angle_rad, s.axis_imu.normalized()).toRotationMatrix();
  }
}

ImuTruth SegmentTrajectory::At(double t) const {
  ImuTruth out;
  out.t_s = t;
  size_t i = 0;
  while (i + 1 < t_end_.size() && t > t_end_[i]) ++i;
  const double t0 = i ? t_end_[i - 1] : 0.0;
  const Segment& s = segments_[i];
  const double u = std::clamp((t - t0) / s.duration_s, 0.0, 1.0);
  double angle = 0, rate = 0;
  if (s.angle_rad != 0) {
    // Raised cosine: rate = (A / D)(1 - cos 2 pi u), angle = A (u - sin(2 pi u) / (2 pi)).
    angle = s.angle_rad * (u - std::sin(2 * kPi * u) / (2 * kPi));
    rate = s.angle_rad / s.duration_s * (1 - std::cos(2 * kPi * u));
  }
  const Eigen::Vector3d axis = s.angle_rad != 0 ? s.axis_imu.normalized() : Eigen::Vector3d::UnitZ();
  out.R_world_imu = R_start_[i] * Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  out.omega_imu = rate * axis;  // right-multiplied body rotation: the rate is in the IMU frame
  // Not translating: specific force = -R^T g_world = R^T (0, 0, g).
  out.f_imu = out.R_world_imu.transpose() * Eigen::Vector3d(0, 0, g_);
  return out;
}

std::unique_ptr<SegmentTrajectory> MakeStatic(const Eigen::Matrix3d& R, double duration_s, double gravity) {
  return std::make_unique<SegmentTrajectory>(R, std::vector<SegmentTrajectory::Segment>{{duration_s, Eigen::Vector3d::UnitZ(), 0.0}},
                                             gravity);
}

std::unique_ptr<SegmentTrajectory> MakeTumble(int rotations, double hold_s, double move_s, uint64_t seed, double gravity) {
  const CounterRng rng(seed, CounterRng::StreamId("tumble"));
  std::vector<SegmentTrajectory::Segment> seg{{hold_s, Eigen::Vector3d::UnitZ(), 0}};
  for (int k = 0; k < rotations; ++k) {
    const Eigen::Vector3d axis(rng.Normal(k, 0), rng.Normal(k, 1), rng.Normal(k, 2));
    seg.push_back({move_s, axis.normalized(), (60 + 90 * rng.Uniform(k, 3)) * kPi / 180});
    seg.push_back({hold_s, Eigen::Vector3d::UnitZ(), 0});
  }
  return std::make_unique<SegmentTrajectory>(Eigen::Matrix3d::Identity(), seg, gravity);
}

std::unique_ptr<SegmentTrajectory> MakeJig6(double hold_s, double move_s, double jig_error_rad, uint64_t seed, double gravity) {
  // Face sequence reached by quarter/half turns about body axes: +z up, -z up, +x up, -x up,
  // +y up, -y up. Each move is followed by a hold; the jig error is a small extra rotation.
  const CounterRng rng(seed, CounterRng::StreamId("jig6"));
  using S = SegmentTrajectory::Segment;
  std::vector<S> seg;
  auto err = [&](int k) {
    const Eigen::Vector3d v(rng.Normal(k, 0), rng.Normal(k, 1), rng.Normal(k, 2));
    return S{0.5, v.normalized(), jig_error_rad * v.norm() / std::sqrt(3.0)};
  };
  const double h = kPi / 2;
  seg.push_back({hold_s, Eigen::Vector3d::UnitZ(), 0});                                  // +z up
  seg.push_back({move_s, Eigen::Vector3d::UnitX(), 2 * h});                              // -z up
  seg.push_back(err(1));
  seg.push_back({hold_s, Eigen::Vector3d::UnitZ(), 0});
  seg.push_back({move_s, Eigen::Vector3d::UnitY(), h});                                  // +x or -x up
  seg.push_back(err(2));
  seg.push_back({hold_s, Eigen::Vector3d::UnitZ(), 0});
  seg.push_back({move_s, Eigen::Vector3d::UnitY(), 2 * h});                              // the other x
  seg.push_back(err(3));
  seg.push_back({hold_s, Eigen::Vector3d::UnitZ(), 0});
  seg.push_back({move_s, Eigen::Vector3d::UnitZ(), h});                                  // a y axis
  seg.push_back(err(4));
  seg.push_back({hold_s, Eigen::Vector3d::UnitZ(), 0});
  seg.push_back({move_s, Eigen::Vector3d::UnitZ(), 2 * h});                              // the other y
  seg.push_back(err(5));
  seg.push_back({hold_s, Eigen::Vector3d::UnitZ(), 0});
  return std::make_unique<SegmentTrajectory>(Eigen::Matrix3d::Identity(), seg, gravity);
}

std::unique_ptr<SegmentTrajectory> MakeTurntable(double rate, double turn, double hold_s, double gravity) {
  using S = SegmentTrajectory::Segment;
  std::vector<S> seg{{hold_s, Eigen::Vector3d::UnitZ(), 0}};
  const double move = turn / rate;
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d axis = Eigen::Vector3d::Unit(a);
    seg.push_back({move, axis, -turn});  // clockwise (negative about the axis)
    seg.push_back({hold_s, axis, 0});
    seg.push_back({move, axis, turn});   // back
    seg.push_back({hold_s, axis, 0});
  }
  return std::make_unique<SegmentTrajectory>(Eigen::Matrix3d::Identity(), seg, gravity);
}

ImuTruth FlightTrajectory::At(double t) const {
  if (t >= ground_) {
    ImuTruth out = Weave(t - ground_);
    out.t_s = t;
    return out;
  }
  ImuTruth out = Weave(0);
  out.t_s = t;
  out.omega_imu.setZero();
  out.f_imu = out.R_world_imu.transpose() * Eigen::Vector3d(0, 0, g_);
  return out;
}

ImuTruth FlightTrajectory::Weave(double t) const {
  // Euler ZYX: yaw psi, pitch theta, roll phi (aerospace body axes are not the camera's; the IMU
  // frame here is x forward, y left, z up so that level flight reads f = (0, 0, g)).
  const double w1 = 2 * kPi / 20, w2 = 2 * kPi / 13, w3 = 2 * kPi / 31;
  const double phi = 0.25 * std::sin(w1 * t), dphi = 0.25 * w1 * std::cos(w1 * t);
  const double th = 0.08 * std::sin(w2 * t + 0.5), dth = 0.08 * w2 * std::cos(w2 * t + 0.5);
  const double psi = 0.3 * std::sin(w3 * t), dpsi = 0.3 * w3 * std::cos(w3 * t);
  ImuTruth out;
  out.t_s = t;
  out.R_world_imu = (Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(th, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  out.omega_imu = Eigen::Vector3d(dphi - dpsi * std::sin(th), dth * std::cos(phi) + dpsi * std::sin(phi) * std::cos(th),
                                  -dth * std::sin(phi) + dpsi * std::cos(phi) * std::cos(th));
  // Lateral weave y = A sin(w t): acceleration -A w^2 sin(w t); altitude bob z = B sin(w' t).
  const double A = 10.0, B = 3.0, wl = 2 * kPi / 20, wz = 2 * kPi / 17;
  const Eigen::Vector3d a_world(0, -A * wl * wl * std::sin(wl * t), -B * wz * wz * std::sin(wz * t));
  out.p_world = Eigen::Vector3d(speed_ * t, A * std::sin(wl * t), B * std::sin(wz * t));
  out.f_imu = out.R_world_imu.transpose() * (a_world + Eigen::Vector3d(0, 0, g_));
  return out;
}

}  // namespace panoptes::sim
