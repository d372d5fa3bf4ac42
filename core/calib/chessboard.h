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
  // Reject a detection whose grid has a kink: a fourth difference of corner positions along a
  // row or column above max(this, 6 x their median), pixels. Perspective and lens distortion
  // bend a grid smoothly (fourth differences ~0); a corner displaced by d adds 6 d.
  double max_grid_kink_px = 1.5;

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

// Fourth differences of a row-major cols x rows corner grid along its rows and columns (needs
// >= 5 corners on a line), pixels: the largest and the median.
struct GridKink {
  double worst_px = 0, median_px = 0;
};
GridKink MeasureGridKink(const std::vector<Eigen::Vector2d>& corners, int cols, int rows);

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
