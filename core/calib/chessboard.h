// Chessboard detection in any band (METHOD.md 1): the LWIR image of the heated target is a
// negative of the visible one, so it is inverted before detection.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/calib/corner_refine.h"

namespace panoptes::calib {

struct ChessboardOptions {
  int cols = 9;  // inner corners along the board's x (columns); >= 2
  int rows = 6;  // inner corners along the board's y (rows); >= 2
  // Invert the image before detection: set for LWIR views of a heated plate with
  // low-emissivity squares (the pattern is negative there).
  bool invert = false;
  // Sub-pixel refinement by edge-line intersection (core/calib/corner_refine.h).
  CornerRefineOptions refine;
  // Reject a detection with a mislocated corner: each board is fitted by a homography and a
  // radial lens polynomial about the image centre (FitBoardImage); a corner whose residual
  // exceeds max(this, board_residual_factor x the median residual) is mislocated, pixels.
  // Perspective and strong lens distortion fit to the detection noise (OpenCV's real k1 = -0.42
  // views: median 0.11-0.21 px, worst 0.23-0.86 px, worst / median <= 4.1); a corner displaced by
  // 2 px or a swapped row does not (tests/core/board_fit_test.cc).
  double max_board_residual_px = 1.0;
  double board_residual_factor = 6.0;

  bool IsValid(std::string* why) const;
};

struct ChessboardDetection {
  bool found = false;
  // Inner corners, row-major (x fastest), pixels; empty unless found.
  std::vector<Eigen::Vector2d> corners;
  std::string message;  // why not found
};

// 8-bit single-channel view of any 8/16-bit, 1/3/4-channel image; 16-bit data is stretched
// between its 0.5 % and 99.5 % percentiles (thermal counts rarely fill the range).
cv::Mat ToGray8(const cv::Mat& image, bool invert);

ChessboardDetection DetectChessboard(const cv::Mat& image, const ChessboardOptions& options);

// Fit of one board's corners by a homography H of the board plane into normalised image
// coordinates and a radial polynomial about the image centre c (robust least squares):
//   u = c + f x (1 + k1 r^2 + k2 r^4 + k3 r^6),  x = dehom(H [col, row, 1]),  f = half diagonal.
// The model a grid follows under any pose and any radially distorted lens, so its residuals
// measure detection errors, not geometry.
struct BoardFit {
  bool converged = false;
  std::vector<double> residual_px;  // per corner, row-major
  double worst_px = 0, median_px = 0;
  int worst_index = -1;
};
BoardFit FitBoardImage(const std::vector<Eigen::Vector2d>& corners, int cols, int rows, int width, int height);

// Planar object points of the inner corners in the target frame (x along columns, y along rows,
// z = 0), metres, row-major like the detections.
std::vector<Eigen::Vector3d> ChessboardObjectPoints(int cols, int rows, double square_m);

struct CalibrationView;  // core/calib/intrinsics.h

struct NamedImage {
  std::string name;  // file name or view id, used in messages
  cv::Mat image;
};

struct BoardDetections {
  std::vector<CalibrationView> views;        // one per image where the board was found
  std::vector<std::string> failures;         // "<name>: <why>" per image where it was not
  std::vector<int> source_index;             // views[i] came from images[source_index[i]]
};

// Detects the board in every image; images where it is not found are reported, not fatal.
BoardDetections DetectBoardViews(const std::vector<NamedImage>& images, const ChessboardOptions& options,
                                 double square_m);

}  // namespace panoptes::calib
