#include "core/calib/intrinsics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/common/error.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "calibration";

int OpenCvFlags(const IntrinsicsOptions& o) {
  int flags = 0;
  if (o.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (o.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (o.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
  return flags;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Largest corner displacement between any view and the first: ~0 when all views are one pose.
double MaxDisplacementFromFirst(const std::vector<const CalibrationView*>& views) {
  double m = 0;
  for (const auto* v : views)
    for (size_t i = 0; i < v->image_points.size(); ++i)
      m = std::max(m, (v->image_points[i] - views[0]->image_points[i]).norm());
  return m;
}

struct Solution {
  cv::Mat K, dist, std_intr;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat per_view;
  double rms = 0;
};

Solution Solve(const std::vector<const CalibrationView*>& views, int width, int height, int flags) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto* v : views) {
    auto& o = obj.emplace_back();
    auto& p = img.emplace_back();
    for (const auto& q : v->object_points) o.emplace_back(float(q.x()), float(q.y()), float(q.z()));
    for (const auto& q : v->image_points) p.emplace_back(float(q.x()), float(q.y()));
  }
  Solution s;
  s.K = cv::Mat::eye(3, 3, CV_64F);
  s.dist = cv::Mat::zeros(5, 1, CV_64F);
  cv::Mat std_extr;
  try {
    s.rms = cv::calibrateCamera(
        obj, img, cv::Size(width, height), s.K, s.dist, s.rvecs, s.tvecs, s.std_intr, std_extr,
        s.per_view, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, DBL_EPSILON));
  } catch (const cv::Exception& e) {
    throw InputError(kSource, std::string("solver failed: ") + e.err);
  }
  PANOPTES_INPUT_CHECK(std::isfinite(s.rms) && cv::checkRange(s.K) && cv::checkRange(s.dist),
                       kSource, "solver diverged (non-finite estimate)");
  // OpenCV <= 4.6 divides the squared residuals by (points - parameters) instead of
  // (residuals - parameters), residuals = 2 x points, which inflates every standard deviation
  // (opencv/opencv#19803, fixed in 4.7 by #22992). Rescale to the unbiased estimate
  // sigma^2 = |r|^2 / (2N - k) (Hartley & Zisserman, 2nd ed., 5.1.3).
  if (CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR < 7) {
    double n_points = 0;
    for (const auto& o : obj) n_points += double(o.size());
    int k_intr = 9;
    if (flags & cv::CALIB_FIX_ASPECT_RATIO) k_intr -= 1;
    if (flags & cv::CALIB_FIX_PRINCIPAL_POINT) k_intr -= 2;
    if (flags & cv::CALIB_ZERO_TANGENT_DIST) k_intr -= 2;
    if (flags & cv::CALIB_FIX_K3) k_intr -= 1;
    const double k = k_intr + 6.0 * double(views.size());
    if (n_points > k) s.std_intr *= std::sqrt((n_points - k) / (2 * n_points - k));
  }
  return s;
}

}  // namespace

bool IntrinsicsOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (min_views < 3) os << "min_views = " << min_views << " must be >= 3";
  else if (coverage_cols < 1 || coverage_rows < 1)
    os << "coverage grid " << coverage_cols << "x" << coverage_rows << " must be >= 1x1";
  else return true;
  if (why) *why = os.str();
  return false;
}

double CornerCoverage(const std::vector<std::vector<Eigen::Vector2d>>& points, int width,
                      int height, int cols, int rows) {
  std::vector<char> hit(size_t(cols) * rows, 0);
  for (const auto& view : points)
    for (const auto& p : view) {
      const int c = int(std::floor((p.x() + 0.5) / width * cols));
      const int r = int(std::floor((p.y() + 0.5) / height * rows));
      if (c >= 0 && c < cols && r >= 0 && r < rows) hit[size_t(r) * cols + c] = 1;
    }
  return double(std::count(hit.begin(), hit.end(), 1)) / double(hit.size());
}

