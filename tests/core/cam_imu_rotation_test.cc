// Camera-IMU rotation (docs/method.md 5): the paper's least squares, the sign-aligned average and
// Markley's optimal average against the truth, with quaternions of either sign.
#include "core/calib/cam_imu_rotation.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/imu/accel_calibration.h"
#include "core/imu/gyro_attitude.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {


double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle() / kDeg;
}

Eigen::Quaterniond Small(std::mt19937_64* g, double sigma_rad) {
  std::normal_distribution<double> N(0, sigma_rad);
  const Eigen::Vector3d w(N(*g), N(*g), N(*g));
  return w.norm() > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) : Eigen::Quaterniond::Identity();
}

Eigen::Quaterniond Random(std::mt19937_64* g) {
  std::normal_distribution<double> N(0, 1);
  return Eigen::Quaterniond(N(*g), N(*g), N(*g), N(*g)).normalized();
}

// M positions of a rig with a known mounting rotation; the camera's pose and the IMU attitude
// carry independent noise of `sigma` rad per axis.
struct Scene {
  Eigen::Quaterniond q_cam_imu;
  std::vector<CamImuObservation> obs;
  Scene(int M, double sigma, uint64_t seed) {
    std::mt19937_64 g(seed);
    q_cam_imu = Eigen::Quaterniond(Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
    const Eigen::Quaterniond q_world_cam0 = Random(&g);  // the rig, fixed
    for (int n = 0; n < M; ++n) {
      const Eigen::Quaterniond q_world_target = Random(&g);
      const Eigen::Quaterniond q_cam_target = q_world_cam0.conjugate() * q_world_target;
      const Eigen::Quaterniond q_world_imu = q_world_cam0 * q_cam_imu;
      obs.push_back({(q_cam_target * Small(&g, sigma)).normalized(), q_world_target,
                     (q_world_imu * Small(&g, sigma)).normalized()});
    }
  }
};

TEST(CamImuRotation, ExactDataGiveTheTruthToEveryEstimator) {
  const Scene s(10, 0.0, 1);
  const auto r = EstimateCamImuRotation(s.obs);
  EXPECT_EQ(r.positions, 10);
  for (const auto* e : {&r.paper, &r.sign_aligned, &r.optimal}) {
    EXPECT_LT(AngleDeg(e->q_cam_imu, s.q_cam_imu), 1e-9);
    EXPECT_LT(e->residual_rms_deg, 1e-9);
  }
}

// Eq. (9): L(q) p = q . p in [w x y z].
TEST(CamImuRotation, LeftMultiplicationMatrixIsTheQuaternionProduct) {
  std::mt19937_64 g(2);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Quaterniond a = Random(&g), b = Random(&g), ab = a * b;
    const Eigen::Vector4d got = LeftMultiplicationMatrix(a) * Eigen::Vector4d(b.w(), b.x(), b.y(), b.z());
    EXPECT_LT((got - Eigen::Vector4d(ab.w(), ab.x(), ab.y(), ab.z())).norm(), 1e-12);
  }
}

// q and -q are one rotation; a filter's output may deliver either. With half the IMU
// quaternions negated, the paper's average falls apart and says so; the sign-aligned and the
// optimal estimators do not change at all.
TEST(CamImuRotation, MixedSignsBreakThePapersFormOnly) {
  Scene s(10, 0.05 * kDeg, 3);
  const auto clean = EstimateCamImuRotation(s.obs);
  for (size_t n = 0; n < s.obs.size(); n += 2) s.obs[n].q_world_imu.coeffs() *= -1;
  const auto mixed = EstimateCamImuRotation(s.obs);
  EXPECT_GT(AngleDeg(mixed.paper.q_cam_imu, s.q_cam_imu), 10.0);
  EXPECT_FALSE(mixed.message.empty());
  EXPECT_TRUE(clean.message.empty());
  EXPECT_LT(AngleDeg(mixed.sign_aligned.q_cam_imu, clean.sign_aligned.q_cam_imu), 1e-9);
  EXPECT_LT(AngleDeg(mixed.optimal.q_cam_imu, clean.optimal.q_cam_imu), 1e-9);
  EXPECT_LT(AngleDeg(mixed.optimal.q_cam_imu, s.q_cam_imu), 0.05);
}

// Monte Carlo at M = 10 and 0.05 deg per axis of noise on each source: the optimal estimate's
// error spread matches its reported std within +-25 % (the bound), per axis.
TEST(CamImuRotation, ReportedStdMatchesTheSpread) {
  constexpr int kTrials = 400;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), reported = Eigen::Vector3d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    const Scene s(10, 0.05 * kDeg, 100 + t);
    const auto r = EstimateCamImuRotation(s.obs);
    const Eigen::AngleAxisd d(s.q_cam_imu.conjugate() * r.optimal.q_cam_imu);
    const Eigen::Vector3d w = d.angle() * d.axis() / kDeg;
    sq += w.cwiseAbs2();
    reported += r.optimal.std_deg;
  }
  for (int i = 0; i < 3; ++i) {
    const double spread = std::sqrt(sq[i] / kTrials), sd = reported[i] / kTrials;
    EXPECT_GT(spread / sd, 0.75) << "axis " << i;
    EXPECT_LT(spread / sd, 1.25) << "axis " << i;
  }
}

