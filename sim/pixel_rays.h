// The renderer's lens inverse: the camera-frame ray through any point of the image, by bilinear
// interpolation between the exact inverses (BrownConrady::Undistort) at the pixel corners. The
// distortion is smooth on the scale of a pixel, so the interpolated point reprojects to within
// 1e-3 px of where it was asked for, even through the wide-angle lens (tests/sim/renderer_test.cc
// measures it), at the cost of four loads per ray instead of Newton steps. Tables are computed
// once per camera model and kept for the most recent ones (a calibration renders many views
// through one lens).
#pragma once

#include <memory>
#include <vector>

#include "core/camera/brown_conrady.h"

namespace panoptes::sim {

class PixelRays {
 public:
  // The table of `camera` (computed on first use; shared, thread-safe).
  static std::shared_ptr<const PixelRays> For(const camera::CameraModel& camera);

  // Normalised image coordinates (x/z, y/z) of the point (x - 0.5 + sx, y - 0.5 + sy), sx, sy in
  // [0, 1], of pixel (x, y) (pixel centres at integers). False where a corner of the pixel is
  // outside the lens model; then BrownConrady::Undistort decides.
  bool At(int x, int y, float sx, float sy, float xn[2]) const {
    const size_t stride = size_t(width_) + 1, i = size_t(y) * stride + size_t(x);
    const float* a = &corners_[2 * i];
    const float* b = &corners_[2 * (i + stride)];
    if (!(valid_[i] & valid_[i + 1] & valid_[i + stride] & valid_[i + stride + 1])) return false;
    const float w00 = (1 - sx) * (1 - sy), w10 = sx * (1 - sy), w01 = (1 - sx) * sy, w11 = sx * sy;
    xn[0] = w00 * a[0] + w10 * a[2] + w01 * b[0] + w11 * b[2];
    xn[1] = w00 * a[1] + w10 * a[3] + w01 * b[1] + w11 * b[3];
    return true;
  }

 private:
  explicit PixelRays(const camera::CameraModel& camera);
  int width_ = 0, height_ = 0;
  std::vector<float> corners_;  // (width + 1) x (height + 1) corners, (x/z, y/z) each
  std::vector<unsigned char> valid_;
};

}  // namespace panoptes::sim
