// The ROI renderer (docs/method.md 7, issue 9): pixel rays of the paper's virtual camera, horizon
// stabilisation, depth from range points by the paper's method and the continuous one against
// analytic geometry, and the layers of eq. 10-12 against OpenCV's own undistortion map and
// against a textured plane seen by two offset cameras.
#include "core/pano/roi.h"

#include "core/common/error.h"
#include "core/common/units.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace panoptes::pano {
namespace {


TEST(Roi, PixelRaysFollowThePapersAngles) {
  RoiSpec roi;
  roi.width = 1024, roi.height = 768, roi.fov_w_deg = 40, roi.fov_h_deg = 30;
  // The left edge of the frame (u' = 0) is at -fov_w / 2 in azimuth; the top edge at +fov_h / 2
  // in elevation (the paper's beta_v on the centre column).
  const Eigen::Vector3d left = RoiPixelRay(roi, -0.5, 383.5), top = RoiPixelRay(roi, 511.5, -0.5);
  EXPECT_NEAR(std::atan2(left.x(), left.z()), -20 * kDeg, 1e-12);
  EXPECT_NEAR(std::asin(-top.y() / top.norm()), 15 * kDeg, 1e-12);
  // The centre of the frame looks along the line of sight: azimuth right, elevation up in H.
  roi.look_az_deg = 30, roi.look_el_deg = 10;
  const Eigen::Vector3d c = (RoiOrientation(roi) * RoiPixelRay(roi, 511.5, 383.5)).normalized();
  EXPECT_NEAR(std::atan2(c.x(), c.z()), 30 * kDeg, 1e-12);
  EXPECT_NEAR(std::asin(-c.y()), 10 * kDeg, 1e-12);
}

// A rig rolled and pitched: H keeps the reference camera's heading, level, y down.
TEST(Roi, HorizonStabilisation) {
  const Eigen::Matrix3d R_ref_imu = Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix() *
                                    (Eigen::Matrix3d() << 1, 0, 0, 0, 0, -1, 0, 1, 0).finished();
  // The reference camera: heading 40 deg (east of north), pitched up 7 deg, rolled 12 deg.
  const Eigen::Matrix3d R_world_ref = Eigen::AngleAxisd(-40 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                      Eigen::AngleAxisd(7 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                      (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished() *
                                      Eigen::AngleAxisd(12 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_ref_H = HorizonToReference(R_world_ref * R_ref_imu, R_ref_imu);
  const Eigen::Matrix3d R_world_H = R_world_ref * R_ref_H;
  EXPECT_LT((R_world_H.col(1) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);  // y down
  EXPECT_NEAR(R_world_H.col(2).z(), 0, 1e-12);                              // z level
  const Eigen::Vector3d heading = R_world_ref.col(2);
  EXPECT_NEAR(std::atan2(R_world_H.col(2).x(), R_world_H.col(2).y()), std::atan2(heading.x(), heading.y()), 1e-12);
  EXPECT_NEAR(std::atan2(heading.x(), heading.y()), 40 * kDeg, 1e-9);
}

// Eq. 10-11 with identity attitude and zero offset, the ROI pinhole over a distorted camera:
// the layer's source pixels are OpenCV's undistortion map to that pinhole (the 0.05 px).
TEST(Roi, CoincidentVirtualCameraReproducesTheUndistortedImage) {
  const auto cam = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1399.2, 641.3, 509.8, {-0.28, 0.11, 4e-4, -3e-4, -0.02});
  RoiSpec roi;
  roi.width = 1024, roi.height = 768, roi.fov_w_deg = 40, roi.fov_h_deg = 30;
  cv::Mat image(1024, 1280, CV_8U);
  cv::randu(image, 0, 255);
  const cv::Mat depth(roi.height, roi.width, CV_64F, cv::Scalar(kNoRangeDepthM));
  // The exact path (eq. 10-11 per pixel); the default grid is bounded against it below.
  LayerOptions exact;
  exact.grid = 1;
  const auto layers = RenderRoiLayers(roi, Eigen::Matrix3d::Identity(), depth, {{"cam0", cam, geometry::Pose::Identity(), image}}, exact);
  const cv::Matx33d K(cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const cv::Matx33d Kroi(roi.fx(), 0, roi.width / 2.0 - 0.5, 0, roi.fy(), roi.height / 2.0 - 0.5, 0, 0, 1);
  const auto d = cam.distortion();
  cv::Mat mx, my;
  cv::initUndistortRectifyMap(K, std::vector<double>(d.begin(), d.end()), cv::Matx33d::eye(), Kroi, cv::Size(roi.width, roi.height),
                              CV_32FC1, mx, my);
  double worst = 0;
  int compared = 0;
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      if (!layers[0].valid.at<uint8_t>(v, u)) continue;
      worst = std::max(worst, std::hypot(double(layers[0].map_u.at<float>(v, u) - mx.at<float>(v, u)), double(layers[0].map_v.at<float>(v, u) - my.at<float>(v, u))));
      ++compared;
    }
  EXPECT_GT(compared, roi.width * roi.height * 9 / 10);
  EXPECT_LT(worst, 0.05);
  cv::Mat undistorted;
  cv::remap(image, undistorted, mx, my, cv::INTER_LINEAR);
  cv::Mat ours;
  layers[0].image.convertTo(ours, CV_8U);
  cv::Mat diff;
  cv::absdiff(ours, undistorted, diff);
  diff.setTo(0, ~layers[0].valid);
  double max_diff = 0;
  cv::minMaxLoc(diff, nullptr, &max_diff);
  EXPECT_LE(max_diff, 2);  // bilinear sampling at the same source points, rounded
}

// Range points on a wall: where a method gives a depth it is the exact distance along the ray
// (planar triangles of a plane), elsewhere the fallback. The continuous method covers the
// points' hull; the paper's leaves every ray whose three nearest points' triangle misses it.
TEST(Roi, DepthOnAPlaneIsExact) {
  RoiSpec roi;
  roi.width = 203, roi.height = 150, roi.fov_w_deg = 60, roi.fov_h_deg = 45;  // rows not whole 8-pixel blocks
  roi.eye_H = Eigen::Vector3d(0.3, -2, -2);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  const double h = 30;  // plane n . p = h
  std::mt19937 g(3);
  std::uniform_real_distribution<double> U(-40, 40);  // beyond the frame (+-18 m by +-13 m at 32 m)
  std::vector<Eigen::Vector3d> pts;
  const auto [b1, b2] = std::pair{n.unitOrthogonal(), n.cross(n.unitOrthogonal())};
  for (int i = 0; i < 600; ++i) pts.push_back(h * n + U(g) * b1 + U(g) * b2);
  double coverage[2] = {0, 0};
  for (auto method : {DepthMethod::kPaper, DepthMethod::kContinuous}) {
    const cv::Mat depth = RoiDepth(roi, pts, method);
    int ranged = 0;
    for (int v = 0; v < roi.height; ++v)
      for (int u = 0; u < roi.width; ++u) {
        const double D = depth.at<double>(v, u);
        if (D == kNoRangeDepthM) continue;
        ++ranged;
        const Eigen::Vector3d d = (RoiOrientation(roi) * RoiPixelRay(roi, u, v)).normalized();
        const double truth = (h - n.dot(roi.eye_H)) / n.dot(d);
        ASSERT_NEAR(D, truth, 1e-9 * truth) << "pixel " << u << "," << v << " method " << int(method);
      }
    coverage[int(method)] = double(ranged) / (roi.width * roi.height);
  }
  EXPECT_GT(coverage[int(DepthMethod::kContinuous)], 0.99);  // the hull spans the frame
  EXPECT_GT(coverage[int(DepthMethod::kPaper)], 0.1);
  EXPECT_LT(coverage[int(DepthMethod::kPaper)], coverage[int(DepthMethod::kContinuous)]);
  EXPECT_EQ(RoiDepth(roi, {}, DepthMethod::kPaper).at<double>(10, 10), kNoRangeDepthM);
}

// A facet whose top edge lies 1e-10 px below a row of pixel centres and is nearly horizontal
// (as a lidar's ring at zero elevation projects in a level ROI of odd height, up to rounding):
// that row keeps the fallback. The edge's line, extended by the 1e-10 px to the row, would run
// 35 px along it.
TEST(Roi, ARowJustAboveAFacetKeepsTheFallback) {
  RoiSpec roi;
  roi.width = 203, roi.height = 101, roi.fov_w_deg = 60, roi.fov_h_deg = 45;  // cy = 50, a row's centre
  roi.eye_H = Eigen::Vector3d::Zero();                                        // the ROI's frame is H's
  const std::vector<Eigen::Vector3d> pts = {{-1, 1e-11, 10}, {1, 2e-11, 10}, {0, 3, 10}};  // rows 50 + 1.2e-10 .. 86.6
  const cv::Mat depth = RoiDepth(roi, pts, DepthMethod::kContinuous);
  const Eigen::Vector3d n = (pts[1] - pts[0]).cross(pts[2] - pts[0]).normalized();
  int filled = 0;
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      const double D = depth.at<double>(v, u);
      if (D == kNoRangeDepthM) continue;
      ASSERT_GE(v, 51) << "pixel " << u << "," << v << " lies above the facet";
      ++filled;
      const Eigen::Vector3d d = RoiPixelRay(roi, u, v).normalized();
      ASSERT_NEAR(D, n.dot(pts[0]) / n.dot(d), 1e-9 * D) << "pixel " << u << "," << v;
    }
  EXPECT_GT(filled, 500);  // the triangle's 36 rows, 35 px wide at the top
}

// A lidar's revolution of the street around the rig (rings every degree from 15 to 5 below the
// horizon, near enough that no triangle spans a depth step; a point every 0.2 deg of azimuth:
// 19,800), the triangles at most 3 deg wide: the ROI's part of it gives the plane's exact depth
// over every pixel whose ray meets the street within the rings, and nothing above the horizon.
TEST(Roi, ARevolutionAroundTheRigGivesItsPartOfTheROI) {
  RoiSpec roi;
  roi.width = 320, roi.height = 240, roi.look_az_deg = 22, roi.look_el_deg = -10;
  std::vector<Eigen::Vector3d> pts;
  for (double el = -15; el <= -5; el += 1)
    for (double az = 0; az < 360; az += 0.2) {
      const Eigen::Vector3d d(std::sin(az * kDeg) * std::cos(el * kDeg), -std::sin(el * kDeg), std::cos(az * kDeg) * std::cos(el * kDeg));
      pts.push_back(12 / d.y() * d);  // the street 12 m below the eye (H: y down)
    }
  const cv::Mat depth = RoiDepth(roi, pts, DepthMethod::kContinuous, kNoRangeDepthM, 3);
  int inside = 0, covered = 0;
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      const Eigen::Vector3d d = (RoiOrientation(roi) * RoiPixelRay(roi, u, v)).normalized();
      const double el = std::asin(-d.y()) / kDeg, D = depth.at<double>(v, u);
      if (el >= 0) ASSERT_EQ(D, kNoRangeDepthM) << u << "," << v;
      if (D != kNoRangeDepthM) ASSERT_NEAR(D, 12 / d.y(), 1e-9 * D) << u << "," << v;
      if (el > -14.9 && el < -5.1) ++inside, covered += D != kNoRangeDepthM;
    }
  ASSERT_GT(inside, 10000);
  EXPECT_GT(double(covered) / inside, 0.99) << covered << " of " << inside;
}

// The points farther than max_edge from the ROI's field are dropped before the triangulation:
// on a jittered revolution (points in general position) every pixel the narrow triangles give
// a depth has the depth the triangulation of all the points gives it (max_edge 89 deg keeps
// every point in front).
TEST(Roi, PruningThePointsKeepsEveryNarrowTrianglesDepth) {
  RoiSpec roi;
  roi.width = 320, roi.height = 240, roi.look_az_deg = -35, roi.look_el_deg = -8;
  std::mt19937 g(17);
  std::uniform_real_distribution<double> az(0, 360), el(-15, -4), wobble(-0.4, 0.4);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 12000; ++i) {
    const double a = az(g) * kDeg, e = el(g) * kDeg;
    const Eigen::Vector3d d(std::sin(a) * std::cos(e), -std::sin(e), std::cos(a) * std::cos(e));
    pts.push_back((12 + wobble(g)) / d.y() * d);  // a rough street 12 m below
  }
  const cv::Mat narrow = RoiDepth(roi, pts, DepthMethod::kContinuous, kNoRangeDepthM, 3);
  const cv::Mat all = RoiDepth(roi, pts, DepthMethod::kContinuous, kNoRangeDepthM, 89);
  int compared = 0;
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      const double D = narrow.at<double>(v, u);
      if (D == kNoRangeDepthM) continue;
      ++compared;
      ASSERT_NEAR(D, all.at<double>(v, u), 1e-9 * D) << u << "," << v;
    }
  EXPECT_GT(compared, 20000);  // of 76,800: the street within the points' elevations
}

// Points on a sphere about the eye: the continuous depth is continuous (neighbouring pixels
// differ by no more than the sphere's slope allows), lies between the sphere and its chords,
// and the paper's method agrees where its triangle holds the ray.
TEST(Roi, ContinuousDepthOnASphere) {
  RoiSpec roi;
  roi.width = 160, roi.height = 120, roi.fov_w_deg = 50, roi.fov_h_deg = 40;
  std::mt19937 g(5);
  std::normal_distribution<double> N(0, 1);
  std::vector<Eigen::Vector3d> pts;
  while (pts.size() < 400) {
    Eigen::Vector3d d(N(g), N(g), N(g));
    if (d.z() < 0.3 * d.norm()) continue;
    pts.push_back(80 * d.normalized());
  }
  const cv::Mat cont = RoiDepth(roi, pts, DepthMethod::kContinuous);
  double jump = 0, lo = 1e9, hi = 0;
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      const double D = cont.at<double>(v, u);
      ASSERT_NE(D, kNoRangeDepthM) << u << "," << v;
      lo = std::min(lo, D), hi = std::max(hi, D);
      if (u > 0) jump = std::max(jump, std::abs(D - cont.at<double>(v, u - 1)));
      if (v > 0) jump = std::max(jump, std::abs(D - cont.at<double>(v - 1, u)));
    }
  EXPECT_LE(hi, 80 * (1 + 1e-12));
  EXPECT_GT(lo, 80 * std::cos(12 * kDeg));  // facets of 400 random points: circumradii up to ~10 deg
  EXPECT_LT(jump, 0.2);  // a pixel is ~0.3 deg: the facets' slope, never a step
}

