#include "core/calib/intrinsics.h"

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Dense>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/calib/chessboard.h"
#include "core/common/error.h"
#include "core/estimation/projection_uncertainty.h"
#include "core/io/camera_yaml.h"

namespace panoptes::calib {
namespace {

const std::string kVid5 = std::string(PANOPTES_TEST_DATA_DIR) + "/opencv-vid5-points/out_camera_data.yml";

// OpenCV's tutorial calibration from points (EXPECTED.md): 8 views of a 9x6 board, square 50,
// flags FIX_ASPECT_RATIO | FIX_PRINCIPAL_POINT | ZERO_TANGENT_DIST.
TEST(Intrinsics, ReproducesOpenCvTutorialResult) {
  cv::FileStorage fs(kVid5, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat pts;
  fs["Image_points"] >> pts;
  ASSERT_EQ(pts.rows, 8);
  ASSERT_EQ(pts.cols, 54);
  std::vector<CalibrationView> views;
  const auto object = ChessboardObjectPoints(9, 6, 50.0);
  for (int v = 0; v < pts.rows; ++v) {
    CalibrationView view{"view" + std::to_string(v), object, {}};
    for (int i = 0; i < pts.cols; ++i) {
      const auto p = pts.at<cv::Vec2f>(v, i);
      view.image_points.emplace_back(p[0], p[1]);
    }
    views.push_back(view);
  }
  IntrinsicsOptions o;
  o.fix_aspect_ratio = true;
  o.fix_principal_point = true;
  o.zero_tangential = true;
  o.outlier_view_factor = 0;  // the published run kept every view
  const auto s = CalibrateIntrinsics(views, 640, 480, o);
  const double rel = 1e-3;
  EXPECT_NEAR(s.camera.fx(), 657.46697810243404, rel * 657.467);
  EXPECT_NEAR(s.camera.fy(), 657.46697810243404, rel * 657.467);
  EXPECT_DOUBLE_EQ(s.camera.cx(), 319.5);
  EXPECT_DOUBLE_EQ(s.camera.cy(), 239.5);
  const double k1 = -0.41802327018241026, k2 = 0.50715243805833121, k3 = -0.57843596847939704;
  EXPECT_NEAR(s.camera.params[4], k1, rel * std::abs(k1));
  EXPECT_NEAR(s.camera.params[5], k2, rel * std::abs(k2));
  EXPECT_EQ(s.camera.params[6], 0.0);
  EXPECT_EQ(s.camera.params[7], 0.0);
  EXPECT_NEAR(s.camera.params[8], k3, rel * std::abs(k3));
  EXPECT_NEAR(s.rms_px, 0.38441346462381665, rel * 0.3844);
  const double per_view[] = {0.504357755, 0.485754758, 0.399563968, 0.413829178,
                             0.353570908, 0.321116358, 0.274473161, 0.239761785};
  for (int v = 0; v < 8; ++v) EXPECT_NEAR(s.view_rms_px[v], per_view[v], 2e-3 * per_view[v]) << "view " << v;
}

TEST(Intrinsics, ReadsOpenCvSampleOutputAsCameraFile) {
  const auto f = io::ReadCameraYaml(kVid5);
  EXPECT_EQ(f.camera.width, 640);
  EXPECT_EQ(f.camera.height, 480);
  EXPECT_DOUBLE_EQ(f.camera.fx(), 6.5746697810243404e+002);
  EXPECT_DOUBLE_EQ(f.camera.params[8], -5.7843596847939704e-001);
  ASSERT_TRUE(f.avg_reprojection_error.has_value());
  EXPECT_DOUBLE_EQ(*f.avg_reprojection_error, 3.8441346462381665e-001);
}

// Synthetic views of a board seen by a known camera.
struct Synth {
  camera::CameraModel truth = camera::CameraModel::FromPinhole(1280, 1024, 1400.0, 1399.2, 641.3, 509.8,
                                                               {-0.28, 0.11, 4e-4, -3e-4, -0.02});
  std::vector<geometry::Pose> poses;
  std::vector<CalibrationView> views;
  explicit Synth(double noise_px, uint32_t seed, int n_views = 15, const camera::CameraModel* lens = nullptr) {
    if (lens) truth = *lens;
    std::mt19937 g(seed);
    std::normal_distribution<double> N(0, noise_px);
    std::uniform_real_distribution<double> U(-1, 1);
    const auto object = ChessboardObjectPoints(9, 6, 0.15);
    const Eigen::Vector3d centre(0.6, 0.375, 0);
    for (int k = 0; k < n_views; ++k) {
      geometry::Pose T = geometry::Pose::Identity();
      T.linear() = (Eigen::AngleAxisd(0.6 * U(g), Eigen::Vector3d::UnitX()) *
                    Eigen::AngleAxisd(0.6 * U(g), Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(0.3 * U(g), Eigen::Vector3d::UnitZ())).toRotationMatrix();
      const Eigen::Vector3d at(0.9 * U(g), 0.7 * U(g), 3.3 + 0.5 * U(g));
      T.translation() = at - T.linear() * centre;
      CalibrationView v{"synthetic" + std::to_string(k), object, {}};
      bool inside = true;
      for (const auto& p : object) {
        Eigen::Vector2d uv;
        inside &= truth.Project(T * p, &uv) && uv.x() > 0 && uv.y() > 0 && uv.x() < 1279 && uv.y() < 1023;
        v.image_points.push_back(uv + Eigen::Vector2d(N(g), N(g)));
      }
      if (!inside) { --k; continue; }
      poses.push_back(T);
      views.push_back(v);
    }
  }
};

// The Ceres solve recovers what the closed-form start (no distortion) cannot:
// exact corners are recovered to the solver's tolerances (1e-12 relative), far below any noise.
TEST(Intrinsics, RecoversTruthFromExactCorners) {
  const Synth s(0.0, 3);
  const auto r = CalibrateIntrinsics(s.views, 1280, 1024, IntrinsicsOptions{});
  EXPECT_LT(r.rms_px, 1e-8);
  EXPECT_GT(r.initial_rms_px, 1e-3);  // the distortion-free start alone does not get there
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(r.camera.params[i], s.truth.params[i], 1e-8) << "param " << i;
  for (size_t k = 0; k < s.poses.size(); ++k)
    EXPECT_LT((r.T_cam_target[k].matrix() - s.poses[k].matrix()).norm(), 1e-9);
}

// The reported standard deviations are the estimator's own uncertainty: over many noisy
// trials the spread of the error must match them (ratio 1 within sampling error of 40 trials,
// about +-11 % at 1 sigma), and the mean error must be small against them (no bias).
//
// The full covariance too: the mean Mahalanobis distance e^T Sigma^-1 e of the 9-parameter
// error is chi-square with 9 degrees of freedom (mean 9, sd of a 40-trial mean 0.67), which
// holds only when the correlations are right. And the projection uncertainty: at the frame
// centre and corner, the spread of the whole-model error |Project_est(Unproject_true(u)) - u|
// over the trials matches the predicted worst-direction projection std, in the camera frame
// and after the best-fitting camera rotation, and (mrcal's) with the point held in the boards'
// frame at 4 m and at infinity through the joint covariance of intrinsics and board poses.
TEST(Intrinsics, ErrorSpreadMatchesReportedStandardDeviations) {
  constexpr int kTrials = 40;
  const double noise = 0.1;
  std::array<double, 9> sum_sq{}, sum_err{}, sum_std{};
  double sum_mahalanobis = 0;
  const std::vector<Eigen::Vector2d> pixels = {{640, 512}, {0, 0}, {1279, 1023}};
  std::vector<Eigen::Matrix2d> model_err_cov(pixels.size(), Eigen::Matrix2d::Zero());
  std::vector<double> predicted_std(pixels.size(), 0.0);
  const std::vector<size_t> aligned_at = {0, 13 * 33 + 16, 27 * 33 - 1};  // corner, centre, corner
  std::vector<Eigen::Matrix2d> aligned_cov(aligned_at.size(), Eigen::Matrix2d::Zero());
  std::vector<double> aligned_std(aligned_at.size(), 0.0);
  std::vector<std::array<Eigen::Matrix2d, 2>> board_cov(aligned_at.size(), {Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero()});
  std::vector<std::array<double, 2>> board_std(aligned_at.size(), {0.0, 0.0});
  for (int t = 0; t < kTrials; ++t) {
    const Synth s(noise, 100 + t);
    IntrinsicsOptions o;
    o.outlier_view_factor = 0;
    const auto r = CalibrateIntrinsics(s.views, 1280, 1024, o);
    ASSERT_TRUE(r.covariance_ok);
    Eigen::Matrix<double, 9, 1> e;
    for (int i = 0; i < 9; ++i) {
      e[i] = r.camera.params[i] - s.truth.params[i];
      sum_sq[i] += e[i] * e[i];
      sum_err[i] += e[i];
      sum_std[i] += r.stddev[i];
      EXPECT_NEAR(r.stddev[i], std::sqrt(r.covariance(i, i)), 1e-15 + 1e-12 * r.stddev[i]);
    }
    sum_mahalanobis += e.dot(r.covariance.ldlt().solve(e));
    for (size_t k = 0; k < pixels.size(); ++k) {
      Eigen::Vector3d ray;
      Eigen::Vector2d q;
      ASSERT_TRUE(s.truth.Unproject(pixels[k], &ray) && r.camera.Project(ray, &q));
      model_err_cov[k] += (q - pixels[k]) * (q - pixels[k]).transpose() / kTrials;
      const double predicted = estimation::ProjectionStdPx(r.camera, r.covariance, ray);
      predicted_std[k] += predicted / kTrials;
      // The frame's grid holds the image corners: its maximum is at least theirs.
      if (k > 0) EXPECT_GE(r.projection.max_px, 0.98 * predicted);
    }
    EXPECT_EQ(r.projection.invalid, 0);
    EXPECT_GT(r.projection.max_px, r.projection.rms_px);
    // After the best camera rotation: the aligned error against the aligned std, same grid.
    const auto aligned = estimation::RotationAlignedModelError(s.truth, r.camera, 33, 27);
    estimation::ProjectionUncertaintyOptions po;
    po.cols = 33;
    po.rows = 27;
    po.frame = estimation::ProjectionUncertaintyOptions::Frame::kRotationAligned;
    const auto sd = estimation::ComputeProjectionUncertainty(r.camera, r.covariance, po);
    for (size_t k = 0; k < aligned_at.size(); ++k) {
      const auto& e = aligned.error_px[aligned_at[k]];
      aligned_cov[k] += e * e.transpose() / kTrials;
      aligned_std[k] += sd.std_px[aligned_at[k]] / kTrials;
    }
    // mrcal's: the true point of a pixel, at 4 m and at infinity, held in the boards' frame: the
    // estimate sees it through its own board poses (mean over the boards).
    ASSERT_EQ(r.joint_covariance.rows(), 9 + 6 * int(s.poses.size()));
    estimation::ProjectionUncertaintyOptions bo;
    bo.cols = 33;
    bo.rows = 27;
    const double ranges[2] = {4.0, std::numeric_limits<double>::infinity()};
    const estimation::ProjectionUncertainty bsd[2] = {
        estimation::ComputeProjectionUncertaintyWithPoses(r.camera, r.joint_covariance, r.T_cam_target, ranges[0], bo),
        estimation::ComputeProjectionUncertaintyWithPoses(r.camera, r.joint_covariance, r.T_cam_target, ranges[1], bo)};
    for (size_t k = 0; k < aligned_at.size(); ++k)
      for (int range_i = 0; range_i < 2; ++range_i) {
        const double range = ranges[range_i];
        const Eigen::Vector2d u = sd.at[aligned_at[k]];
        Eigen::Vector3d ray;
        ASSERT_TRUE(s.truth.Unproject(u, &ray));
        Eigen::Vector3d p_est = Eigen::Vector3d::Zero();
        for (size_t b = 0; b < s.poses.size(); ++b) {
          const geometry::Pose T = r.T_cam_target[b] * s.poses[b].inverse();  // estimated cam <- true cam
          p_est += (std::isfinite(range) ? Eigen::Vector3d(T * (range * ray)) : Eigen::Vector3d(T.linear() * ray)) / double(s.poses.size());
        }
        Eigen::Vector2d q;
        ASSERT_TRUE(r.camera.Project(p_est, &q));
        board_cov[k][range_i] += (q - u) * (q - u).transpose() / kTrials;
        board_std[k][range_i] += bsd[range_i].std_px[aligned_at[k]] / kTrials;
      }
  }
  for (int i = 0; i < 9; ++i) {
    const double spread = std::sqrt(sum_sq[i] / kTrials), reported = sum_std[i] / kTrials;
    EXPECT_GT(spread / reported, 0.7) << "param " << i;
    EXPECT_LT(spread / reported, 1.3) << "param " << i;
    EXPECT_LT(std::abs(sum_err[i] / kTrials), 3.0 * reported / std::sqrt(double(kTrials))) << "bias of param " << i;
  }
  EXPECT_NEAR(sum_mahalanobis / kTrials, 9.0, 3 * std::sqrt(18.0 / kTrials));
  for (size_t k = 0; k < aligned_at.size(); ++k)
    for (int range_i = 0; range_i < 2; ++range_i) {
      const double spread = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(board_cov[k][range_i]).eigenvalues()[1]);
      EXPECT_GT(spread / board_std[k][range_i], 0.7) << "board frame, grid point " << aligned_at[k] << " range " << range_i;
      EXPECT_LT(spread / board_std[k][range_i], 1.3) << "board frame, grid point " << aligned_at[k] << " range " << range_i;
    }
  for (size_t k = 0; k < aligned_at.size(); ++k) {
    const double spread = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(aligned_cov[k]).eigenvalues()[1]);
    EXPECT_GT(spread / aligned_std[k], 0.7) << "aligned grid point " << aligned_at[k];
    EXPECT_LT(spread / aligned_std[k], 1.3) << "aligned grid point " << aligned_at[k];
  }
  for (size_t k = 0; k < pixels.size(); ++k) {
    const double spread = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(model_err_cov[k]).eigenvalues()[1]);
    EXPECT_GT(spread / predicted_std[k], 0.7) << "pixel " << pixels[k].transpose();
    EXPECT_LT(spread / predicted_std[k], 1.3) << "pixel " << pixels[k].transpose();
  }
}

// A few grossly mislocated corners (5 px) bias least squares; the Cauchy loss keeps the
// estimate within 4 of its standard deviations of the truth.
TEST(Intrinsics, RobustLossResistsMislocatedCorners) {
  Synth s(0.05, 21);
  for (int v : {2, 7, 11}) s.views[size_t(v)].image_points[10] += Eigen::Vector2d(5, -4);
  IntrinsicsOptions o;
  o.outlier_view_factor = 0;
  const auto plain = CalibrateIntrinsics(s.views, 1280, 1024, o);
  o.loss = IntrinsicsOptions::Loss::kCauchy;
  o.loss_scale_px = 0.3;
  const auto robust = CalibrateIntrinsics(s.views, 1280, 1024, o);
  const auto clean = CalibrateIntrinsics(Synth(0.05, 21).views, 1280, 1024, IntrinsicsOptions{});
  double worst_plain = 0, worst_robust = 0;
  for (int i = 0; i < 9; ++i) {
    worst_plain = std::max(worst_plain, std::abs(plain.camera.params[i] - s.truth.params[i]) / clean.stddev[i]);
    worst_robust = std::max(worst_robust, std::abs(robust.camera.params[i] - s.truth.params[i]) / clean.stddev[i]);
  }
  EXPECT_GT(worst_plain, 4.0);
  EXPECT_LT(worst_robust, 4.0);
}

// k3: a wide-angle lens's k3 = 0.15 (f = 700 px over 1280 px: r^6 reaches 2.6) is determined and
// kept; at f = 1400 px the same views do not determine a k3 (r^6 <= 0.04), and the
// calibration says so, and refits with k3 = 0 when asked.
TEST(Intrinsics, SaysWhenK3IsNotDetermined) {
  const auto wide_lens = camera::CameraModel::FromPinhole(1280, 1024, 700.0, 699.6, 641.3, 509.8, {-0.3, 0.0, 4e-4, -3e-4, 0.15});
  const Synth wide(0.1, 31, 15, &wide_lens);
  const auto kept = CalibrateIntrinsics(wide.views, 1280, 1024, IntrinsicsOptions{});
  EXPECT_GT(std::abs(kept.camera.params[8]), 2 * kept.stddev[8]);
  for (const auto& w : kept.warnings) EXPECT_EQ(w.find("k3"), std::string::npos) << w;
  EXPECT_FALSE(kept.k3_fixed_by_selection);
  EXPECT_NEAR(kept.camera.params[8], 0.15, 4 * kept.stddev[8]);

  auto narrow_lens = Synth(0, 0, 1).truth;
  narrow_lens.params[camera::BrownConrady::kK3] = 0;
  const Synth narrow(0.1, 32, 15, &narrow_lens);
  IntrinsicsOptions o;
  const auto warned = CalibrateIntrinsics(narrow.views, 1280, 1024, o);
  ASSERT_TRUE(warned.covariance_ok);
  const double k3 = warned.camera.params[camera::BrownConrady::kK3];
  ASSERT_LT(std::abs(k3), 2 * warned.stddev[8]) << "k3 resolved at f = 1400 px";
  ASSERT_FALSE(warned.warnings.empty());
  EXPECT_NE(warned.warnings[0].find("--fix-k3"), std::string::npos) << warned.warnings[0];
  o.auto_fix_k3 = true;
  const auto refit = CalibrateIntrinsics(narrow.views, 1280, 1024, o);
  EXPECT_TRUE(refit.k3_fixed_by_selection);
  EXPECT_EQ(refit.camera.params[camera::BrownConrady::kK3], 0.0);
  EXPECT_EQ(refit.stddev[8], 0.0);
  EXPECT_LT(refit.projection.max_px, warned.projection.max_px);  // the corners are better known
}

TEST(Intrinsics, FlagsAndRejectsAnOutlierView) {
  Synth s(0.05, 5);
  for (auto& p : s.views[4].image_points) p += Eigen::Vector2d(std::sin(p.y()), std::cos(p.x()));  // 1 px garbage
  const auto r = CalibrateIntrinsics(s.views, 1280, 1024, IntrinsicsOptions{});
  EXPECT_TRUE(r.view_rejected[4]);
  EXPECT_EQ(r.views_rejected, 1);
  EXPECT_EQ(r.views_used, int(s.views.size()) - 1);
  EXPECT_GT(r.view_rms_px[4], 0.5);
  EXPECT_NEAR(r.camera.fx(), s.truth.fx(), 1.0);
}

TEST(Intrinsics, DegenerateInputIsAnErrorNotAnAnswer) {
  const Synth s(0.05, 9);
  std::vector<CalibrationView> two(s.views.begin(), s.views.begin() + 2);
  EXPECT_THROW(CalibrateIntrinsics(two, 1280, 1024, IntrinsicsOptions{}), InputError);
  std::vector<CalibrationView> same(6, s.views[0]);
  try {
    CalibrateIntrinsics(same, 1280, 1024, IntrinsicsOptions{});
    FAIL() << "identical views accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("one pose"), std::string::npos) << e.what();
  }
  auto bad = s.views;
  bad[0].image_points.pop_back();
  EXPECT_THROW(CalibrateIntrinsics(bad, 1280, 1024, IntrinsicsOptions{}), InputError);
  EXPECT_THROW(CalibrateIntrinsics({}, 1280, 1024, IntrinsicsOptions{}), InputError);
}

TEST(Intrinsics, CoverageCountsOccupiedCells) {
  EXPECT_DOUBLE_EQ(CornerCoverage({{{10, 10}, {11, 12}}}, 800, 600, 8, 6), 1.0 / 48);
  EXPECT_DOUBLE_EQ(CornerCoverage({{{10, 10}}, {{790, 590}}}, 800, 600, 8, 6), 2.0 / 48);
  EXPECT_DOUBLE_EQ(CornerCoverage({{{-5, 10}}}, 800, 600, 8, 6), 0.0);
}

}  // namespace
}  // namespace panoptes::calib
