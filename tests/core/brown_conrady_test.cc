#include "core/camera/brown_conrady.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <ceres/jet.h>
#include <gtest/gtest.h>

namespace panoptes::camera {
namespace {

// Random lenses from near-pinhole to strong barrel / pincushion, with tangential terms.
std::vector<CameraModel> RandomCameras(int n, std::mt19937* g) {
  std::uniform_real_distribution<double> f(300, 2500), k1(-0.35, 0.25), k2(-0.1, 0.15), p(-1e-3, 1e-3),
      k3(-0.05, 0.05), off(-20, 20);
  std::vector<CameraModel> cams;
  for (int i = 0; i < n; ++i) {
    const double fx = f(*g);
    cams.push_back(CameraModel::FromPinhole(1280, 1024, fx, fx * (1 + 1e-3 * off(*g) / 20), 639.5 + off(*g),
                                            511.5 + off(*g), {k1(*g), k2(*g), p(*g), p(*g), k3(*g)}));
  }
  return cams;
}

TEST(BrownConrady, UnprojectProjectRoundTripBelow1e9Pixels) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> U(0, 1);
  int tested = 0;
  for (const auto& cam : RandomCameras(50, &g)) {
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector2d uv(U(g) * cam.width - 0.5, U(g) * cam.height - 0.5);
      Eigen::Vector3d ray;
      if (!cam.Unproject(uv, &ray)) continue;  // outside the invertible domain of a strong lens
      Eigen::Vector2d back;
      ASSERT_TRUE(cam.Project(ray, &back));
      EXPECT_LT((back - uv).norm(), 1e-9) << "at " << uv.transpose();
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      ++tested;
    }
  }
  EXPECT_GT(tested, 90000);  // the domain check must not hide most of the frame
}

TEST(BrownConrady, ProjectRejectsPointsBehindTheCamera) {
  const auto cam = CameraModel::FromPinhole(640, 480, 500, 500, 320, 240);
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.1, 0.1, -1.0), &uv));
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.1, 0.1, 0.0), &uv));
  ASSERT_TRUE(cam.Project(Eigen::Vector3d(0.2, -0.1, 2.0), &uv));
  EXPECT_DOUBLE_EQ(uv.x(), 320 + 500 * 0.1);  // pinhole: u = fx x/z + cx
  EXPECT_DOUBLE_EQ(uv.y(), 240 - 500 * 0.05);
}

TEST(BrownConrady, DistortJacobianMatchesCentralDifferences) {
  std::mt19937 g(11);
  std::uniform_real_distribution<double> U(-0.6, 0.6);
  for (const auto& cam : RandomCameras(30, &g)) {
    for (int i = 0; i < 50; ++i) {
      const double xn[2] = {U(g), U(g)};
      double J[4];
      BrownConrady::DistortJacobian(cam.params.data(), xn, J);
      const double h = 1e-6;
      for (int c = 0; c < 2; ++c) {
        double a[2] = {xn[0], xn[1]}, b[2] = {xn[0], xn[1]}, fa[2], fb[2];
        a[c] += h;
        b[c] -= h;
        BrownConrady::Distort(cam.params.data(), a, fa);
        BrownConrady::Distort(cam.params.data(), b, fb);
        for (int r = 0; r < 2; ++r) EXPECT_NEAR(J[2 * r + c], (fa[r] - fb[r]) / (2 * h), 1e-7);
      }
    }
  }
}

// The templated Project differentiates with ceres::Jet: compare its derivatives with respect to
// the point and to every parameter against central differences.
TEST(BrownConrady, JetProjectDerivativesMatchCentralDifferences) {
  using Jet = ceres::Jet<double, 12>;
  std::mt19937 g(13);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  for (const auto& cam : RandomCameras(20, &g)) {
    const double p[3] = {U(g), U(g), 2.0 + U(g)};
    Jet jp[3], jparams[9], juv[2];
    for (int i = 0; i < 3; ++i) jp[i] = Jet(p[i], i);
    for (int i = 0; i < 9; ++i) jparams[i] = Jet(cam.params[i], 3 + i);
    ASSERT_TRUE(BrownConrady::Project(jparams, jp, juv));
    for (int k = 0; k < 12; ++k) {
      double pa[3] = {p[0], p[1], p[2]}, pb[3] = {p[0], p[1], p[2]};
      auto qa = cam.params, qb = cam.params;
      const double h = k < 3 ? 1e-6 : 1e-7 * std::max(1.0, std::abs(cam.params[k - 3]));
      if (k < 3) { pa[k] += h; pb[k] -= h; } else { qa[k - 3] += h; qb[k - 3] -= h; }
      double ua[2], ub[2];
      BrownConrady::Project(qa.data(), pa, ua);
      BrownConrady::Project(qb.data(), pb, ub);
      for (int r = 0; r < 2; ++r) {
        const double numeric = (ua[r] - ub[r]) / (2 * h);
        EXPECT_NEAR(juv[r].v[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "derivative " << k;
      }
    }
  }
}

TEST(BrownConrady, UndistortReportsFoldedLensMap) {
  // k1 = -1: r_d = r (1 - r^2) folds at r = 1/sqrt(3); beyond the fold there is no physical ray.
  const auto cam = CameraModel::FromPinhole(1000, 1000, 500, 500, 500, 500, {-1.0, 0, 0, 0, 0});
  Eigen::Vector3d ray;
  EXPECT_TRUE(cam.Unproject(Eigen::Vector2d(600, 500), &ray));
  EXPECT_FALSE(cam.Unproject(Eigen::Vector2d(500 + 0.5 * 500, 500), &ray));  // r_d = 0.5 > max 0.385
}

}  // namespace
}  // namespace panoptes::camera

namespace panoptes::camera {
namespace {

// The domain's radius found once agrees with the per-point test on either side of it.
TEST(BrownConrady, MonotoneRadiusBoundsTheDomain) {
  for (const std::array<double, 3> k : {std::array<double, 3>{-0.28, 0.11, -0.02}, {-0.42, 0.2, -0.05}, {-0.3, 0, 0}, {0.1, -0.05, 0.001}}) {
    const auto m = CameraModel::FromPinhole(1280, 1024, 1400, 1400, 640, 512, {k[0], k[1], 0, 0, k[2]});
    const double r2 = BrownConrady::MonotoneRadius2(m.params.data());
    ASSERT_TRUE(std::isfinite(r2)) << k[0];
    EXPECT_TRUE(BrownConrady::RadialMonotoneUpTo(m.params.data(), r2 * (1 - 1e-9))) << k[0];
    EXPECT_FALSE(BrownConrady::RadialMonotoneUpTo(m.params.data(), r2 * (1 + 1e-9))) << k[0];
  }
  const auto pinhole = CameraModel::FromPinhole(640, 480, 500, 500, 320, 240);
  EXPECT_TRUE(std::isinf(BrownConrady::MonotoneRadius2(pinhole.params.data())));
}

}  // namespace
}  // namespace panoptes::camera
