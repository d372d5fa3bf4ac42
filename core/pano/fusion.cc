#include "core/pano/fusion.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "core/common/statistics.h"

namespace panoptes::pano {
namespace {

// The q-quantiles of a single-channel image's values inside `mask` (8- and 16-bit images by their
// values' counts: the same type-7 quantiles, without the selection).
std::vector<double> Quantiles(const cv::Mat& one, const cv::Mat& mask, std::initializer_list<double> qs) {
  auto each = [&](const cv::Mat& image, auto pixel, auto&& use) {  // every value inside the mask, as its type
    using T = decltype(pixel);
    for (int r = 0; r < image.rows; ++r) {
      const T* p = image.ptr<T>(r);
      const uint8_t* m = mask.ptr<uint8_t>(r);
      for (int c = 0; c < image.cols; ++c)
        if (m[c]) use(p[c]);
    }
  };
  std::vector<double> out;
  if (one.depth() == CV_8U || one.depth() == CV_16U) {
    std::vector<uint32_t> counts(one.depth() == CV_8U ? 256 : 65536, 0);
    uint64_t n = 0;
    auto count = [&](auto v) { ++counts[size_t(v)], ++n; };
    if (one.depth() == CV_8U) each(one, uint8_t(), count);
    else each(one, uint16_t(), count);
    for (double q : qs) out.push_back(n == 0 ? 0.0 : QuantileOfCounts(counts, n, q));
    return out;
  }
  cv::Mat f;
  if (one.depth() == CV_32F) f = one;
  else one.convertTo(f, CV_32F);
  std::vector<float> v;
  v.reserve(one.total());
  each(f, float(), [&](float x) { v.push_back(x); });
  if (v.empty()) return std::vector<double>(qs.size(), 0.0);
  return QuantilesByHistogram(v, qs);
}

// Every 2nd row and column of an image (a display stretch's statistics), its pixels copied as
// whole values of their size.
cv::Mat EverySecond(const cv::Mat& m) {
  cv::Mat out((m.rows + 1) / 2, (m.cols + 1) / 2, m.type());
  auto copy = [&](auto size) {
    struct Px {
      uint8_t b[decltype(size)::value];
    };
    for (int r = 0; r < out.rows; ++r) {
      const Px* in = m.ptr<Px>(2 * r);
      Px* o = out.ptr<Px>(r);
      for (int c = 0; c < out.cols; ++c) o[c] = in[2 * c];
    }
  };
  switch (m.elemSize()) {
    case 1: copy(std::integral_constant<size_t, 1>()); break;
    case 2: copy(std::integral_constant<size_t, 2>()); break;
    case 3: copy(std::integral_constant<size_t, 3>()); break;
    case 4: copy(std::integral_constant<size_t, 4>()); break;
    case 6: copy(std::integral_constant<size_t, 6>()); break;
    case 12: copy(std::integral_constant<size_t, 12>()); break;
    default:
      for (int r = 0; r < out.rows; ++r)
        for (int c = 0; c < out.cols; ++c) std::memcpy(out.ptr(r, c), m.ptr(2 * r, 2 * c), m.elemSize());
  }
  return out;
}

// f(r) for every row r of `rows`, the rows shared among threads (each row's result its own).
template <class F>
void ForEachRow(int rows, F&& f) {
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) f(i);
  });
}

cv::Mat Gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
  return g;
}

