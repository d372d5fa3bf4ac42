// Chessboard detection in any band (docs/method.md 1): the LWIR image of the heated target is a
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
  // Mislocated corners: each board is fitted by a homography and a radial lens polynomial about
  // the image centre (FitBoardImage); a corner whose residual exceeds max(this,
  // board_residual_factor x the median residual) is mislocated, pixels. Perspective and strong
  // lens distortion fit to the detection noise (OpenCV's real k1 = -0.42 views: median
  // 0.11-0.21 px, worst 0.23-0.86 px, worst / median <= 4.1); a corner displaced by 2 px or a
  // swapped row does not (tests/core/board_fit_test.cc).
  double max_board_residual_px = 1.0;
  double board_residual_factor = 6.0;
  // A mislocated corner is dropped and the view kept while at least this fraction of the corners
  // remains and they span at least min_spread_fraction of the board's area (in grid units: the
  // pose stays constrained). Otherwise the grid is inconsistent as a whole (swapped rows, a
  // mis-ordered detection) and the view is refused.
  double min_corner_fraction = 0.8;
  double min_spread_fraction = 0.6;
  // DetectBoardViews: a corner dropped in at least this fraction of the views (and in at least
  // 3) is a property of the board (a warped or misprinted square): reported once and left out
  // of every view.
  double board_defect_fraction = 0.25;

  bool IsValid(std::string* why) const;
};

// A corner left out of a view: its row-major grid index (col + cols x row) and its residual
// against the view's board model (pixels; NaN for a board defect the view itself did not flag).
struct DroppedCorner {
  int index = -1;
  double residual_px = 0;
};

struct ChessboardDetection {
  bool found = false;
  // Inner corners, row-major (x fastest), pixels, every corner of the grid (the dropped ones at
  // their detected position); empty unless found.
  std::vector<Eigen::Vector2d> corners;
  std::vector<DroppedCorner> dropped;  // mislocated corners, left out of the calibration
  // +1 or -1: the sense in which the numbering turns (column direction x row direction in the
  // image). One board seen from its printed side always turns the same way; a view that turns
  // the other way has a mirrored numbering.
  int handedness = 0;
  std::string how;      // which image and detector found it, e.g. "inverted, exhaustive"
  std::string message;  // why not found
  std::vector<std::string> warnings;
};

// 8-bit single-channel view of any 8/16-bit, 1/3/4-channel image (3/4 channels: luminance);
// 16-bit data is stretched between its 0.5 % and 99.5 % percentiles (thermal counts rarely fill
// the range).
cv::Mat ToGray8(const cv::Mat& image, bool invert);

// The image with its local mean removed and its local contrast normalised (Gaussian windows of
// about two board squares), stretched to 8 bits: a low-contrast board under non-uniform heating
// or a bright sky becomes a uniform-contrast pattern.
cv::Mat LocalContrastNormalised(const cv::Mat& gray8, double sigma_px);

ChessboardDetection DetectChessboard(const cv::Mat& image, const ChessboardOptions& options);

// Fit of one board's corners by a homography H of the board plane into normalised image
// coordinates and a radial polynomial about the image centre c (robust least squares):
//   u = c + f x (1 + k1 r^2 + k2 r^4 + k3 r^6),  x = dehom(H [col, row, 1]),  f = half diagonal.
// The model a grid follows under any pose and any radially distorted lens, so its residuals
// measure detection errors, not geometry.
struct BoardFit {
  bool converged = false;  // residuals below are of every corner; statistics of the used ones
  std::vector<double> residual_px;  // per corner, row-major
  double worst_px = 0, median_px = 0;
  int worst_index = -1;
};
// `use` (optional, one flag per corner) leaves corners out of the fit.
BoardFit FitBoardImage(const std::vector<Eigen::Vector2d>& corners, int cols, int rows, int width, int height,
                       const std::vector<bool>* use = nullptr);

// Planar object points of the inner corners in the target frame (x along columns, y along rows,
// z = 0), metres, row-major like the detections.
std::vector<Eigen::Vector3d> ChessboardObjectPoints(int cols, int rows, double square_m);

struct CalibrationView;  // core/calib/intrinsics.h

struct NamedImage {
  std::string name;  // file name or view id, used in messages
  cv::Mat image;
};

// A corner dropped from one view.
struct ViewCornerDrop {
  std::string view;
  DroppedCorner corner;
};

// A corner mislocated in many views: a property of the board, left out of every view.
struct BoardDefect {
  int index = -1;          // row-major grid index
  int views_flagged = 0;   // views whose board model rejected it
  double median_residual_px = 0;
};

struct BoardDetections {
  std::vector<CalibrationView> views;        // one per image where the board was found
  std::vector<std::string> failures;         // "<name>: <why>" per image where it was not
  std::vector<int> source_index;             // views[i] came from images[source_index[i]]
  std::vector<ViewCornerDrop> dropped_corners;  // per view, the board defects excluded
  std::vector<BoardDefect> board_defects;
  std::vector<std::string> warnings;         // "<name>: <warning>"
};

// Detects the board in every image (in parallel; the result does not depend on the thread
// count); images where it is not found are reported, not fatal. Views whose numbering turns
// against the majority of the views are refused (a mirrored numbering).
BoardDetections DetectBoardViews(const std::vector<NamedImage>& images, const ChessboardOptions& options,
                                 double square_m);

}  // namespace panoptes::calib