// A textured wall at 25 m seen by the reference and by a camera 0.4 m to the side and turned
// 15 deg: with the wall's range points, both layers show at each ROI pixel the wall point of its
// ray from the eye (2 m up and back), so they register; without range (10 km) they do not.
TEST(Roi, TwoCamerasRegisterWithRangeAndNotWithout) {
  const auto cam = camera::CameraModel::FromPinhole(640, 512, 700, 700, 319.5, 255.5, {-0.2, 0.05, 0, 0, 0});
  geometry::Pose T_ref_cam1 = geometry::Pose::Identity();
  T_ref_cam1.linear() = Eigen::AngleAxisd(15 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_ref_cam1.translation() = Eigen::Vector3d(0.4, 0.05, -0.1);
  const double wall = 25;  // z = wall in the reference frame (= H: level rig)
  auto texture = [](double x, double y) { return 128 + 60 * std::sin(x * 1.3) * std::cos(y * 0.9) + 40 * std::sin(0.37 * x + 0.2 * y); };
  auto render = [&](const geometry::Pose& T_ref_cam) {
    cv::Mat img(cam.height, cam.width, CV_32F);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        Eigen::Vector3d ray;
        EXPECT_TRUE(cam.Unproject(Eigen::Vector2d(u, v), &ray));
        const Eigen::Vector3d o = T_ref_cam.translation(), d = T_ref_cam.linear() * ray;
        const Eigen::Vector3d p = o + (wall - o.z()) / d.z() * d;
        img.at<float>(v, u) = float(texture(p.x(), p.y()));
      }
    return img;
  };
  const std::vector<RoiSource> sources = {{"cam0", cam, geometry::Pose::Identity(), render(geometry::Pose::Identity())},
                                          {"cam1", cam, T_ref_cam1.inverse(), render(T_ref_cam1)}};
  RoiSpec roi;
  roi.width = 240, roi.height = 160, roi.fov_w_deg = 60, roi.fov_h_deg = 40, roi.look_az_deg = 20;
  roi.eye_H = Eigen::Vector3d(0, -2, -2);
  std::vector<Eigen::Vector3d> pts;
  for (int i = -20; i <= 40; i += 4)
    for (int j = -15; j <= 15; j += 4) pts.push_back({double(i), double(j), wall});
  auto misregistration = [&](const cv::Mat& depth) {
    const auto layers = RenderRoiLayers(roi, Eigen::Matrix3d::Identity(), depth, sources);
    double worst = 0, worst_truth = 0;
    int both = 0;
    for (int v = 0; v < roi.height; ++v)
      for (int u = 0; u < roi.width; ++u) {
        if (!layers[0].valid.at<uint8_t>(v, u) || !layers[1].valid.at<uint8_t>(v, u)) continue;
        ++both;
        const Eigen::Vector3d d = (RoiOrientation(roi) * RoiPixelRay(roi, u, v)).normalized();
        const Eigen::Vector3d p = roi.eye_H + (wall - roi.eye_H.z()) / d.z() * d;
        worst = std::max(worst, double(std::abs(layers[0].image.at<float>(v, u) - layers[1].image.at<float>(v, u))));
        worst_truth = std::max(worst_truth, std::abs(layers[1].image.at<float>(v, u) - texture(p.x(), p.y())));
      }
    EXPECT_GT(both, 2000);
    return std::pair{worst, worst_truth};
  };
  const auto [with_range, with_range_truth] = misregistration(RoiDepth(roi, pts, DepthMethod::kContinuous));
  EXPECT_LT(with_range, 3.0);        // grey levels: bilinear sampling of a smooth texture
  EXPECT_LT(with_range_truth, 3.0);  // and it is the wall point seen from the eye
  const auto [no_range, no_range_truth] = misregistration(cv::Mat(roi.height, roi.width, CV_64F, cv::Scalar(kNoRangeDepthM)));
  EXPECT_GT(no_range, 30.0);  // 0.4 m baseline at 25 m: ~0.9 deg, several texture periods' worth
  (void)no_range_truth;
}

