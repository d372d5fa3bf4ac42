// Chessboard detection and calibration on real photographs, against OpenCV's best detector
// (findChessboardCornersSB with EXHAUSTIVE | ACCURACY, the image as given or inverted) and
// cv::calibrateCamera on the same views with the same model (k1 k2 p1 p2 k3):
// - 47 real LWIR photographs of a sun-heated board held outdoors (640x480 8-bit JPEG, soft edges,
//   a textured background; tests/data/thermal-czha626);
// - OpenCV's stereo sample (left / right 01-14, 640x480, a strongly distorted lens).
// Every view OpenCV finds must be kept (a mislocated corner is dropped, not the view), and the
// intrinsics must agree within 1 %.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <tbb/global_control.h>

#include "core/calib/camera_pair.h"
#include "core/calib/chessboard.h"
#include "core/calib/intrinsics.h"
#include "core/io/images.h"

namespace panoptes::calib {
namespace {

namespace fs = std::filesystem;
const std::string kData = PANOPTES_TEST_DATA_DIR;

std::vector<std::string> Files(const std::string& dir, const std::string& prefix) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".jpg" && e.path().filename().string().rfind(prefix, 0) == 0) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// OpenCV's reference: its best detector on the image as given, else inverted.
struct OpenCvReference {
  std::vector<bool> found;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::Mat K, dist;
  double rms = 0;
};
OpenCvReference OpenCvCalibration(const std::vector<NamedImage>& images, int cols, int rows) {
  OpenCvReference ref;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<cv::Point3f> board;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) board.emplace_back(float(c), float(r), 0.f);
  for (const auto& im : images) {
    const cv::Mat gray = ToGray8(im.image, false);
    std::vector<cv::Point2f> pts;
    const int flags = cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY;
    bool ok = cv::findChessboardCornersSB(gray, cv::Size(cols, rows), pts, flags);
    if (!ok) ok = cv::findChessboardCornersSB(255 - gray, cv::Size(cols, rows), pts, flags);
    ref.found.push_back(ok);
    if (!ok) continue;
    ref.corners.push_back(pts);
    object.push_back(board);
  }
  std::vector<cv::Mat> rvecs, tvecs;
  ref.rms = cv::calibrateCamera(object, ref.corners, images[0].image.size(), ref.K, ref.dist, rvecs, tvecs);
  return ref;
}

void ExpectKeepsOpenCvViewsAndAgrees(const std::vector<NamedImage>& images, const ChessboardOptions& co, const char* what) {
  const OpenCvReference ref = OpenCvCalibration(images, co.cols, co.rows);
  const BoardDetections det = DetectBoardViews(images, co, 1.0);
  int opencv_found = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    if (!ref.found[i]) continue;
    ++opencv_found;
    EXPECT_NE(std::find(det.source_index.begin(), det.source_index.end(), int(i)), det.source_index.end())
        << what << ": " << images[i].name << " found by OpenCV, not kept here";
  }
  for (const auto& f : det.failures) std::printf("  %s failure: %s\n", what, f.c_str());
  for (const auto& c : det.dropped_corners)
    std::printf("  %s dropped: %s corner %d,%d %.2f px\n", what, c.view.c_str(), c.corner.index % co.cols, c.corner.index / co.cols,
                c.corner.residual_px);
  for (const auto& b : det.board_defects)
    std::printf("  %s board defect: corner %d,%d in %d views\n", what, b.index % co.cols, b.index / co.cols, b.views_flagged);
  std::printf("  %s: OpenCV finds %d of %zu, kept here %zu\n", what, opencv_found, images.size(), det.views.size());
  const auto s = CalibrateIntrinsics(det.views, images[0].image.cols, images[0].image.rows, IntrinsicsOptions{});
  const double fx = ref.K.at<double>(0, 0), fy = ref.K.at<double>(1, 1), cx = ref.K.at<double>(0, 2), cy = ref.K.at<double>(1, 2);
  std::printf("  %s: here fx %.2f fy %.2f cx %.2f cy %.2f rms %.3f; OpenCV fx %.2f fy %.2f cx %.2f cy %.2f rms %.3f\n", what,
              s.camera.fx(), s.camera.fy(), s.camera.cx(), s.camera.cy(), s.rms_px, fx, fy, cx, cy, ref.rms);
  EXPECT_NEAR(s.camera.fx() / fx, 1, 0.01) << what;
  EXPECT_NEAR(s.camera.fy() / fy, 1, 0.01) << what;
  EXPECT_NEAR(s.camera.cx() / cx, 1, 0.01) << what;
  EXPECT_NEAR(s.camera.cy() / cy, 1, 0.01) << what;
}

