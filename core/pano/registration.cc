#include "core/pano/registration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/common/error.h"
#include "core/common/statistics.h"
#include "core/common/units.h"

namespace panoptes::pano {

cv::Mat RegistrationFeature(const cv::Mat& image) {
  cv::Mat g = image;
  if (image.channels() == 3) cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
  cv::Mat f, gx, gy, mag;
  g.convertTo(f, CV_32F);
  cv::Sobel(f, gx, CV_32F, 1, 0, 3);
  cv::Sobel(f, gy, CV_32F, 0, 1, 3);
  cv::magnitude(gx, gy, mag);
  // Edges are a pixel or two wide: smoothed, they resample without bias (ECC interpolates
  // bilinearly).
  cv::GaussianBlur(mag, mag, cv::Size(0, 0), 1.5);
  return mag;
}

bool RegistrationOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (tile < 16 || tile > 1024) os << "tile must be within 16..1024 px";
  else if (!(min_response > 0 && min_response < 1)) os << "min_response must be within (0, 1)";
  else return true;
  *why = os.str();
  return false;
}

PairRegistration EstimatePairRegistration(const RoiSpec& roi, const RoiLayer& a, const RoiLayer& b, const RegistrationOptions& o) {
  return EstimatePairRegistration(roi, a, b, RegistrationFeature(a.image), RegistrationFeature(b.image), o);
}

PairRegistration EstimatePairRegistration(const RoiSpec& roi, const RoiLayer& a, const RoiLayer& b, const cv::Mat& ga, const cv::Mat& gb,
                                          const RegistrationOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "registration options", why);
  PANOPTES_CHECK_EQ(a.image.size(), b.image.size());
  PANOPTES_CHECK_EQ(a.valid.size(), a.image.size());
  PANOPTES_CHECK_EQ(b.valid.size(), b.image.size());
  PANOPTES_CHECK_EQ(ga.size(), a.image.size());
  PANOPTES_CHECK_EQ(gb.size(), b.image.size());
  PairRegistration out;
  out.a = a.name, out.b = b.name;
  const cv::Mat both = a.valid & b.valid;
  cv::Mat window;
  cv::createHanningWindow(window, cv::Size(o.tile, o.tile), CV_32F);
  std::vector<double> kept;
  for (int y = 1; y + o.tile < both.rows; y += o.tile)  // a pixel off the border: Sobel's edge
    for (int x = 1; x + o.tile < both.cols; x += o.tile) {
      const cv::Rect r(x, y, o.tile, o.tile);
      if (cv::countNonZero(both(r)) < o.tile * o.tile) continue;
      ++out.tiles_in_overlap;
      // Phase correlation finds the shift to about a quarter pixel (its sub-pixel peak is biased
      // toward whole pixels); ECC (Evangelidis & Psarakis 2008, a translation) refines it.
      const cv::Point2d c(x + o.tile / 2.0 - 0.5, y + o.tile / 2.0 - 0.5);
      double response = 0;
      // (Copies: with a window, phaseCorrelate multiplies its inputs in place at sizes DFT takes
      // unpadded.)
      const cv::Point2d coarse = cv::phaseCorrelate(ga(r).clone(), gb(r).clone(), window, &response);
      if (!(response >= o.min_response) || std::abs(coarse.x) > o.tile / 4.0 || std::abs(coarse.y) > o.tile / 4.0) continue;
      // ECC on the part of b the tile can reach (its gradients are taken over the whole input):
      // the correlation's shift, a pixel of ECC's own, and its filters' reach (the same estimate
      // as on the whole image but for float rounding and excursions beyond the reach, which
      // the check below rejects either way).
      const int reach = (o.tile + 3) / 4 + 4;
      const cv::Rect around = cv::Rect(x - reach, y - reach, o.tile + 2 * reach, o.tile + 2 * reach) & cv::Rect(0, 0, gb.cols, gb.rows);
      cv::Mat warp = (cv::Mat_<float>(2, 3) << 1, 0, float(x - around.x + coarse.x), 0, 1, float(y - around.y + coarse.y));
      try {
        // 20 iterations to a correlation step of 1e-4: within 0.012 px (median) and 0.05 px (p95)
        // of 100 to 1e-5 on the simulated flight's tiles, at 40 % of the time.
        cv::findTransformECC(ga(r).clone(), gb(around), warp, cv::MOTION_TRANSLATION,
                             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-4), cv::noArray(), 1);
      } catch (const cv::Exception&) {
        continue;  // did not converge
      }
      const cv::Point2d shift(warp.at<float>(0, 2) + around.x - x, warp.at<float>(1, 2) + around.y - y);
      if ((shift - coarse).dot(shift - coarse) > 1) continue;  // ECC wandered off the correlation peak
      const Eigen::Vector3d d0 = RoiPixelRay(roi, c.x, c.y).normalized(), d1 = RoiPixelRay(roi, c.x + shift.x, c.y + shift.y).normalized();
      const double arcmin = std::acos(std::clamp(d0.dot(d1), -1.0, 1.0)) / kArcmin;
      out.tiles.push_back({r, shift, response, arcmin});
      kept.push_back(arcmin);
    }
  if (kept.empty()) {
    out.why_null = out.tiles_in_overlap ? "no tile of the overlap correlates (response < " + std::to_string(o.min_response) + ")"
                                        : "the layers share no whole tile of " + std::to_string(o.tile) + " px";
    return out;
  }
  out.tile_arcmin_median = Median(kept);
  out.tile_arcmin_p95 = Quantile(kept, 0.95);
  std::vector<double> sx, sy;
  for (const auto& t : out.tiles) sx.push_back(t.shift_px.x), sy.push_back(t.shift_px.y);
  const cv::Point2d med(Median(sx), Median(sy));
  out.consistent_shift_px = med;
  out.consistent_shift_std_px = cv::Point2d(MedianStandardError(sx), MedianStandardError(sy));
  const double cx = roi.width / 2.0 - 0.5, cy = roi.height / 2.0 - 0.5;
  const Eigen::Vector3d d0 = RoiPixelRay(roi, cx, cy).normalized(), d1 = RoiPixelRay(roi, cx + med.x, cy + med.y).normalized();
  out.consistent_arcmin = std::acos(std::clamp(d0.dot(d1), -1.0, 1.0)) / kArcmin;
  return out;
}

}  // namespace panoptes::pano