// A Gaussian blur normalised over the pixels `m` (CV_32F, 0 or 1) marks: invalid ones do not pull
// the average. A wide one (sigma of 6 px or more) on a grid sigma / 3 times coarser (area
// averages, blurred by 3 of its cells, interpolated back): the same smooth field within a
// fraction of its own variation, at a small part of the cost.
cv::Mat MaskedBlur(const cv::Mat& f, const cv::Mat& m, double sigma) {
  cv::Mat num, den;
  cv::Mat fm(f.size(), CV_32F);
  ForEachRow(f.rows, [&](int r) {
    const float *pf = f.ptr<float>(r), *pm = m.ptr<float>(r);
    float* o = fm.ptr<float>(r);
    for (int c = 0; c < f.cols; ++c) o[c] = pf[c] * pm[c];
  });
  const int k = int(sigma / 3);
  if (k >= 2 && f.cols >= 8 * k && f.rows >= 8 * k) {
    const cv::Size coarse((f.cols + k - 1) / k, (f.rows + k - 1) / k);
    cv::Mat a, b;
    cv::resize(fm, a, coarse, 0, 0, cv::INTER_AREA);
    cv::resize(m, b, coarse, 0, 0, cv::INTER_AREA);
    const double sx = sigma * coarse.width / f.cols, sy = sigma * coarse.height / f.rows;  // its cells' true size
    cv::GaussianBlur(a, a, cv::Size(), sx, sy, cv::BORDER_REPLICATE);
    cv::GaussianBlur(b, b, cv::Size(), sx, sy, cv::BORDER_REPLICATE);
    cv::resize(a, num, f.size(), 0, 0, cv::INTER_LINEAR);
    cv::resize(b, den, f.size(), 0, 0, cv::INTER_LINEAR);
  } else {
    cv::GaussianBlur(fm, num, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
    cv::GaussianBlur(m, den, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
  }
  ForEachRow(num.rows, [&](int r) {  // num / max(den, 1e-6), in place
    float* n = num.ptr<float>(r);
    const float* d = den.ptr<float>(r);
    for (int c = 0; c < num.cols; ++c) n[c] /= std::max(d[c], 1e-6f);
  });
  return num;
}

cv::Mat ToBgr(const cv::Mat& image8) {
  if (image8.channels() == 3) return image8;
  cv::Mat c;
  cv::cvtColor(image8, c, cv::COLOR_GRAY2BGR);
  return c;
}

}  // namespace

double ImageNoiseStd(const cv::Mat& image, const cv::Mat& mask) {
  PANOPTES_CHECK_EQ(image.channels(), 1);
  const cv::Mat valid = mask.empty() ? cv::Mat(image.size(), CV_8U, cv::Scalar(255)) : mask;
  // The neighbours' absolute differences on every 2nd row: the median of hundreds of thousands as
  // well. Those of an 8- or 16-bit image are integers: counted.
  auto each_difference = [&](auto&& use) {
    for (int r = 0; r < image.rows; r += 2) {
      const uint8_t* ok = valid.ptr<uint8_t>(r);
      for (int c = 0; c + 1 < image.cols; ++c)
        if (ok[c] && ok[c + 1]) use(r, c);
    }
  };
  double median = 0;
  if (image.depth() == CV_8U || image.depth() == CV_16U) {
    std::vector<uint32_t> counts(image.depth() == CV_8U ? 256 : 65536, 0);
    uint64_t n = 0;
    if (image.depth() == CV_8U)
      each_difference([&](int r, int c) { ++counts[size_t(std::abs(int(image.ptr<uint8_t>(r)[c + 1]) - int(image.ptr<uint8_t>(r)[c])))], ++n; });
    else
      each_difference([&](int r, int c) { ++counts[size_t(std::abs(int(image.ptr<uint16_t>(r)[c + 1]) - int(image.ptr<uint16_t>(r)[c])))], ++n; });
    if (n == 0) return 0;
    median = QuantileOfCounts(counts, n, 0.5);
  } else {
    cv::Mat f;
    image.convertTo(f, CV_32F);
    std::vector<float> d;
    d.reserve(f.total() / 2 + 1);
    each_difference([&](int r, int c) { d.push_back(std::abs(f.ptr<float>(r)[c + 1] - f.ptr<float>(r)[c])); });
    if (d.empty()) return 0;
    median = Median(std::move(d));
  }
  return median / (0.6745 * std::sqrt(2.0));
}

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
  else if (!(denoise_px > 0 && denoise_px <= 20 && background_px > denoise_px && background_px <= 500))
    os << "denoise_px must be within (0, 20] and background_px within (denoise_px, 500]";
  else if (!(warm_sigma > 0 && hot_sigma >= warm_sigma && hot_sigma < 1e6)) os << "need 0 < warm_sigma <= hot_sigma";
  else if (min_area_px < 1 || min_area_px > 1'000'000) os << "min_area_px must be within 1..1e6";
  else if (!(blend_px >= 0 && blend_px <= 20)) os << "blend_px must be within 0..20";
  else if (!(noise_std >= 0 && noise_std < 1e12)) os << "noise_std must be >= 0";
  else if (!(clip >= 0 && clip < 0.5)) os << "clip must be within [0, 0.5)";
  else return true;
  *why = os.str();
  return false;
}

