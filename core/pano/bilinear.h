#pragma once
// The ROI's sampler: a frame at float maps, bilinear, as OpenCV computes it (the maps to a 32nd of
// a pixel; 15-bit integer weights for 8-bit frames, float weights for 16-bit ones), so that it is
// cv::remap(INTER_LINEAR, BORDER_TRANSPARENT) to the bit on the maps the ROI makes. OpenCV 4.6 has
// no SIMD path for 16-bit frames (the LWIR camera's); this one computes 8 pixels at a time with
// AVX2 where the processor has it, for 8-bit grey, 8-bit BGR and 16-bit grey.

#include <opencv2/core.hpp>

namespace panoptes::pano {

// Whether RemapBilinear takes frames of this type (CV_8UC1, CV_8UC3, CV_16UC1).
bool RemapBilinearTakes(int type);

// What dst holds where the map sees nothing: its own value (cv::remap's BORDER_TRANSPARENT), or 0
// (the transparent remap into a zeroed dst, without zeroing it first).
enum class Unseen { kKeep, kZero };

// dst(v, u) = the bilinear sample of src at (map_u(v, u), map_v(v, u)), rounded as cv::remap's
// fixed point does; where map_u or map_v is negative or NaN (the map sees nothing) as `unseen`
// says. Every other map entry must lie within [0, cols - 1 - 1/32] x [0, rows - 1 - 1/32] (both
// neighbours in the frame), which is checked: an entry beyond aborts (cv::remap would skip it).
// dst: map-sized, src's type (made so if it is not). `allow_vector` false: the portable loop alone
// (what a processor without AVX2 runs; for tests).
void RemapBilinear(const cv::Mat& src, const cv::Mat& map_u, const cv::Mat& map_v, cv::Mat* dst, Unseen unseen = Unseen::kKeep,
                   bool allow_vector = true);

}  // namespace panoptes::pano
