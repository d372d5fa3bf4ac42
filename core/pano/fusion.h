// Multispectral fusion of the ROI's layers for display (issues 9, 20): the blended visible
// layers and the LWIR layer into one 8-bit BGR image. The paper's Fig. 7 overlays the thermal
// image's hot regions on the visible one (thermal priority).
#pragma once

#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace panoptes::pano {

enum class FusionMode {
  kVisible,          // the visible layers only
  kThermalPriority,  // visible, with LWIR (colour-mapped) blended in over its hot regions (HotRegionWeight)
  kAlpha,            // alpha * visible + (1 - alpha) * colour-mapped LWIR where both exist
  kColormap,         // the LWIR layer colour-mapped alone
};
// "vis" | "thermal-priority" | "alpha" | "colormap"; false for any other name.
bool ParseFusionMode(const std::string& name, FusionMode* mode);
const char* FusionModeName(FusionMode mode);

struct FusionOptions {
  double alpha = 0.5;
  // Thermal priority: regions warmer than their surroundings, found on the denoised layer (an
  // uncalibrated LWIR camera gives counts, not kelvin, so every threshold is in units of the
  // layer's own noise: its robust std from neighbour differences, the camera's NETD).
  double denoise_px = 1;       // Gaussian sigma of the denoising
  double background_px = 12;   // Gaussian sigma of the local background (normalised over the valid pixels)
  double hot_sigma = 8;        // a region's seed: excess over the background >= this many noise stds
  double warm_sigma = 4;       // ... grown by hysteresis down to this
  int min_area_px = 9;         // smaller regions are dropped (no speckle)
  double blend_px = 1;         // the soft fringe outside a region: 1 + 2 blend_px px of a Gaussian of this sigma
  // The LWIR layer's noise std in its units; 0: estimated from the layer itself. A layer
  // resampled from a smaller frame has correlated neighbours (its estimate too low): pass the
  // source frame's, ImageNoiseStd(frame).
  double noise_std = 0;
  // Display stretch: each band from its `clip` to its 1 - `clip` quantile inside its coverage.
  double clip = 0.01;
  int colormap = cv::COLORMAP_INFERNO;

  bool IsValid(std::string* why) const;
};

// An image (any depth, 1 or 3 channels) stretched to 8 bits between its clip quantiles inside
// `mask` (CV_8U, non-zero where valid; the quantiles of every 2nd row and column); 0 outside
// the mask.
cv::Mat StretchTo8Bit(const cv::Mat& image, const cv::Mat& mask, double clip);

// The robust std of an image's pixel noise (1 channel): the median absolute difference of
// horizontal neighbours (both inside `valid`; empty: all; on every 2nd row) over 0.6745 sqrt(2). Structure
// inflates it (a conservative threshold).
double ImageNoiseStd(const cv::Mat& image, const cv::Mat& valid = cv::Mat());

// The LWIR layer's weight in thermal priority (CV_32F, 0..1): inside each hot region the excess
// over the background ramps it from 0 at warm_sigma to 1 at hot_sigma; outside, the soft
// fringe; 0 where `valid` is 0. `lwir`: 1 channel, any depth, hotter brighter.
cv::Mat HotRegionWeight(const cv::Mat& lwir, const cv::Mat& valid, const FusionOptions& options = {});

// `vis` / `vis_coverage`: BlendLayers' output (empty when the ROI has no visible layer);
// `lwir` / `lwir_valid`: the LWIR layer (empty when none). CV_8UC3; black where nothing is seen.
cv::Mat Fuse(const cv::Mat& vis, const cv::Mat& vis_coverage, const cv::Mat& lwir, const cv::Mat& lwir_valid, FusionMode mode,
             const FusionOptions& options = {});

}  // namespace panoptes::pano
