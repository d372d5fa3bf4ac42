// Analytic IMU trajectories (no finite differences): attitude, body angular rate and specific
// force are closed-form functions of time. World frame: z up, gravity (0, 0, -g).
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace panoptes::sim {

struct ImuTruth {
  double t_s = 0;
  Eigen::Matrix3d R_world_imu = Eigen::Matrix3d::Identity();
  Eigen::Vector3d omega_imu = Eigen::Vector3d::Zero();  // rad/s, IMU frame
  Eigen::Vector3d f_imu = Eigen::Vector3d::Zero();      // specific force, m/s^2, IMU frame
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();    // position, m (0 for the trajectories that do not translate)
};

class ImuTrajectory {
 public:
  virtual ~ImuTrajectory() = default;
  virtual ImuTruth At(double t_s) const = 0;
  virtual double Duration() const = 0;
};

// Piecewise rotations about body axes with a raised-cosine rate profile (zero rate at both ends,
// mean rate = angle / duration), holding still in between. The IMU does not translate.
class SegmentTrajectory : public ImuTrajectory {
 public:
  struct Segment {
    double duration_s;
    Eigen::Vector3d axis_imu;  // unit rotation axis in the IMU frame (ignored when angle = 0)
    double angle_rad;          // 0 = hold still
  };
  SegmentTrajectory(const Eigen::Matrix3d& R_world_imu_start, std::vector<Segment> segments, double gravity);
  ImuTruth At(double t_s) const override;
  double Duration() const override { return t_end_.empty() ? 0 : t_end_.back(); }
  // [t0, t1] of segment i.
  std::pair<double, double> SegmentTime(size_t i) const { return {i ? t_end_[i - 1] : 0.0, t_end_[i]}; }
  const std::vector<Segment>& segments() const { return segments_; }

 private:
  std::vector<Segment> segments_;
  std::vector<double> t_end_;
  std::vector<Eigen::Matrix3d> R_start_;
  double g_;
};

// Still at one attitude.
std::unique_ptr<SegmentTrajectory> MakeStatic(const Eigen::Matrix3d& R_world_imu, double duration_s, double gravity);
// 6-position jig: each IMU axis up and down in turn, hold_s each, move_s between; the faces are
// off by `jig_error_rad` (a fixed, seeded small rotation per face).
std::unique_ptr<SegmentTrajectory> MakeJig6(double hold_s, double move_s, double jig_error_rad, uint64_t seed,
                                            double gravity);
// Tumble for the arbitrary-positions accelerometer calibration (docs/method.md 2): hold_s still, then
// `rotations` times a turn of 60-150 deg about a random axis (move_s) and hold_s still; seeded.
std::unique_ptr<SegmentTrajectory> MakeTumble(int rotations, double hold_s, double move_s, uint64_t seed, double gravity);
// 3-axis turntable on a level surface (docs/method.md 3): for each axis, turn `turn_rad` at mean rate
// rate_rad_s clockwise, hold, turn back, hold.
std::unique_ptr<SegmentTrajectory> MakeTurntable(double rate_rad_s, double turn_rad, double hold_s, double gravity);

// Low flight: forward along world x at speed_mps, weaving laterally (10 m, 20 s period) and in
// height (3 m, 17 s), with roll and pitch oscillations (ZYX Euler yaw/pitch/roll; analytic
// rates), specific force including the weave's accelerations. Body (the "IMU" of At) frame:
// x forward, y left, z up.
class FlightTrajectory : public ImuTrajectory {
 public:
  // The first ground_s seconds the aircraft stands still at the weave's initial attitude (a
  // pre-flight rest: where a MEMS gyro's bias of this power-on is measured); the weave follows
  // (starting at its speed: the step in velocity is not in the specific force).
  FlightTrajectory(double duration_s, double gravity, double ground_s = 0, double speed_mps = 0)
      : duration_(duration_s), g_(gravity), ground_(ground_s), speed_(speed_mps) {}
  ImuTruth At(double t_s) const override;
  double Duration() const override { return duration_; }
  double ground_s() const { return ground_; }

 private:
  ImuTruth Weave(double t_s) const;
  double duration_, g_, ground_, speed_;
};

}  // namespace panoptes::sim
