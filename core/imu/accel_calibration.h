// Accelerometer calibration at rest (docs/method.md 2).
//  - Known positions, eq. (1)-(2): a_t = K_a g_t + b_a + n per axis; stacked G p_a = a solved by
//    the Moore–Penrose pseudo-inverse p_a = (G^T G)^-1 G^T a, p_a = [k_x b_x k_y b_y k_z b_z].
//  - Arbitrary static positions: least squares of |K^-1 (a_t - b)| = g0 over the positions
//    (Ceres), in the paper's diagonal model or, as an option, the full model with misalignment
//    a_t = T K g_t + b with T upper-triangular unit-diagonal (imu_tk's convention).
// Readings may be in any sensor unit (e.g. raw counts); scale is sensor units per unit of g0.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace panoptes::imu {

enum class AccelModel { kDiagonal, kFull };

// One static position: the mean reading and, for the known-positions method, the gravity vector
// in the sensor frame (units of g0).
struct StaticPosition {
  double t0_s = 0, t1_s = 0;  // interval in the recording
  Eigen::Vector3d mean_reading;
  int samples = 0;
  Eigen::Vector3d gravity;  // known-positions method only
};

struct AccelCalibration {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();   // sensor units
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // sensor units per unit of g0
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Identity();  // T (identity in the diagonal model)
  Eigen::Vector3d bias_std = Eigen::Vector3d::Zero(), scale_std = Eigen::Vector3d::Zero();
  // Full covariance of the parameters [bias xyz, scale xyz, misalignment T01 T02 T12], zero
  // rows / columns for those the model holds fixed; scaled by the fit's residual variance.
  // Zero where covariance_ok is false.
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  double residual_rms = 0;  // RMS of the fit residuals (sensor units, or units of g0 for |g| fits)
  // The |g| fit's covariance failed (a parameter the positions do not determine): the sds are
  // NaN and the message says why.
  bool covariance_ok = true;
  std::string covariance_message;
  int positions = 0;

  // Calibrated specific force in units of g0 from a reading.
  Eigen::Vector3d Apply(const Eigen::Vector3d& reading) const;
  // The same calibration with its parameters moved by d (the covariance's order).
  AccelCalibration Moved(const Eigen::Matrix<double, 9, 1>& d) const;
};

// Eq. (1)-(2). Throws InputError("calibration") with fewer than 2 distinct values of g per axis.
AccelCalibration CalibrateAccelKnownPositions(const std::vector<StaticPosition>& positions);

// |g| = g0 least squares. Throws InputError("calibration") with fewer positions than parameters
// + 3 (6 -> 9 diagonal, 9 -> 12 full) or positions that do not span the sphere (judged about a
// first bias estimate, in any unit), NumericalError when the solver fails.
AccelCalibration CalibrateAccelArbitrary(const std::vector<StaticPosition>& positions, double g0, AccelModel model);

struct StaticDetectorOptions {
  // The first `init_s` seconds are static: their per-axis variance sets the noise level.
  double init_s = 2.0;
  // A window is static when every axis's variance is below threshold_factor^2 x the initial
  // variance (imu_tk uses a multiple of the initial-window variance the same way).
  double threshold_factor = 3.0;
  double window_s = 0.5;        // sliding variance window
  // Each interval is shrunk by trim_s at both ends: a low-variance window reaches into the slow
  // start and end of a motion, whose readings would bias the mean.
  double trim_s = 0.5;
  double min_interval_s = 1.0;  // shorter static stretches (after trimming) are dropped

  bool IsValid(std::string* why) const;
};

// Static intervals of a recording (t_s strictly increasing, readings in sensor units).
// Throws InputError("recording") on non-monotonic timestamps, NaN or a record shorter than init_s.
std::vector<StaticPosition> DetectStaticIntervals(const std::vector<double>& t_s,
                                                  const std::vector<Eigen::Vector3d>& readings,
                                                  const StaticDetectorOptions& options);

// For a 6-position jig with axis-aligned faces: each interval's gravity is the signed axis of its
// largest bias-free reading component, times g0. Throws InputError when two axes tie.
void AssignAxisAlignedGravity(std::vector<StaticPosition>* positions, double g0);

// The accelerometer pipeline of one recording, in one place for the CLI and the demo: detect
// the static intervals, then either eq. (1)-(2) on a jig's axis-aligned faces (kKnownPositions:
// each interval's gravity is the axis it reads most) or the |g| = g0 fit (kArbitrary).
enum class AccelMethod { kKnownPositions, kArbitrary };
struct AccelRecordOptions {
  AccelMethod method = AccelMethod::kArbitrary;
  AccelModel model = AccelModel::kDiagonal;  // kFull with kArbitrary only
  double gravity = 1.0;                      // g0 in the unit the scale is expressed per
  StaticDetectorOptions detector;

  bool IsValid(std::string* why) const;
};
struct AccelRecordSummary {
  std::vector<StaticPosition> positions;
  AccelCalibration calibration;
};
AccelRecordSummary CalibrateAccelFromRecord(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& readings,
                                            const AccelRecordOptions& options);

}  // namespace panoptes::imu
