// Camera-pair extrinsics (issue 8): a VIS and an LWIR camera 0.3 m apart, rotated 20 deg, see
// the board together; the relative pose is recovered and its reported std matches the Monte
// Carlo spread within +-25 % (the bound).
#include "core/calib/camera_pair.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "core/calib/chessboard.h"
#include "core/calib/intrinsics.h"
#include "core/common/error.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {


struct PairScene {
  camera::CameraModel a = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1399.2, 641.3, 509.8, {-0.28, 0.11, 4e-4, -3e-4, -0.02});
  camera::CameraModel b = camera::CameraModel::FromPinhole(640, 512, 780, 779.5, 318.2, 258.7, {-0.22, 0.09, 3e-4, 1e-4, -0.01});
  geometry::Pose T_a_b = geometry::Pose::Identity();
  std::vector<PairView> pairs;
  PairScene(double noise_px, uint64_t seed) {
    T_a_b.linear() = Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d(0.1, 1, 0.05).normalized()).toRotationMatrix();
    T_a_b.translation() = Eigen::Vector3d(0.3, 0.01, -0.02);
    std::mt19937_64 g(seed);
    std::normal_distribution<double> N(0, noise_px);
    std::uniform_real_distribution<double> U(-1, 1);
    const auto object = ChessboardObjectPoints(9, 6, 0.1);
    const Eigen::Vector3d centre(0.4, 0.25, 0);
    while (pairs.size() < 12) {
      // Boards in the overlap, ~3 m ahead of camera a, turned toward b's side.
      geometry::Pose T_a_target = geometry::Pose::Identity();
      T_a_target.linear() = (Eigen::AngleAxisd(0.5 * U(g), Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(0.3 + 0.4 * U(g), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.3 * U(g), Eigen::Vector3d::UnitZ())).toRotationMatrix();
      T_a_target.translation() = Eigen::Vector3d(0.5 + 0.3 * U(g), 0.3 * U(g), 3 + 0.4 * U(g)) - T_a_target.linear() * centre;
      const geometry::Pose T_b_target = T_a_b.inverse() * T_a_target;
      PairView pv{{"a" + std::to_string(pairs.size()), object, {}}, {"b" + std::to_string(pairs.size()), object, {}}};
      bool inside = true;
      for (const auto& p : object) {
        Eigen::Vector2d qa, qb;
        inside &= a.Project(T_a_target * p, &qa) && b.Project(T_b_target * p, &qb) && qa.x() > 0 && qa.y() > 0 &&
                  qa.x() < a.width - 1 && qa.y() < a.height - 1 && qb.x() > 0 && qb.y() > 0 && qb.x() < b.width - 1 &&
                  qb.y() < b.height - 1;
        pv.a.image_points.push_back(qa + Eigen::Vector2d(N(g), N(g)));
        pv.b.image_points.push_back(qb + Eigen::Vector2d(N(g), N(g)));
      }
      if (inside) pairs.push_back(pv);
    }
  }
};

