#include "core/calib/chessboard.h"

#include <algorithm>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/calib/intrinsics.h"

namespace panoptes::calib {

bool ChessboardOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (cols < 2) os << "cols = " << cols << " must be >= 2 inner corners";
  else if (rows < 2) os << "rows = " << rows << " must be >= 2 inner corners";
  else if (refine.profile_half_width_px < 2) os << "refine.profile_half_width_px = " << refine.profile_half_width_px << " must be >= 2";
  else return true;
  if (why) *why = os.str();
  return false;
}

cv::Mat ToGray8(const cv::Mat& image, bool invert) {
  cv::Mat gray;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else gray = image;
  cv::Mat out;
  if (gray.depth() == CV_8U) {
    out = gray.clone();
  } else {
    cv::Mat f;
    gray.convertTo(f, CV_32F);
    std::vector<float> v(f.begin<float>(), f.end<float>());
    const size_t lo_i = v.size() / 200, hi_i = v.size() - 1 - v.size() / 200;
    std::nth_element(v.begin(), v.begin() + lo_i, v.end());
    const float lo = v[lo_i];
    std::nth_element(v.begin(), v.begin() + hi_i, v.end());
    const float hi = std::max(v[hi_i], lo + 1.0f);
    f.convertTo(out, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
  }
  if (invert) cv::bitwise_not(out, out);
  return out;
}

GridKink MeasureGridKink(const std::vector<Eigen::Vector2d>& p, int cols, int rows) {
  // Fourth differences along rows and columns: ~0 on any smooth (projective + distorted) grid,
  // 6 d at a corner displaced by d.
  std::vector<double> k;
  auto at = [&](int c, int r) { return p[size_t(r) * cols + c]; };
  for (int r = 0; r < rows; ++r)
    for (int c = 2; c + 2 < cols; ++c)
      k.push_back((at(c - 2, r) - 4 * at(c - 1, r) + 6 * at(c, r) - 4 * at(c + 1, r) + at(c + 2, r)).norm());
  for (int c = 0; c < cols; ++c)
    for (int r = 2; r + 2 < rows; ++r)
      k.push_back((at(c, r - 2) - 4 * at(c, r - 1) + 6 * at(c, r) - 4 * at(c, r + 1) + at(c, r + 2)).norm());
  GridKink g;
  if (k.empty()) return g;
  g.worst_px = *std::max_element(k.begin(), k.end());
  std::nth_element(k.begin(), k.begin() + k.size() / 2, k.end());
  g.median_px = k[k.size() / 2];
  return g;
}

ChessboardDetection DetectChessboard(const cv::Mat& image, const ChessboardOptions& options) {
  ChessboardDetection det;
  if (image.empty()) {
    det.message = "empty image";
    return det;
  }
  // The sector-based detector (Duda & Frese 2018) copes with blur, noise and strong distortion
  // and is fast; the classic quad detector can take a minute on a board of the wrong polarity.
  // The requested polarity is tried first, then the opposite (boards with a dark quiet zone).
  const cv::Mat gray = ToGray8(image, options.invert);
  cv::Mat flipped;
  cv::bitwise_not(gray, flipped);
  const cv::Size pattern(options.cols, options.rows);
  // Raw intensities (not the stretched 8-bit view) keep the full precision of 16-bit data.
  const cv::Mat raw = image.channels() == 1 ? image : ToGray8(image, false);
  std::string last_problem;
  for (int flags : {cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY,
                    cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY | cv::CALIB_CB_EXHAUSTIVE}) {
    for (const cv::Mat* g : std::initializer_list<const cv::Mat*>{&gray, &flipped}) {
      std::vector<cv::Point2f> corners;
      if (!cv::findChessboardCornersSB(*g, pattern, corners, flags)) continue;
      std::vector<Eigen::Vector2d> pts;
      for (const auto& p : corners) pts.emplace_back(p.x, p.y);
      RefineCornersByEdgeLines(raw, options.cols, options.rows, &pts, options.refine);
      const GridKink kink = MeasureGridKink(pts, options.cols, options.rows);
      if (kink.worst_px > std::max(options.max_grid_kink_px, 6.0 * kink.median_px)) {
        std::ostringstream os;
        os << "corner grid is inconsistent (fourth difference " << kink.worst_px << " px, median "
           << kink.median_px << " px)";
        last_problem = os.str();
        continue;
      }
      det.corners = std::move(pts);
      det.found = true;
      return det;
    }
  }
  std::ostringstream os;
  os << "no " << options.cols << "x" << options.rows << " chessboard found" << (options.invert ? " (image inverted)" : "");
  if (!last_problem.empty()) os << "; " << last_problem;
  det.message = os.str();
  return det;
}

std::vector<Eigen::Vector3d> ChessboardObjectPoints(int cols, int rows, double square_m) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(size_t(cols) * rows);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) pts.emplace_back(c * square_m, r * square_m, 0.0);
  return pts;
}


BoardDetections DetectBoardViews(const std::vector<NamedImage>& images, const ChessboardOptions& options,
                                 double square_m) {
  BoardDetections out;
  const auto object = ChessboardObjectPoints(options.cols, options.rows, square_m);
  for (size_t i = 0; i < images.size(); ++i) {
    const auto det = DetectChessboard(images[i].image, options);
    if (!det.found) {
      out.failures.push_back(images[i].name + ": " + det.message);
      continue;
    }
    out.views.push_back({images[i].name, object, det.corners});
    out.source_index.push_back(int(i));
  }
  return out;
}

}  // namespace panoptes::calib
