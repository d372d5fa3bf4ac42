// An image-based estimate of the ROI's registration error, for data without a truth (issue 9):
// phase correlation between two layers in their overlap, tile by tile. Each tile's shift is
// how far one layer's image lies from the other's there; seen from the eye, its angle is the
// inter-layer registration error the truth measures in simulation (validated there: the pano
// stage's `image_registration`).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/pano/roi.h"

namespace panoptes::pano {

struct RegistrationOptions {
  int tile = 64;  // pixels, square; tiles on a grid of this step, wholly inside the overlap
  // Tiles whose correlation peak (cv::phaseCorrelate's response, 0..1) is below this carry too
  // little common structure to trust (sky, flat walls, a band that does not see the edge).
  double min_response = 0.15;

  bool IsValid(std::string* why) const;
};

struct TileShift {
  cv::Rect tile;
  cv::Point2d shift_px;  // where b's content lies relative to a's, ROI pixels
  double response = 0;
  double arcmin = 0;  // the shift's angle seen from the eye
};

struct PairRegistration {
  std::string a, b;
  int tiles_in_overlap = 0;
  std::vector<TileShift> tiles;  // those kept
  // Over the kept tiles; null (with `why_null`) when none was kept:
  //  - each tile's shift angle: its median and p95. A tile's noise (different bands see
  //    different edges; resampling) adds to its magnitude and does not cancel;
  //  - the consistent shift: the per-axis median of the tiles' shift vectors, where the noise
  //    cancels, with its standard deviation (per axis, the median's under Gaussian scatter:
  //    MedianStandardError, core/common/statistics.h) and its angle at the ROI centre.
  std::optional<double> tile_arcmin_median, tile_arcmin_p95;
  std::optional<cv::Point2d> consistent_shift_px, consistent_shift_std_px;
  std::optional<double> consistent_arcmin;
  std::string why_null;
};

// What the tiles correlate: the image's smoothed gradient magnitude (CV_32F).
cv::Mat RegistrationFeature(const cv::Mat& image);

// Per tile: phase correlation (Hann window) of the two layers' gradient magnitudes (the same
// edges show in every band, their brightness does not), refined by ECC to about 0.1 px.
PairRegistration EstimatePairRegistration(const RoiSpec& roi, const RoiLayer& a, const RoiLayer& b,
                                          const RegistrationOptions& options = {});
// The same from the layers' features made beforehand (RegistrationFeature of each layer's image:
// once per layer for all of its pairs).
PairRegistration EstimatePairRegistration(const RoiSpec& roi, const RoiLayer& a, const RoiLayer& b, const cv::Mat& feature_a,
                                          const cv::Mat& feature_b, const RegistrationOptions& options = {});

}  // namespace panoptes::pano