// Error of T_est against T_true as [rotation vector (deg), translation (m)] of T_est T_true^-1
// on the left, as the covariance is parametrised.
Eigen::Matrix<double, 6, 1> PoseError(const geometry::Pose& est, const geometry::Pose& truth) {
  const Eigen::AngleAxisd d(est.linear() * truth.linear().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = d.angle() * d.axis() / kDeg;
  e.tail<3>() = est.translation() - truth.translation();
  return e;
}

TEST(CameraPair, ExactCornersGiveTheTruth) {
  const PairScene s(0.0, 1);
  const auto r = CalibrateCameraPair(s.a, s.b, s.pairs);
  EXPECT_LT(PoseError(r.T_a_b, s.T_a_b).head<3>().norm(), 1e-7);
  EXPECT_LT(PoseError(r.T_a_b, s.T_a_b).tail<3>().norm(), 1e-8);
  EXPECT_LT(r.rms_px, 1e-6);
  EXPECT_EQ(r.pairs_used, 12);
}

TEST(CameraPair, ReportedStdMatchesTheSpread) {
  constexpr int kTrials = 100;
  Eigen::Matrix<double, 6, 1> sq = Eigen::Matrix<double, 6, 1>::Zero(), reported = Eigen::Matrix<double, 6, 1>::Zero();
  for (int t = 0; t < kTrials; ++t) {
    const PairScene s(0.1, 100 + t);
    const auto r = CalibrateCameraPair(s.a, s.b, s.pairs);
    ASSERT_TRUE(r.covariance_ok) << r.covariance_message;
    const auto e = PoseError(r.T_a_b, s.T_a_b);
    sq += e.cwiseAbs2();
    reported.head<3>() += r.rot_std_deg;
    reported.tail<3>() += r.t_std_m;
  }
  for (int i = 0; i < 6; ++i) {
    const double spread = std::sqrt(sq[i] / kTrials), sd = reported[i] / kTrials;
    EXPECT_GT(spread / sd, 0.75) << "component " << i;
    EXPECT_LT(spread / sd, 1.25) << "component " << i;
  }
}

// The intrinsics' uncertainty enters T_a_b's: each trial's cameras are the truth plus an error
// drawn from their calibration's covariance (here that of a calibration from views like these);
// given the covariance, the reported std matches the spread of T_a_b within +-25 %; without it
// the std holds the corner noise alone and the spread exceeds it.
TEST(CameraPair, ReportedStdIncludesTheIntrinsicsUncertainty) {
  constexpr int kTrials = 100;
  constexpr int kN = camera::BrownConrady::kNumParams;
  // Covariances of the two cameras' intrinsics from a calibration on 12 views each (0.2 px).
  const PairScene cal(0.2, 77);
  std::vector<CalibrationView> va, vb;
  for (const auto& p : cal.pairs) va.push_back(p.a), vb.push_back(p.b);
  const auto ia = CalibrateIntrinsics(va, cal.a.width, cal.a.height, IntrinsicsOptions{});
  const auto ib = CalibrateIntrinsics(vb, cal.b.width, cal.b.height, IntrinsicsOptions{});
  ASSERT_TRUE(ia.covariance_ok && ib.covariance_ok);
  auto draw = [](const camera::CameraModel& truth, const estimation::IntrinsicsCovariance& cov, std::mt19937_64* g) {
    const Eigen::SelfAdjointEigenSolver<estimation::IntrinsicsCovariance> eig(cov);
    std::normal_distribution<double> N(0, 1);
    Eigen::Matrix<double, kN, 1> z;
    for (int i = 0; i < kN; ++i) z[i] = N(*g) * std::sqrt(std::max(0.0, eig.eigenvalues()[i]));
    const Eigen::Matrix<double, kN, 1> d = eig.eigenvectors() * z;
    auto p = truth.params;
    for (int i = 0; i < kN; ++i) p[i] += d[i];
    return camera::CameraModel::FromPinhole(truth.width, truth.height, p[0], p[1], p[2], p[3], {p[4], p[5], p[6], p[7], p[8]});
  };
  std::mt19937_64 g(2024);
  Eigen::Matrix<double, 6, 1> sq = Eigen::Matrix<double, 6, 1>::Zero(), with = sq, without = sq;
  for (int t = 0; t < kTrials; ++t) {
    const PairScene s(0.1, 500 + t);
    const auto a = draw(s.a, ia.covariance, &g), b = draw(s.b, ib.covariance, &g);
    CameraPairOptions po;
    po.intrinsics_covariance_a = ia.covariance;
    po.intrinsics_covariance_b = ib.covariance;
    const auto r = CalibrateCameraPair(a, b, s.pairs, po);
    ASSERT_TRUE(r.covariance_ok) << r.covariance_message;
    EXPECT_EQ(r.uncertainty_sources, "corners+intrinsics");
    const auto r0 = CalibrateCameraPair(a, b, s.pairs);
    EXPECT_EQ(r0.uncertainty_sources, "corners");
    sq += PoseError(r.T_a_b, s.T_a_b).cwiseAbs2();
    with.head<3>() += r.rot_std_deg.cwiseAbs2(), with.tail<3>() += r.t_std_m.cwiseAbs2();
    without.head<3>() += r0.rot_std_deg.cwiseAbs2(), without.tail<3>() += r0.t_std_m.cwiseAbs2();
  }
  double worst_without = 0;
  for (int i = 0; i < 6; ++i) {
    const double spread = std::sqrt(sq[i] / kTrials), sd = std::sqrt(with[i] / kTrials), sd0 = std::sqrt(without[i] / kTrials);
    std::printf("  component %d: spread %.3g, reported %.3g (ratio %.2f), corners only %.3g (ratio %.2f)\n", i, spread, sd,
                spread / sd, sd0, spread / sd0);
    EXPECT_GT(spread / sd, 0.75) << "component " << i;
    EXPECT_LT(spread / sd, 1.25) << "component " << i;
    worst_without = std::max(worst_without, spread / sd0);
  }
  EXPECT_GT(worst_without, 1.25);  // the corners-only std is the one that was too small
}

// A view whose detection in camera b is numbered from the other end of the board (the 180 deg
// ambiguity of a chessboard) is left out, named, and the others still give the truth; when no
// two views agree the pair is refused.
TEST(CameraPair, AnInconsistentlyNumberedViewIsLeftOut) {
  PairScene s(0.0, 2);
  std::reverse(s.pairs[4].b.image_points.begin(), s.pairs[4].b.image_points.end());
  const auto r = CalibrateCameraPair(s.a, s.b, s.pairs);
  ASSERT_EQ(r.views_rejected.size(), 1u);
  EXPECT_EQ(r.rejected_index, std::vector<size_t>{4});
  EXPECT_NE(r.views_rejected[0].find("a4 / b4"), std::string::npos) << r.views_rejected[0];
  EXPECT_EQ(r.pairs_used, 11);
  EXPECT_LT(PoseError(r.T_a_b, s.T_a_b).head<3>().norm(), 1e-7);
  PairScene t(0.0, 3);
  std::reverse(t.pairs[1].b.image_points.begin(), t.pairs[1].b.image_points.end());
  EXPECT_THROW(CalibrateCameraPair(t.a, t.b, {t.pairs[0], t.pairs[1]}), InputError);
}

TEST(CameraPair, TooFewPairsIsAnError) {
  const PairScene s(0.1, 3);
  EXPECT_THROW(CalibrateCameraPair(s.a, s.b, {s.pairs[0]}), InputError);
}

}  // namespace
}  // namespace panoptes::calib
