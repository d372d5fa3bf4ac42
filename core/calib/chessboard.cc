#include "core/calib/chessboard.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/calib/intrinsics.h"
#include "core/calib/planar_target.h"
#include "core/common/error.h"

namespace panoptes::calib {

bool ChessboardOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  std::string inner;
  if (cols < 2) os << "cols = " << cols << " must be >= 2 inner corners";
  else if (rows < 2) os << "rows = " << rows << " must be >= 2 inner corners";
  else if (!refine.IsValid(&inner)) os << "refine." << inner;
  else if (!(max_board_residual_px > 0)) os << "max_board_residual_px = " << max_board_residual_px << " must be > 0";
  else if (!(board_residual_factor > 1)) os << "board_residual_factor = " << board_residual_factor << " must be > 1";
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

namespace {

// Residual of one corner under the board model of FitBoardImage. h: H row-major with h33 = 1
// (8), k: k1 k2 k3, c: centre (pixels).
struct BoardCornerResidual {
  double col, row, u, v, f;
  template <typename T>
  bool operator()(const T* h, const T* k, const T* c, T* r) const {
    const T X = T(col), Y = T(row);
    const T w = h[6] * X + h[7] * Y + T(1);
    if (!(w > T(1e-12))) return false;
    const T x = (h[0] * X + h[1] * Y + h[2]) / w, y = (h[3] * X + h[4] * Y + h[5]) / w;
    const T r2 = x * x + y * y;
    const T radial = T(1) + r2 * (k[0] + r2 * (k[1] + r2 * k[2]));
    r[0] = c[0] + T(f) * x * radial - T(u);
    r[1] = c[1] + T(f) * y * radial - T(v);
    return true;
  }
};

}  // namespace

BoardFit FitBoardImage(const std::vector<Eigen::Vector2d>& corners, int cols, int rows, int width, int height) {
  PANOPTES_CHECK(corners.size() == size_t(cols) * rows && cols >= 2 && rows >= 2 && width > 0 && height > 0);
  BoardFit fit;
  const double f = 0.5 * std::hypot(width, height);
  double c[2] = {0.5 * (width - 1), 0.5 * (height - 1)};
  std::vector<Eigen::Vector3d> grid;
  std::vector<Eigen::Vector2d> normalised;
  for (int r = 0; r < rows; ++r)
    for (int q = 0; q < cols; ++q) {
      const auto& p = corners[size_t(r) * cols + q];
      grid.emplace_back(q, r, 0);
      normalised.emplace_back((p.x() - c[0]) / f, (p.y() - c[1]) / f);
    }
  Eigen::Matrix3d H0;
  try {
    H0 = PlaneHomography(grid, normalised, "board fit");
  } catch (const InputError&) {  // corners that determine no homography fit no board
    return fit;
  }
  if (std::abs(H0(2, 2)) < 1e-12) return fit;
  double h[8], k[3] = {0, 0, 0};
  for (int i = 0; i < 8; ++i) h[i] = H0(i / 3, i % 3) / H0(2, 2);
  ceres::Problem problem;
  // Robust: one mislocated corner must not drag the model towards itself.
  for (size_t i = 0; i < corners.size(); ++i)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BoardCornerResidual, 2, 8, 3, 2>(new BoardCornerResidual{
                                 grid[i].x(), grid[i].y(), corners[i].x(), corners[i].y(), f}),
                             new ceres::CauchyLoss(0.5), h, k, c);
  if (corners.size() < 12) problem.SetParameterBlockConstant(k);  // too few corners for the lens terms
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return fit;
  fit.converged = true;
  for (size_t i = 0; i < corners.size(); ++i) {
    double r[2];
    if (!BoardCornerResidual{grid[i].x(), grid[i].y(), corners[i].x(), corners[i].y(), f}(h, k, c, r)) {
      fit.converged = false;
      return fit;
    }
    fit.residual_px.push_back(std::hypot(r[0], r[1]));
  }
  const auto worst = std::max_element(fit.residual_px.begin(), fit.residual_px.end());
  fit.worst_px = *worst;
  fit.worst_index = int(worst - fit.residual_px.begin());
  std::vector<double> sorted = fit.residual_px;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  fit.median_px = sorted[sorted.size() / 2];
  return fit;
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
      // The detector numbers the corners from the board's colour: on the opposite polarity it
      // starts from the other end (a 9x6 board inverted is the board turned 180 deg). Keep the
      // requested polarity's numbering, so that every camera of a rig numbers alike.
      if (g == &flipped) std::reverse(corners.begin(), corners.end());
      std::vector<Eigen::Vector2d> pts;
      for (const auto& p : corners) pts.emplace_back(p.x, p.y);
      RefineCornersByEdgeLines(raw, options.cols, options.rows, &pts, options.refine);
      const BoardFit fit = FitBoardImage(pts, options.cols, options.rows, image.cols, image.rows);
      std::ostringstream os;
      if (!fit.converged) {
        os << "corner grid does not fit a board seen through a lens (model fit failed)";
        last_problem = os.str();
        continue;
      }
      if (fit.worst_px > std::max(options.max_board_residual_px, options.board_residual_factor * fit.median_px)) {
        os << "corner grid is inconsistent: corner " << fit.worst_index % options.cols << "," << fit.worst_index / options.cols
           << " is " << fit.worst_px << " px off the board model (median " << fit.median_px << " px)";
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