cv::Mat StretchTo8Bit(const cv::Mat& image, const cv::Mat& mask, double clip) {
  PANOPTES_CHECK_EQ(mask.type(), CV_8U);
  PANOPTES_CHECK_EQ(mask.size(), image.size());
  // The statistics of every 2nd row and column (grey made of those alone), of every pixel when
  // the mask holds none there.
  const cv::Mat sub_mask = EverySecond(mask);
  const bool sampled = cv::countNonZero(sub_mask) > 0;
  const std::vector<double> q = sampled ? Quantiles(Gray(EverySecond(image)), sub_mask, {clip, 1 - clip}) : Quantiles(Gray(image), mask, {clip, 1 - clip});
  const double lo = q[0], hi = q[1];
  const double scale = hi > lo ? 255.0 / (hi - lo) : 1.0;
  cv::Mat out;
  image.convertTo(out, CV_8U, scale, -lo * scale);  // saturating
  out.setTo(cv::Scalar::all(0), mask == 0);
  return out;
}

cv::Mat HotRegionWeight(const cv::Mat& lwir, const cv::Mat& valid, const FusionOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "fusion options", why);
  PANOPTES_CHECK_EQ(lwir.channels(), 1);
  PANOPTES_CHECK_EQ(valid.size(), lwir.size());
  cv::Mat f, m(lwir.size(), CV_32F);
  lwir.convertTo(f, CV_32F);
  ForEachRow(m.rows, [&](int r) {
    const uint8_t* ok = valid.ptr<uint8_t>(r);
    float* pm = m.ptr<float>(r);
    for (int c = 0; c < m.cols; ++c) pm[c] = ok[c] ? 1.f : 0.f;
  });
  const double sigma = o.noise_std > 0 ? o.noise_std : ImageNoiseStd(lwir, valid);
  cv::Mat weight(lwir.size(), CV_32F, cv::Scalar(0));
  if (!(sigma > 0)) return weight;  // no noise to scale by: a synthetic or empty layer shows nothing hot
  const cv::Mat denoised = MaskedBlur(f, m, o.denoise_px);
  const cv::Mat background = MaskedBlur(denoised, m, o.background_px);
  // The excess over the background in noise stds; warm and hot where it reaches warm_sigma and
  // hot_sigma inside the layer.
  cv::Mat excess(lwir.size(), CV_32F), warm(lwir.size(), CV_8U), hot(lwir.size(), CV_8U);
  const float inv_sigma = float(1 / sigma), warm_at = float(o.warm_sigma), hot_at = float(o.hot_sigma);
  ForEachRow(f.rows, [&](int r) {
    const float *d = denoised.ptr<float>(r), *b = background.ptr<float>(r);
    const uint8_t* ok = valid.ptr<uint8_t>(r);
    float* e = excess.ptr<float>(r);
    uint8_t *pw = warm.ptr<uint8_t>(r), *ph = hot.ptr<uint8_t>(r);
    for (int c = 0; c < f.cols; ++c) {
      e[c] = (d[c] - b[c]) * inv_sigma;
      pw[c] = ok[c] && e[c] >= warm_at ? 255 : 0, ph[c] = ok[c] && e[c] >= hot_at ? 255 : 0;
    }
  });
  // Hysteresis: the regions above warm_sigma that hold a pixel above hot_sigma, of min_area_px or more.
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(warm, labels, stats, centroids, 8, CV_32S);
  std::vector<uint8_t> keep(size_t(n), 0);
  for (int r = 0; r < f.rows; ++r) {
    const uint8_t* ph = hot.ptr<uint8_t>(r);
    const int* l = labels.ptr<int>(r);
    for (int c = 0; c < f.cols; ++c)
      if (ph[c]) keep[size_t(l[c])] = 1;
  }
  for (int k = 1; k < n; ++k)
    if (stats.at<int>(k, cv::CC_STAT_AREA) < o.min_area_px) keep[size_t(k)] = 0;
  keep[0] = 0;
  // The weight inside the kept regions, their fringe around them: all of it within the regions'
  // bounding box grown by the fringe's reach (outside it every step gives 0).
  cv::Rect kept;
  for (int k = 1; k < n; ++k)
    if (keep[size_t(k)])
      kept |= cv::Rect(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP), stats.at<int>(k, cv::CC_STAT_WIDTH),
                       stats.at<int>(k, cv::CC_STAT_HEIGHT));
  if (kept.empty()) return weight;
  const double ramp = std::max(o.hot_sigma - o.warm_sigma, 1e-9);
  ForEachRow(kept.height, [&](int i) {
    const int r = kept.y + i;
    const int* l = labels.ptr<int>(r);
    const float* e = excess.ptr<float>(r);
    float* w = weight.ptr<float>(r);
    for (int c = kept.x; c < kept.x + kept.width; ++c)
      if (keep[size_t(l[c])]) w[c] = float(std::clamp((e[c] - o.warm_sigma) / ramp, 0.0, 1.0));
  });
  if (o.blend_px > 0) {  // a soft fringe of 1 + 2 blend_px px outside each region; inside, the ramp stands
    const int k = 2 * int(std::ceil(2 * o.blend_px)) + 1, reach = 1 + k / 2;  // the dilation's and the blur's
    const cv::Rect around = cv::Rect(kept.x - reach, kept.y - reach, kept.width + 2 * reach, kept.height + 2 * reach) &
                            cv::Rect(0, 0, weight.cols, weight.rows);
    // On the whole image's rows and columns: a sub-matrix's filters read their true neighbours.
    cv::Mat grown, fringe;
    cv::dilate(weight(around), grown, cv::Mat());
    cv::GaussianBlur(grown, fringe, cv::Size(k, k), o.blend_px, o.blend_px, cv::BORDER_REPLICATE);
    ForEachRow(around.height, [&](int i) {  // max(weight, fringe), 0 outside the layer
      const int r = around.y + i;
      const uint8_t* ok = valid.ptr<uint8_t>(r) + around.x;
      float* w = weight.ptr<float>(r) + around.x;
      const float* fr = fringe.ptr<float>(i);
      for (int c = 0; c < around.width; ++c) w[c] = ok[c] ? std::max(w[c], fr[c]) : 0.f;
    });
  }
  return weight;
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
  auto colour_mapped = [&] {  // the LWIR layer colour-mapped, black where it sees nothing
    cv::Mat thermal;
    cv::applyColorMap(lwir8, thermal, o.colormap);
    thermal.setTo(cv::Scalar::all(0), lwir_valid == 0);
    return thermal;
  };
  if (mode == FusionMode::kColormap) return colour_mapped();
  const cv::Mat only_lwir = lwir_valid & (has_vis ? vis_cov == 0 : cv::Mat(size, CV_8U, cv::Scalar(255)));
  cv::Mat out = vis8;  // its own image (the stretch's)
  if (mode == FusionMode::kThermalPriority) {
    // The colour map's 256 colours, taken where a hot region is shown.
    cv::Mat ramp(1, 256, CV_8U), colours;
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = uint8_t(i);
    cv::applyColorMap(ramp, colours, o.colormap);
    const cv::Vec3b* colour = colours.ptr<cv::Vec3b>(0);
    const cv::Mat w = HotRegionWeight(lwir, lwir_valid, o);
    ForEachRow(out.rows, [&](int r) {  // grey LWIR where only it sees; else its colours blended over the hot regions
      const float* pw = w.ptr<float>(r);
      const uint8_t *only = only_lwir.ptr<uint8_t>(r), *t = lwir8.ptr<uint8_t>(r);
      cv::Vec3b* px = out.ptr<cv::Vec3b>(r);
      for (int c = 0; c < out.cols; ++c) {
        const float a = pw[c];
        if (only[c]) px[c] = cv::Vec3b(t[c], t[c], t[c]);
        else if (a > 0)
          for (int k = 0; k < 3; ++k) px[c][k] = cv::saturate_cast<uint8_t>((1 - a) * px[c][k] + a * colour[t[c]][k]);
      }
    });
  } else {  // alpha
    const cv::Mat thermal = colour_mapped();
    cv::Mat mixed;
    cv::addWeighted(vis8, o.alpha, thermal, 1 - o.alpha, 0, mixed);
    mixed.copyTo(out, lwir_valid & vis_cov);
    thermal.copyTo(out, only_lwir);
  }
  return out;
}

}  // namespace panoptes::pano