// The levelling's uncertainty enters the std: every position is levelled (eq. 4) from the same
// calibrated accelerometer, so the calibration's error tilts them all alike and no number of
// positions averages it out. Each trial's calibration is the truth plus an error drawn from its
// covariance; the spread of the optimal estimate matches the reported std within +-25 % (per
// axis carrying at least a tenth of the total), and the positions' scatter alone is too small.
TEST(CamImuRotation, ReportedStdIncludesTheLevellingUncertainty) {
  constexpr int kTrials = 120, kM = 10;
  std::mt19937_64 g(31);
  const Eigen::Quaterniond q_cam_imu(Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
  imu::AccelCalibration truth;
  truth.bias = Eigen::Vector3d(0.012, -0.02, 0.015);
  truth.scale = Eigen::Vector3d(1.002, 0.998, 1.001);
  truth.misalignment(0, 1) = 1e-3, truth.misalignment(0, 2) = -5e-4, truth.misalignment(1, 2) = 8e-4;
  // A |g| fit's covariance, order of magnitude: bias 2 mg, scale 1e-3, misalignment 5e-4, with
  // bias-scale correlations.
  Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity();
  std::normal_distribution<double> N(0, 1);
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < i; ++j) A(i, j) = 0.3 * N(g);
  const Eigen::Matrix<double, 9, 1> sd = (Eigen::Matrix<double, 9, 1>() << 2e-3, 2e-3, 2e-3, 1e-3, 1e-3, 1e-3, 5e-4, 5e-4, 5e-4).finished();
  const Eigen::Matrix<double, 9, 9> L = sd.asDiagonal() * A;
  const Eigen::Matrix<double, 9, 9> cov = L * L.transpose();
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), reported = sq, scatter = sq;
  for (int t = 0; t < kTrials; ++t) {
    // The positions: the rig tilted up to 35 deg (yaw 0: the level frame has the IMU's heading),
    // the target's known attitude, the camera's view of it (0.003 deg noise), the IMU's mean
    // reading at rest (0.1 mg noise).
    std::vector<Eigen::Vector3d> readings;
    std::vector<Eigen::Quaterniond> q_cam_target, q_world_target;
    std::uniform_real_distribution<double> U(-35 * kDeg, 35 * kDeg);
    for (int n = 0; n < kM; ++n) {
      const Eigen::Quaterniond q_world_imu(Eigen::AngleAxisd(U(g), Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(U(g), Eigen::Vector3d::UnitX()));
      const Eigen::Quaterniond q_wt = Random(&g);
      q_world_target.push_back(q_wt);
      q_cam_target.push_back(Small(&g, 0.003 * kDeg) * q_cam_imu * q_world_imu.conjugate() * q_wt);
      const Eigen::Vector3d f = q_world_imu.conjugate() * Eigen::Vector3d::UnitZ();
      readings.push_back(truth.bias + truth.misalignment * truth.scale.cwiseProduct(f) + 1e-4 * Eigen::Vector3d(N(g), N(g), N(g)));
    }
    Eigen::Matrix<double, 9, 1> z;
    for (int i = 0; i < 9; ++i) z[i] = N(g);
    const imu::AccelCalibration estimated = truth.Moved(L * z);
    auto observe = [&](const Eigen::VectorXd& d) {
      std::vector<CamImuObservation> obs;
      for (int n = 0; n < kM; ++n) {
        imu::MahonyFilter level;
        level.Initialise((d.size() ? estimated.Moved(d) : estimated).Apply(readings[size_t(n)]));
        obs.push_back({q_cam_target[size_t(n)], q_world_target[size_t(n)], level.q_world_imu()});
      }
      return obs;
    };
    auto s = EstimateCamImuRotation(observe(Eigen::VectorXd()));
    AddLevellingUncertainty(&s, observe, cov);
    Eigen::Quaterniond d = q_cam_imu.conjugate() * s.optimal.q_cam_imu;
    if (d.w() < 0) d.coeffs() = -d.coeffs();
    const Eigen::AngleAxisd e(d);
    sq += (e.angle() * e.axis() / kDeg).cwiseAbs2();
    reported += s.optimal.std_deg.cwiseAbs2();
    scatter += s.optimal.scatter_std_deg.cwiseAbs2();
  }
  const double total = std::sqrt(reported.sum() / kTrials);
  double worst_scatter_ratio = 0;
  for (int i = 0; i < 3; ++i) {
    const double spread = std::sqrt(sq[i] / kTrials), sdi = std::sqrt(reported[i] / kTrials), sc = std::sqrt(scatter[i] / kTrials);
    std::printf("  axis %d: spread %.4f deg, reported %.4f (ratio %.2f), scatter alone %.4f (ratio %.2f)\n", i, spread, sdi,
                spread / sdi, sc, spread / sc);
    worst_scatter_ratio = std::max(worst_scatter_ratio, spread / sc);
    if (sdi < 0.1 * total) continue;
    EXPECT_GT(spread / sdi, 0.75) << "axis " << i;
    EXPECT_LT(spread / sdi, 1.25) << "axis " << i;
  }
  EXPECT_GT(worst_scatter_ratio, 1.25);  // the scatter-only std is the one that was too small
}

TEST(CamImuRotation, BadInputIsAnError) {
  EXPECT_THROW(EstimateCamImuRotation({}), InputError);
  Scene s(3, 0.0, 4);
  s.obs[1].q_world_imu.coeffs() *= 2;
  EXPECT_THROW(EstimateCamImuRotation(s.obs), InputError);
}

}  // namespace
}  // namespace panoptes::calib
