#include "sim/pixel_rays.h"

#include <deque>
#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace panoptes::sim {

PixelRays::PixelRays(const camera::CameraModel& cam) : width_(cam.width), height_(cam.height) {
  const size_t stride = size_t(width_) + 1;
  corners_.assign(2 * stride * (size_t(height_) + 1), 0.0f);
  valid_.assign(stride * (size_t(height_) + 1), 0);
  const double* P = cam.params.data();
  using camera::BrownConrady;
  // Each row of corners solved from its left neighbour: the same table for any thread count.
  tbb::parallel_for(tbb::blocked_range<int>(0, height_ + 1, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j < rows.end(); ++j) {
      double prev[2];
      bool have_prev = false;
      for (int i = 0; i <= width_; ++i) {
        const double xd[2] = {(i - 0.5 - P[BrownConrady::kCx]) / P[BrownConrady::kFx], (j - 0.5 - P[BrownConrady::kCy]) / P[BrownConrady::kFy]};
        double xn[2];
        const bool ok = have_prev ? BrownConrady::Undistort(P, xd, prev, xn) : BrownConrady::Undistort(P, xd, xn);
        const size_t k = size_t(j) * stride + size_t(i);
        valid_[k] = ok;
        if (ok) corners_[2 * k] = float(xn[0]), corners_[2 * k + 1] = float(xn[1]), prev[0] = xn[0], prev[1] = xn[1];
        have_prev = ok;
      }
    }
  });
}

std::shared_ptr<const PixelRays> PixelRays::For(const camera::CameraModel& cam) {
  static std::mutex mutex;
  static std::deque<std::pair<camera::CameraModel, std::shared_ptr<const PixelRays>>> cache;  // 8 most recent
  auto same = [&](const camera::CameraModel& c) { return c.width == cam.width && c.height == cam.height && c.params == cam.params; };
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& [c, t] : cache)
      if (same(c)) return t;
  }
  std::shared_ptr<const PixelRays> t(new PixelRays(cam));
  std::lock_guard<std::mutex> lock(mutex);
  cache.emplace_front(cam, t);
  if (cache.size() > 8) cache.pop_back();
  return t;
}

}  // namespace panoptes::sim