// The coarse-grid maps (LayerOptions' default) against the exact per-pixel path, on a scene of
// depth steps: boxes at 12-60 m in front of a far field, seen by four distorted cameras up to
// 0.3 m from the eye (a rig the size of ours, and the viewer offset). The bound for any
// approximation: mean <= 0.05 px, p99 <= 0.5 px; and where the two disagree on validity, a
// few pixels along the image borders only.
// Four cameras (3 VIS 40 deg apart, 1 LWIR) with parallax, a ROI looking between them from an
// eye off the rig, and range points on boxes' faces and a far field (the depth has steps and
// slopes).
struct GridScene {
  explicit GridScene(int vis_type = CV_8U, int lwir_type = CV_8U) {
    const auto vis = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1399, 641, 510, {-0.28, 0.11, 4e-4, -3e-4, -0.02});
    const auto lwir = camera::CameraModel::FromPinhole(640, 512, 780, 779, 318, 259, {-0.22, 0.09, 3e-4, 1e-4, -0.01});
    const std::array<double, 4> yaw = {-40, 0, 40, 5};
    for (int i = 0; i < 4; ++i) {
      geometry::Pose T_ref_cam = geometry::Pose::Identity();
      T_ref_cam.linear() = Eigen::AngleAxisd(yaw[size_t(i)] * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
      T_ref_cam.translation() = Eigen::Vector3d(0.1 * (i - 1), 0.08 * (i % 2), 0.05);
      const auto& m = i == 3 ? lwir : vis;
      cv::Mat image(m.height, m.width, i == 3 ? lwir_type : vis_type);
      cv::randu(image, 0, CV_MAT_DEPTH(image.type()) == CV_16U ? 16383 : 255);
      sources.push_back({"cam" + std::to_string(i), m, T_ref_cam.inverse(), image});
    }
    roi.width = 512, roi.height = 384, roi.fov_w_deg = 60, roi.fov_h_deg = 45, roi.look_az_deg = 15, roi.look_el_deg = -5;
    roi.eye_H = Eigen::Vector3d(0, -0.2, -0.1);
    std::vector<Eigen::Vector3d> pts;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-1, 1);
    for (int i = 0; i < 3000; ++i) {
      const double az = 0.7 * U(rng), el = 0.45 * U(rng);
      const Eigen::Vector3d d(std::sin(az) * std::cos(el), -std::sin(el), std::cos(az) * std::cos(el));
      double r = 200 + 20 * U(rng);
      if (std::abs(az - 0.2) < 0.15 && el < 0.2) r = 12 / d.z();       // a near box face
      else if (std::abs(az + 0.3) < 0.2 && el < 0.1) r = 35 + 10 * d.x();  // a slanted facade
      else if (az > 0.45 && el < 0.3) r = 60;
      pts.push_back(r * d);
    }
    depth = RoiDepth(roi, pts, DepthMethod::kContinuous, kNoRangeDepthM, 8);
  }
  std::vector<RoiSource> sources;
  RoiSpec roi;
  cv::Mat depth;
  const Eigen::Matrix3d R_ref_H = Eigen::AngleAxisd(4 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
};

