// Sub-pixel chessboard corner refinement by edge-line intersection.
//
// Each inner corner lies on two board lines (the row line through its row of corners and the
// column line through its column). Along each line, between neighbouring corners, the image
// has a straight (in perspective) or slightly curved (lens distortion) step edge. Its position
// across each pixel column (or row) is the centroid of the intensity differences across it —
// exact for an area-sampled step under any symmetric blur, and independent of the edge's
// polarity. A quadratic fitted to these edge points on both sides of the corner gives each line;
// the corner is their intersection. Many edge points average the noise down, which the
// gradient-orthogonality refiner (cv::cornerSubPix) cannot do.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace panoptes::calib {

struct CornerRefineOptions {
  int profile_half_width_px = 5;    // half-length of the centroid window across an edge
  double corner_clearance_px = 3.0; // skip edge samples this close to a corner (crossing edge)
  double max_shift_px = 1.5;        // keep the initial estimate if refinement moves it further

  bool IsValid(std::string* why) const;
};

// Refines `corners` (row-major cols x rows inner corners, pixels) in place on a single-channel
// image of any depth. Corners whose lines cannot be measured keep their initial position.
// Returns the number of corners refined.
int RefineCornersByEdgeLines(const cv::Mat& gray, int cols, int rows, std::vector<Eigen::Vector2d>* corners,
                             const CornerRefineOptions& options = {});

}  // namespace panoptes::calib
