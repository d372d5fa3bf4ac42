#include "core/pano/fusion.h"

#include <algorithm>
#include <sstream>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/common/error.h"

namespace panoptes::pano {
namespace {

// The q-quantile of a single-channel image's values inside `mask`.
double Quantile(const cv::Mat& one, const cv::Mat& mask, double q) {
  std::vector<float> v;
  v.reserve(size_t(one.total()));
  cv::Mat f;
  one.convertTo(f, CV_32F);
  for (int r = 0; r < f.rows; ++r)
    for (int c = 0; c < f.cols; ++c)
      if (mask.at<uint8_t>(r, c)) v.push_back(f.at<float>(r, c));
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

cv::Mat Gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
  return g;
}

cv::Mat ToBgr(const cv::Mat& image8) {
  if (image8.channels() == 3) return image8;
  cv::Mat c;
  cv::cvtColor(image8, c, cv::COLOR_GRAY2BGR);
  return c;
}

}  // namespace

bool ParseFusionMode(const std::string& name, FusionMode* mode) {
  for (FusionMode m : {FusionMode::kVisible, FusionMode::kThermalPriority, FusionMode::kAlpha, FusionMode::kColormap})
    if (name == FusionModeName(m)) return *mode = m, true;
  return false;
}

const char* FusionModeName(FusionMode mode) {
  switch (mode) {
    case FusionMode::kVisible: return "vis";
    case FusionMode::kThermalPriority: return "thermal-priority";
    case FusionMode::kAlpha: return "alpha";
    case FusionMode::kColormap: return "colormap";
  }
  return "?";
}

bool FusionOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(alpha >= 0 && alpha <= 1)) os << "alpha must be within 0..1";
  else if (!(hot_fraction > 0 && hot_fraction < 1)) os << "hot_fraction must be within (0, 1)";
  else if (!(clip >= 0 && clip < 0.5)) os << "clip must be within [0, 0.5)";
  else return true;
  *why = os.str();
  return false;
}

cv::Mat StretchTo8Bit(const cv::Mat& image, const cv::Mat& mask, double clip) {
  PANOPTES_CHECK_EQ(mask.type(), CV_8U);
  PANOPTES_CHECK_EQ(mask.size(), image.size());
  const cv::Mat one = Gray(image);
  const double lo = Quantile(one, mask, clip), hi = Quantile(one, mask, 1 - clip);
  const double scale = hi > lo ? 255.0 / (hi - lo) : 1.0;
  cv::Mat out;
  image.convertTo(out, CV_8U, scale, -lo * scale);  // saturating
  out.setTo(cv::Scalar::all(0), mask == 0);
  return out;
}

cv::Mat Fuse(const cv::Mat& vis, const cv::Mat& vis_cov, const cv::Mat& lwir, const cv::Mat& lwir_valid, FusionMode mode,
             const FusionOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "fusion options", why);
  const bool has_vis = !vis.empty(), has_lwir = !lwir.empty();
  PANOPTES_INPUT_CHECK(has_vis || mode == FusionMode::kColormap, "fusion", "mode " << FusionModeName(mode) << " needs a visible layer");
  PANOPTES_INPUT_CHECK(has_lwir || mode == FusionMode::kVisible, "fusion", "mode " << FusionModeName(mode) << " needs an LWIR layer");
  const cv::Size size = has_vis ? vis.size() : lwir.size();
  cv::Mat vis8 = has_vis ? ToBgr(StretchTo8Bit(vis, vis_cov, o.clip)) : cv::Mat(size, CV_8UC3, cv::Scalar::all(0));
  if (mode == FusionMode::kVisible) return vis8;
  PANOPTES_CHECK_EQ(lwir.size(), size);
  PANOPTES_CHECK_EQ(lwir.channels(), 1);
  const cv::Mat lwir8 = StretchTo8Bit(lwir, lwir_valid, o.clip);
  cv::Mat thermal;
  cv::applyColorMap(lwir8, thermal, o.colormap);
  thermal.setTo(cv::Scalar::all(0), lwir_valid == 0);
  if (mode == FusionMode::kColormap) return thermal;
  const cv::Mat only_lwir = lwir_valid & (has_vis ? vis_cov == 0 : cv::Mat(size, CV_8U, cv::Scalar(255)));
  cv::Mat out = vis8.clone();
  if (mode == FusionMode::kThermalPriority) {
    cv::Mat f;
    lwir.convertTo(f, CV_32F);
    thermal.copyTo(out, (f > Quantile(f, lwir_valid, 1 - o.hot_fraction)) & lwir_valid);
    ToBgr(lwir8).copyTo(out, only_lwir);
  } else {  // alpha
    cv::Mat mixed;
    cv::addWeighted(vis8, o.alpha, thermal, 1 - o.alpha, 0, mixed);
    mixed.copyTo(out, lwir_valid & vis_cov);
    thermal.copyTo(out, only_lwir);
  }
  return out;
}

}  // namespace panoptes::pano