TEST(Roi, GridMapsMatchTheExactPathWithinTheBound) {
  const GridScene scene;
  const auto& [sources, roi, depth, R_ref_H] = scene;
  LayerOptions exact;
  exact.grid = 1;
  const auto E = RenderRoiLayers(roi, R_ref_H, depth, sources, exact);
  const auto G = RenderRoiLayers(roi, R_ref_H, depth, sources);
  std::vector<double> err;
  int disagree = 0;
  for (size_t l = 0; l < E.size(); ++l)
    for (int v = 0; v < roi.height; ++v)
      for (int u = 0; u < roi.width; ++u) {
        const bool a = E[l].valid.at<uint8_t>(v, u), b = G[l].valid.at<uint8_t>(v, u);
        if (a != b) {
          ++disagree;
          continue;
        }
        if (a) err.push_back(std::hypot(E[l].map_u.at<float>(v, u) - G[l].map_u.at<float>(v, u), E[l].map_v.at<float>(v, u) - G[l].map_v.at<float>(v, u)));
      }
  ASSERT_GT(err.size(), 100000u);
  std::sort(err.begin(), err.end());
  double mean = 0;
  for (double e : err) mean += e / double(err.size());
  EXPECT_LE(mean, 0.05);
  EXPECT_LE(err[err.size() * 99 / 100], 0.5);
  EXPECT_LT(disagree, int(err.size() / 1000)) << "pixels valid in one path only";
  std::cout << "grid maps against exact: mean " << mean << " px, p99 " << err[err.size() * 99 / 100] << " px, max " << err.back()
            << " px, validity differs at " << disagree << " of " << err.size() << "\n";
}