// Real LWIR photographs: the plate is warmer than the squares (the pattern is negative, as the
// paper's heated target is), so the LWIR band's inversion applies.
TEST(RealChessboard, ThermalPhotographsKeepEveryViewOpenCvFinds) {
  const auto files = Files(kData + "/thermal-czha626", "Img");
  ASSERT_EQ(files.size(), 47u);
  ChessboardOptions co;
  co.cols = 6;
  co.rows = 5;
  co.invert = true;
  ExpectKeepsOpenCvViewsAndAgrees(io::LoadImages(files), co, "thermal-czha626");
}

TEST(RealChessboard, OpenCvStereoSampleKeepsAllViews) {
  for (const char* side : {"left", "right"}) {
    const auto files = Files(kData + "/opencv-stereo", side);
    ASSERT_EQ(files.size(), 13u);
    ExpectKeepsOpenCvViewsAndAgrees(io::LoadImages(files), ChessboardOptions{}, side);
  }
}

// All 13 stereo pairs are used by the pair calibration.
TEST(RealChessboard, OpenCvStereoSampleUsesAllPairs) {
  const auto left = io::LoadImages(Files(kData + "/opencv-stereo", "left")), right = io::LoadImages(Files(kData + "/opencv-stereo", "right"));
  const auto dl = DetectBoardViews(left, ChessboardOptions{}, 0.025), dr = DetectBoardViews(right, ChessboardOptions{}, 0.025);
  ASSERT_EQ(dl.views.size(), 13u);
  ASSERT_EQ(dr.views.size(), 13u);
  const auto cl = CalibrateIntrinsics(dl.views, 640, 480, IntrinsicsOptions{}), cr = CalibrateIntrinsics(dr.views, 640, 480, IntrinsicsOptions{});
  std::vector<PairView> pairs;
  for (size_t i = 0; i < 13; ++i) pairs.push_back({dl.views[i], dr.views[i]});
  CameraPairOptions po;
  po.intrinsics_covariance_a = cl.covariance;
  po.intrinsics_covariance_b = cr.covariance;
  const auto s = CalibrateCameraPair(cl.camera, cr.camera, pairs, po);
  EXPECT_EQ(s.pairs_used, 13);
  // Against OpenCV's stereoCalibrate (its own corners and intrinsics, held fixed) on the pairs
  // its detector finds in both images: the baseline within 1 %, the rotation within 3 sd.
  const OpenCvReference rl = OpenCvCalibration(left, 9, 6), rr = OpenCvCalibration(right, 9, 6);
  std::vector<std::vector<cv::Point2f>> pl, pr;
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<cv::Point3f> board;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 9; ++c) board.emplace_back(0.025f * c, 0.025f * r, 0.f);
  for (size_t i = 0, il = 0, ir = 0; i < 13; ++i) {
    if (rl.found[i] && rr.found[i]) pl.push_back(rl.corners[il]), pr.push_back(rr.corners[ir]), obj.push_back(board);
    il += rl.found[i], ir += rr.found[i];
  }
  cv::Mat Kl = rl.K.clone(), Dl = rl.dist.clone(), Kr = rr.K.clone(), Dr = rr.dist.clone(), R, T, E, F;
  cv::stereoCalibrate(obj, pl, pr, Kl, Dl, Kr, Dr, cv::Size(640, 480), R, T, E, F, cv::CALIB_FIX_INTRINSIC);
  // OpenCV's R, T map camera 1 (left) points into camera 2: T_right_left; ours is T_a_b = T_left_right.
  const double cv_baseline = cv::norm(T);
  Eigen::Matrix3d R_rl;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_rl(r, c) = R.at<double>(r, c);
  const double rot_diff_deg = Eigen::AngleAxisd(R_rl * s.T_a_b.linear()).angle() * 180 / M_PI;
  std::printf("  stereo: %zu pairs; baseline %.5f m (OpenCV %.5f m on %zu), rotation differs by %.4f deg; rms %.3f px, %s\n", pairs.size(),
              s.T_a_b.translation().norm(), cv_baseline, obj.size(), rot_diff_deg, s.rms_px, s.uncertainty_sources.c_str());
  EXPECT_NEAR(s.T_a_b.translation().norm() / cv_baseline, 1, 0.01);
  // The two rotations within 3 of our reported rotation std (the norm over its three axes).
  ASSERT_TRUE(s.covariance_ok);
  std::printf("  stereo: rotation std %.4f deg\n", s.rot_std_deg.norm());
  EXPECT_LT(rot_diff_deg, 3 * s.rot_std_deg.norm());
}

// Detection in parallel gives the same corners as on one thread.
TEST(RealChessboard, DetectionDoesNotDependOnTheThreadCount) {
  const auto images = io::LoadImages(Files(kData + "/opencv-stereo", "left"));
  BoardDetections one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = DetectBoardViews(images, ChessboardOptions{}, 0.025);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = DetectBoardViews(images, ChessboardOptions{}, 0.025);
  }
  ASSERT_EQ(one.views.size(), two.views.size());
  for (size_t v = 0; v < one.views.size(); ++v) EXPECT_EQ(one.views[v].image_points, two.views[v].image_points) << v;
}

}  // namespace
}  // namespace panoptes::calib
