// The calibration back-end's shared pieces: SE(3) pose blocks, the covariance, the validity
// domain of the camera model and its batched calls.
#include <cmath>
#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "core/camera/brown_conrady.h"
#include "core/estimation/covariance.h"
#include "core/estimation/pose_block.h"

namespace panoptes::estimation {
namespace {

TEST(PoseBlock, RoundTripsAndTransformsLikeThePose) {
  std::mt19937_64 g(3);
  std::normal_distribution<double> N(0, 1);
  for (int i = 0; i < 100; ++i) {
    geometry::Pose T = geometry::Pose::Identity();
    T.linear() = Eigen::AngleAxisd(3 * N(g), Eigen::Vector3d(N(g), N(g), N(g)).normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(N(g), N(g), N(g));
    const PoseBlock b = PoseBlock::FromPose(T);
    EXPECT_LT((b.ToPose().matrix() - T.matrix()).norm(), 1e-12);
    const Eigen::Vector3d p(N(g), N(g), N(g));
    Eigen::Vector3d q;
    TransformPoint(b.data(), p.data(), q.data());
    EXPECT_LT((q - T * p).norm(), 1e-12);
  }
}

// A line fit y = a + b x with known noise: the covariance is (X^T X)^-1 sigma^2 exactly.
struct LineResidual {
  double x, y;
  template <typename T>
  bool operator()(const T* ab, T* r) const {
    r[0] = T(y) - ab[0] - ab[1] * T(x);
    return true;
  }
};

TEST(Covariance, EqualsTheLinearLeastSquaresFormula) {
  std::mt19937_64 g(5);
  std::normal_distribution<double> N(0, 0.3);
  double ab[2] = {0, 0};
  ceres::Problem problem;
  Eigen::Matrix2d XtX = Eigen::Matrix2d::Zero();
  for (int i = 0; i < 50; ++i) {
    const double x = 0.1 * i;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(new LineResidual{x, 1 + 2 * x + N(g)}),
                             nullptr, ab);
    XtX += Eigen::Vector2d(1, x) * Eigen::Vector2d(1, x).transpose();
  }
  ceres::Solver::Options so;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  const auto c = EstimateCovariance(problem, {ab}, CovarianceOptions{});
  ASSERT_TRUE(c.ok) << c.message;
  EXPECT_EQ(c.residuals, 50);
  EXPECT_EQ(c.free_parameters, 2);
  const Eigen::Matrix2d expected = XtX.inverse() * c.residual_variance;
  EXPECT_LT((c.matrix - expected).norm(), 1e-10 * expected.norm());
  EXPECT_NEAR(c.residual_variance, 0.09, 0.05);  // sigma^2 = 0.3^2 from 48 dof
}

// y = (a + b) x: a and b are not separately determined. The covariance says so; no NaN sds.
struct SumResidual {
  double x, y;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = T(y) - (a[0] + b[0]) * T(x);
    return true;
  }
};

TEST(Covariance, RankDeficiencyIsAReportedFailure) {
  double a = 0.5, b = 0.5;
  ceres::Problem problem;
  for (int i = 1; i <= 10; ++i)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SumResidual, 1, 1, 1>(new SumResidual{double(i), 2.0 * i + 0.01 * (i % 3)}),
                             nullptr, &a, &b);
  ceres::Solver::Options so;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  const auto c = EstimateCovariance(problem, {&a, &b}, CovarianceOptions{});
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.message.find("not determined"), std::string::npos) << c.message;
}

}  // namespace
}  // namespace panoptes::estimation

namespace panoptes::camera {
namespace {

// The fold radius found by brute force: the first r^2 where d r_d / d r <= 0.
bool MonotoneBruteForce(const double* params, double r2) {
  const double k1 = params[4], k2 = params[5], k3 = params[8];
  for (int i = 0; i <= 20000; ++i) {
    const double s = r2 * i / 20000.0;
    if (1 + 3 * k1 * s + 5 * k2 * s * s + 7 * k3 * s * s * s <= 0) return false;
  }
  return true;
}

TEST(CameraDomain, MonotoneZoneMatchesBruteForce) {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> k(-1, 1), rr(0, 4);
  int disagreements = 0, folds = 0;
  for (int i = 0; i < 20000; ++i) {
    const auto m = CameraModel::FromPinhole(640, 480, 500, 500, 320, 240, {0.6 * k(g), 0.4 * k(g), 0, 0, 0.3 * k(g)});
    const double r2 = rr(g);
    const bool exact = BrownConrady::RadialMonotoneUpTo(m.params.data(), r2);
    const bool brute = MonotoneBruteForce(m.params.data(), r2);
    folds += !brute;
    // Brute force samples the interval: it can miss a fold narrower than its step.
    disagreements += exact != brute;
  }
  EXPECT_GT(folds, 2000);  // the sweep does exercise folding lenses
  EXPECT_LE(disagreements, 5);
}

// OpenCV's tutorial lens (k1 -0.42, k2 0.51, k3 -0.58) folds back at r ~ 1.0: a point at 60
// degrees off axis would project into the image; the model reports it invalid instead.
TEST(CameraDomain, FoldedBackPointsAreNotProjected) {
  const auto m = CameraModel::FromPinhole(640, 480, 657.5, 657.5, 319.5, 239.5, {-0.418, 0.507, 0, 0, -0.578});
  Eigen::Vector2d uv;
  EXPECT_TRUE(m.Project(Eigen::Vector3d(0.5, 0.3, 1), &uv));
  const Eigen::Vector3d far(std::tan(60 * M_PI / 180), 0, 1);
  double raw[2];
  ASSERT_TRUE(BrownConrady::Project(m.params.data(), far.data(), raw));
  EXPECT_LT(raw[0], 640) << "the raw polynomial folds this point back into the frame";
  EXPECT_FALSE(m.Project(far, &uv));
  EXPECT_FALSE(m.Project(Eigen::Vector3d(0.1, 0.1, -1), &uv));  // behind
  // Batched calls agree with single calls.
  std::vector<Eigen::Vector3d> p = {{0.5, 0.3, 1}, far, {0.1, 0.1, -1}, {-0.2, 0.4, 2}};
  std::vector<Eigen::Vector2d> q(p.size());
  std::vector<std::uint8_t> valid(p.size());
  EXPECT_EQ(m.ProjectMany(p, q, valid), 2u);
  for (size_t i = 0; i < p.size(); ++i) {
    Eigen::Vector2d one;
    EXPECT_EQ(bool(valid[i]), m.Project(p[i], &one));
    if (valid[i]) EXPECT_EQ(q[i], one);
  }
  std::vector<Eigen::Vector3d> rays(q.size());
  std::vector<Eigen::Vector2d> pix = {q[0], q[3]};
  std::vector<std::uint8_t> ok(2);
  EXPECT_EQ(m.UnprojectMany(pix, rays, ok), 2u);
  EXPECT_LT((rays[0] - p[0].normalized()).norm(), 1e-9);
}

}  // namespace
}  // namespace panoptes::camera