// Multi-band blending: layers that agree reconstruct exactly; layers that disagree in fine
// detail (a misregistered texture) give the winner's detail inside its region, where the
// feather shows a mixture (ghosting).
TEST(Roi, MultiBandBlendKeepsTheWinnersDetail) {
  const cv::Size size(200, 100);
  auto layer = [&](const cv::Mat& img, int x0, int x1, bool rising) {
    RoiLayer L;
    L.image = img;
    L.valid = cv::Mat::zeros(size, CV_8U);
    L.weight = cv::Mat::zeros(size, CV_32F);
    for (int v = 0; v < size.height; ++v)
      for (int u = x0; u < x1; ++u) {
        L.valid.at<uint8_t>(v, u) = 255;
        L.weight.at<float>(v, u) = float(std::clamp(rising ? (u - 60) / 40.0 : (140 - u) / 40.0, 0.01, 1.0));
      }
    return L;
  };
  cv::Mat ta(size, CV_32F), tb(size, CV_32F);
  cv::randu(ta, 50, 150);
  cv::randu(tb, 50, 150);
  // The same content in both: the pyramid collapses back to it.
  const RoiLayer a = layer(ta, 0, 140, false), a2 = layer(ta, 60, 200, true);
  cv::Mat cov;
  const cv::Mat same = BlendLayersMultiBand({&a, &a2}, 3, &cov);
  std::vector<double> gains;
  BlendLayers({&a, &a2}, nullptr, &gains);
  double worst = 0;
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) worst = std::max(worst, double(std::abs(same.at<float>(v, u) - ta.at<float>(v, u) * float(gains[u < 100 ? 0 : 1]))));
  EXPECT_LT(worst, 0.5 + 100 * std::abs(gains[0] - gains[1]));
  EXPECT_EQ(cv::countNonZero(cov), size.area());
  // Different detail: at x = 62-75 (A's winner region, 25+ px from the seam at 100) the
  // multi-band output is A's; the feather mixes in a fifth of B.
  const RoiLayer b = layer(tb, 60, 200, true);
  const cv::Mat mb = BlendLayersMultiBand({&a, &b}, 3, nullptr, &gains);
  const cv::Mat fe = BlendLayers({&a, &b});
  double err_mb = 0, err_fe = 0;
  int n = 0;
  for (int v = 10; v < 90; ++v)
    for (int u = 62; u <= 75; ++u, ++n) {
      err_mb += std::pow(mb.at<float>(v, u) - gains[0] * ta.at<float>(v, u), 2);
      err_fe += std::pow(fe.at<float>(v, u) - gains[0] * ta.at<float>(v, u), 2);
    }
  err_mb = std::sqrt(err_mb / n), err_fe = std::sqrt(err_fe / n);
  EXPECT_LT(err_mb, 1.0);           // grey levels; the texture spans 100
  EXPECT_GT(err_fe, 10 * err_mb);  // the feather's ghost of B
  EXPECT_THROW(BlendLayersMultiBand({&a, &b}, 0), InputError);
}