IntrinsicsSummary CalibrateIntrinsics(const std::vector<CalibrationView>& views, int width,
                                      int height, const IntrinsicsOptions& options) {
  std::string why;
  PANOPTES_CHECK(options.IsValid(&why));
  PANOPTES_INPUT_CHECK(width > 0 && height > 0, kSource,
                       "image size " << width << "x" << height << " must be positive");
  std::vector<const CalibrationView*> usable;
  for (const auto& v : views) {
    PANOPTES_INPUT_CHECK(v.object_points.size() == v.image_points.size(), kSource,
                         "view '" << v.name << "' has " << v.object_points.size()
                                  << " object points but " << v.image_points.size()
                                  << " image points");
    if (v.image_points.size() >= 4) usable.push_back(&v);
  }
  PANOPTES_INPUT_CHECK(int(usable.size()) >= options.min_views, kSource,
                       "only " << usable.size() << " usable view(s) of " << views.size()
                               << "; at least " << options.min_views
                               << " views of the target at different poses are needed");
  bool same_layout = true;
  for (const auto* v : usable) same_layout &= v->image_points.size() == usable[0]->image_points.size();
  if (same_layout) {
    PANOPTES_INPUT_CHECK(MaxDisplacementFromFirst(usable) > 1.0, kSource,
                         "all " << usable.size()
                                << " views show the target at one pose (corners move < 1 px); "
                                   "move or tilt the target between views");
  }

  const int flags = OpenCvFlags(options);
  std::vector<bool> rejected(views.size(), false);
  Solution s = Solve(usable, width, height, flags);
  if (options.outlier_view_factor > 0 && usable.size() > size_t(options.min_views)) {
    std::vector<double> errs(s.per_view.begin<double>(), s.per_view.end<double>());
    const double limit = options.outlier_view_factor * Median(errs);
    std::vector<const CalibrationView*> kept;
    for (size_t i = 0; i < usable.size(); ++i) {
      if (errs[i] > limit) rejected[usable[i] - views.data()] = true;
      else kept.push_back(usable[i]);
    }
    if (kept.size() < usable.size() && int(kept.size()) >= options.min_views) {
      usable = kept;
      s = Solve(usable, width, height, flags);
    } else {
      std::fill(rejected.begin(), rejected.end(), false);
    }
  }

  IntrinsicsSummary out;
  const double* K = s.K.ptr<double>();
  const double* d = s.dist.ptr<double>();
  out.camera = camera::CameraModel::FromPinhole(width, height, K[0], K[4], K[2], K[5],
                                                {d[0], d[1], d[2], d[3], d[4]});
  for (int i = 0; i < camera::BrownConrady::kNumParams && i < s.std_intr.rows; ++i)
    out.stddev[i] = s.std_intr.at<double>(i);
  out.rms_px = s.rms;
  out.view_rejected = rejected;
  out.view_rms_px.assign(views.size(), 0.0);
  out.T_cam_target.assign(views.size(), geometry::Pose::Identity());
  std::vector<std::vector<Eigen::Vector2d>> used_points;
  for (size_t k = 0; k < usable.size(); ++k) {
    const size_t i = usable[k] - views.data();
    out.view_rms_px[i] = s.per_view.at<double>(int(k));
    cv::Mat R;
    cv::Rodrigues(s.rvecs[k], R);
    Eigen::Matrix3d Re;
    cv::cv2eigen(R, Re);
    out.T_cam_target[i].linear() = Re;
    out.T_cam_target[i].translation() =
        Eigen::Vector3d(s.tvecs[k].at<double>(0), s.tvecs[k].at<double>(1), s.tvecs[k].at<double>(2));
    used_points.push_back(usable[k]->image_points);
  }
  // Rejected views: their pose and reprojection error under the final model, for the report.
  for (size_t i = 0; i < views.size(); ++i) {
    if (!rejected[i]) continue;
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> p, reproj;
    for (const auto& q : views[i].object_points) o.emplace_back(q.x(), q.y(), q.z());
    for (const auto& q : views[i].image_points) p.emplace_back(q.x(), q.y());
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(o, p, s.K, s.dist, rvec, tvec)) continue;
    cv::projectPoints(o, rvec, tvec, s.K, s.dist, reproj);
    double sq = 0;
    for (size_t j = 0; j < p.size(); ++j) sq += std::pow(cv::norm(p[j] - reproj[j]), 2);
    out.view_rms_px[i] = std::sqrt(sq / p.size());
  }
  out.views_used = int(usable.size());
  out.views_rejected = int(std::count(rejected.begin(), rejected.end(), true));
  out.coverage = CornerCoverage(used_points, width, height, options.coverage_cols, options.coverage_rows);
  if (out.coverage < 0.5) {
    out.message = "corners cover only " + std::to_string(int(out.coverage * 100)) +
                  " % of the frame: focal length, principal point and distortion are poorly "
                  "constrained (METHOD.md 1, Fig. 3)";
  }
  return out;
}

}  // namespace panoptes::calib
