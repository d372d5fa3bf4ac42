#include "core/calib/chessboard.h"

#include <algorithm>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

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
  std::vector<cv::Point2f> corners;
  bool found = false;
  for (int flags : {cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY,
                    cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY | cv::CALIB_CB_EXHAUSTIVE})
    for (const cv::Mat* g : std::initializer_list<const cv::Mat*>{&gray, &flipped})
      if (!found) found = cv::findChessboardCornersSB(*g, pattern, corners, flags);
  if (!found) {
    std::ostringstream os;
    os << "no " << options.cols << "x" << options.rows << " chessboard found"
       << (options.invert ? " (image inverted)" : "");
    det.message = os.str();
    return det;
  }
  det.corners.reserve(corners.size());
  for (const auto& p : corners) det.corners.emplace_back(p.x, p.y);
  // Raw intensities (not the stretched 8-bit view) keep the full precision of 16-bit data.
  cv::Mat raw = image;
  if (raw.channels() != 1) raw = ToGray8(image, false);
  RefineCornersByEdgeLines(raw, options.cols, options.rows, &det.corners, options.refine);
  det.found = true;
  return det;
}

std::vector<Eigen::Vector3d> ChessboardObjectPoints(int cols, int rows, double square_m) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(size_t(cols) * rows);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) pts.emplace_back(c * square_m, r * square_m, 0.0);
  return pts;
}

}  // namespace panoptes::calib

#include "core/calib/intrinsics.h"

namespace panoptes::calib {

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