// Feather blending with gain compensation: a layer 20 % brighter is brought to its neighbour.
// What a live view shows (the blend straight from the frames) is what `pano` blends from its
// layers: the same maps, samples, weights, gains, in the same order, on the grid and exactly,
// for 8-bit colour and 16-bit frames.
// Over one frame geometry made for all four cameras (as the ROI path makes it) as well as one
// of the VIS cameras' own; 8-bit colour and grey, 16-bit, and float with a NaN pixel (a dead
// detector element: where it is sampled both blends hold NaN, and the gains leave it alike).
TEST(Roi, BlendFromTheSourcesIsTheBlendOfTheLayers) {
  for (const int type : {CV_8UC3, CV_8UC1, CV_16UC1, CV_32FC1})
    for (const int grid : {8, 1})
      for (const bool all_cameras : {false, true}) {
        GridScene scene(type, type);
        if (type == CV_32FC1) scene.sources[0].image.at<float>(500, 600) = std::nanf("");
        const std::vector<RoiSource> vis(scene.sources.begin(), scene.sources.begin() + 3);
        LayerOptions o;
        o.grid = grid;
        const RoiFrameGeometry geometry(scene.roi, scene.R_ref_H, scene.depth, all_cameras ? scene.sources : vis, o);
        std::vector<RoiLayer> layers;
        RenderRoiLayersInto(geometry, vis, &layers);
        std::vector<double> gains_layers, gains_sources;
        cv::Mat cov_layers, cov_sources, from_sources;
        cv::Mat from_layers = BlendLayers({&layers[0], &layers[1], &layers[2]}, &cov_layers, &gains_layers);
        BlendSourcesInto(geometry, vis, &from_sources, &cov_sources, &gains_sources);
        const std::string what = cv::typeToString(type) + " grid " + std::to_string(grid) + (all_cameras ? " all cameras" : " VIS");
        ASSERT_EQ(from_sources.type(), from_layers.type());
        const cv::Mat nan_differs = (from_sources != from_sources) != (from_layers != from_layers);
        EXPECT_EQ(cv::countNonZero(nan_differs.reshape(1)), 0) << what;  // NaN alike
        cv::patchNaNs(from_sources, 0), cv::patchNaNs(from_layers, 0);
        EXPECT_EQ(cv::norm(from_sources, from_layers, cv::NORM_INF), 0) << what;
        EXPECT_EQ(cv::norm(cov_sources, cov_layers, cv::NORM_INF), 0) << what;
        EXPECT_EQ(gains_sources, gains_layers) << what;
        EXPECT_GT(cv::countNonZero(cov_sources), scene.roi.width * scene.roi.height * 8 / 10);
        EXPECT_NE(gains_sources[0], 1.0);  // the gains were estimated, not left at 1
      }
}

