// Multispectral fusion of the ROI's layers for display (issue 9): the blended visible layers
// and the LWIR layer into one 8-bit BGR image. The paper's Fig. 7 overlays the thermal image's
// hot regions on the visible one (thermal priority).
#pragma once

#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace panoptes::pano {

enum class FusionMode {
  kVisible,          // the visible layers only
  kThermalPriority,  // visible, with LWIR (colour-mapped) on its hottest `hot_fraction` of pixels
  kAlpha,            // alpha * visible + (1 - alpha) * colour-mapped LWIR where both exist
  kColormap,         // the LWIR layer colour-mapped alone
};
// "vis" | "thermal-priority" | "alpha" | "colormap"; false for any other name.
bool ParseFusionMode(const std::string& name, FusionMode* mode);
const char* FusionModeName(FusionMode mode);

struct FusionOptions {
  double alpha = 0.5;
  // Thermal priority: the hottest this fraction of the LWIR layer's pixels take priority (an
  // uncalibrated LWIR camera gives no temperature to threshold; a fixed share of its hottest
  // pixels shows what stands out: sun-heated roofs and asphalt, warm windows, engines, people).
  double hot_fraction = 0.05;
  // Display stretch: each band from its `clip` to its 1 - `clip` quantile inside its coverage.
  double clip = 0.01;
  int colormap = cv::COLORMAP_INFERNO;

  bool IsValid(std::string* why) const;
};

// An image (any depth, 1 or 3 channels) stretched to 8 bits between its clip quantiles inside
// `mask` (CV_8U, non-zero where valid); 0 outside the mask.
cv::Mat StretchTo8Bit(const cv::Mat& image, const cv::Mat& mask, double clip);

// `vis` / `vis_coverage`: BlendLayers' output (empty when the ROI has no visible layer);
// `lwir` / `lwir_valid`: the LWIR layer (empty when none). CV_8UC3; black where nothing is seen.
cv::Mat Fuse(const cv::Mat& vis, const cv::Mat& vis_coverage, const cv::Mat& lwir, const cv::Mat& lwir_valid, FusionMode mode,
             const FusionOptions& options = {});

}  // namespace panoptes::pano