// A live view's LWIR layer (its frame sampled and where it is valid) is the full layer's `native`
// and `valid`, to the bit; a camera farther from the eye than the geometry was made for is refused.
TEST(Roi, TheFusionsLayerIsTheFullLayersNativeAndValid) {
  for (const int grid : {8, 1}) {
    GridScene scene(CV_8UC3, CV_16UC1);
    LayerOptions o;
    o.grid = grid;
    const RoiFrameGeometry geometry(scene.roi, scene.R_ref_H, scene.depth, scene.sources, o);
    const std::vector<RoiSource> lwir{scene.sources[3]};
    std::vector<RoiLayer> full, fused;
    RenderRoiLayersInto(geometry, lwir, &full);
    RenderRoiLayersInto(geometry, lwir, &fused, LayerParts::kNativeAndValid);
    ASSERT_EQ(fused[0].native.type(), CV_16UC1);
    EXPECT_EQ(cv::norm(fused[0].native, full[0].native, cv::NORM_INF), 0) << grid;
    EXPECT_EQ(cv::norm(fused[0].valid, full[0].valid, cv::NORM_INF), 0) << grid;
    EXPECT_GT(cv::countNonZero(fused[0].valid), 10000);
    EXPECT_TRUE(fused[0].map_u.empty() && fused[0].image.empty());
    RoiSource at_eye = scene.sources[0];  // a camera at the eye: no parallax, so a geometry for it holds for no other
    at_eye.T_cam_ref = geometry::Pose::Identity();
    at_eye.T_cam_ref.translation() = -(scene.R_ref_H * scene.roi.eye_H);
    const RoiFrameGeometry for_it(scene.roi, scene.R_ref_H, scene.depth, {at_eye}, o);
    std::vector<RoiLayer> refused;
    GTEST_FLAG_SET(death_test_style, "threadsafe");  // the process has OpenCV's worker threads
    EXPECT_DEATH(RenderRoiLayersInto(for_it, {scene.sources[0]}, &refused), "farther from the eye than the cameras");
  }
}

TEST(Roi, BlendEqualisesGain) {
  RoiLayer a, b;
  for (auto* L : {&a, &b}) {
    L->valid = cv::Mat::zeros(50, 100, CV_8U);
    L->weight = cv::Mat::ones(50, 100, CV_32F);
  }
  a.image = cv::Mat(50, 100, CV_32F, cv::Scalar(100));
  b.image = cv::Mat(50, 100, CV_32F, cv::Scalar(120));
  a.valid(cv::Rect(0, 0, 60, 50)) = 255;
  b.valid(cv::Rect(40, 0, 60, 50)) = 255;
  std::vector<double> gains;
  cv::Mat coverage;
  const cv::Mat out = BlendLayers({&a, &b}, &coverage, &gains);
  EXPECT_NEAR(gains[0] * 100, gains[1] * 120, 20 * 0.05);  // (s_n / s_g)^2 / 2 of the 20 grey levels left
  EXPECT_EQ(cv::countNonZero(coverage), 50 * 100);
  EXPECT_NEAR(out.at<float>(10, 5), out.at<float>(10, 95), 1.0);
}

}  // namespace
}  // namespace panoptes::pano
