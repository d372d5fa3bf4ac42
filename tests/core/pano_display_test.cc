// Fusion of the ROI's layers (issue 9's modes) and the image-based registration estimate
// (phase correlation per tile) against known shifts.
#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "core/pano/fusion.h"
#include "core/pano/registration.h"

namespace panoptes::pano {
namespace {

constexpr double kArcmin = M_PI / 180 / 60;

// A scene-like texture: blobs and edges at several scales, smooth enough to resample.
cv::Mat Texture(int w, int h, uint32_t seed) {
  cv::Mat img(h, w, CV_32F, cv::Scalar(100));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  for (int i = 0; i < 400; ++i) {
    const cv::Point c(int(U(rng) * w), int(U(rng) * h));
    const cv::Size s(int(4 + 30 * U(rng)), int(4 + 30 * U(rng)));
    cv::rectangle(img, cv::Rect(c, s), cv::Scalar(40 + 180 * U(rng)), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.2);
  return img;
}

RoiLayer Layer(const std::string& name, const cv::Mat& image) {
  RoiLayer L;
  L.name = name;
  L.image = image;
  L.valid = cv::Mat(image.size(), CV_8U, cv::Scalar(255));
  return L;
}

cv::Mat Shifted(const cv::Mat& image, double dx, double dy) {
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::Mat out;
  cv::warpAffine(image, out, M, image.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return out;
}

TEST(ImageRegistration, RecoversAKnownShiftPerTile) {
  RoiSpec roi;
  roi.width = 512, roi.height = 384;
  const cv::Mat a = Texture(roi.width, roi.height, 3);
  for (const auto& [dx, dy] : std::vector<std::pair<double, double>>{{0.0, 0.0}, {0.4, -0.25}, {1.7, 0.9}, {-3.2, 2.1}}) {
    const auto reg = EstimatePairRegistration(roi, Layer("a", a), Layer("b", Shifted(a, dx, dy)));
    ASSERT_GT(reg.tiles.size(), 20u);
    // A tile whose structure is mostly one straight edge cannot fix the shift along it (the
    // aperture problem); ECC resamples bilinearly, which leaves ~0.05 px: nine tiles in ten
    // within 0.15 px, the median within 0.08 px (the header's "about 0.1 px").
    std::vector<double> err;
    for (const auto& t : reg.tiles) err.push_back(std::hypot(t.shift_px.x - dx, t.shift_px.y - dy));
    std::sort(err.begin(), err.end());
    EXPECT_LT(err[err.size() / 2], 0.08) << dx << "," << dy;
    EXPECT_LT(err[err.size() * 9 / 10], 0.15) << dx << "," << dy;
    // The angle: the shift over the ROI's focal length (near the centre).
    ASSERT_TRUE(reg.tile_arcmin_median && reg.consistent_shift_px && reg.consistent_arcmin);
    EXPECT_NEAR(reg.consistent_shift_px->x, dx, 0.05);
    EXPECT_NEAR(reg.consistent_shift_px->y, dy, 0.05);
    EXPECT_NEAR(*reg.consistent_arcmin, std::hypot(dx, dy) / roi.fx() / kArcmin, 0.05 / roi.fx() / kArcmin + 0.02 * std::hypot(dx, dy) / roi.fx() / kArcmin);
    EXPECT_NEAR(*reg.tile_arcmin_median, std::hypot(dx, dy) / roi.fx() / kArcmin, 0.1 / roi.fx() / kArcmin + 0.02 * std::hypot(dx, dy) / roi.fx() / kArcmin);
  }
}

// Another band: the same edges with other brightness (inverted, a gamma): the gradients agree.
TEST(ImageRegistration, WorksAcrossBands) {
  RoiSpec roi;
  roi.width = 512, roi.height = 384;
  const cv::Mat a = Texture(roi.width, roi.height, 5);
  cv::Mat other;
  cv::pow(255.0 - a, 1.6, other);
  const auto reg = EstimatePairRegistration(roi, Layer("vis", a), Layer("lwir", Shifted(other, 1.3, -0.6)));
  ASSERT_GT(reg.tiles.size(), 15u);
  std::vector<double> ex, ey;
  for (const auto& t : reg.tiles) ex.push_back(t.shift_px.x), ey.push_back(t.shift_px.y);
  std::nth_element(ex.begin(), ex.begin() + ex.size() / 2, ex.end());
  std::nth_element(ey.begin(), ey.begin() + ey.size() / 2, ey.end());
  EXPECT_NEAR(ex[ex.size() / 2], 1.3, 0.1);
  EXPECT_NEAR(ey[ey.size() / 2], -0.6, 0.1);
}

TEST(ImageRegistration, FlatOverlapIsNullWithAReason) {
  RoiSpec roi;
  roi.width = 256, roi.height = 192;
  const cv::Mat flat(roi.height, roi.width, CV_32F, cv::Scalar(80));
  cv::Mat noise(flat.size(), CV_32F);
  cv::randn(noise, 0, 0.5);
  const auto reg = EstimatePairRegistration(roi, Layer("a", flat + noise), Layer("b", flat));
  EXPECT_FALSE(reg.tile_arcmin_median || reg.consistent_shift_px);
  EXPECT_NE(reg.why_null.find("correlates"), std::string::npos);
  RoiLayer half = Layer("c", flat);
  half.valid(cv::Rect(0, 0, roi.width, roi.height / 2)).setTo(0);
  half.valid(cv::Rect(0, roi.height / 2, roi.width / 2, roi.height / 2)).setTo(0);
  RoiLayer other = Layer("d", flat);
  other.valid(cv::Rect(roi.width / 2, 0, roi.width / 2, roi.height)).setTo(0);
  const auto none = EstimatePairRegistration(roi, half, other);
  EXPECT_EQ(none.tiles_in_overlap, 0);
  EXPECT_NE(none.why_null.find("share no"), std::string::npos);
}

TEST(Fusion, ModesByName) {
  for (const char* name : {"vis", "thermal-priority", "alpha", "colormap"}) {
    FusionMode m;
    ASSERT_TRUE(ParseFusionMode(name, &m)) << name;
    EXPECT_STREQ(FusionModeName(m), name);
  }
  FusionMode m;
  EXPECT_FALSE(ParseFusionMode("thermal", &m));
}

// How far a hot region's weight reaches beyond the object: the denoising's 3 sigma (a strong
// edge blurred above warm_sigma), then the fringe (1 + 2 blend_px).
int Reach(const FusionOptions& o) { return int(std::ceil(3 * o.denoise_px)) + 1 + int(std::ceil(2 * o.blend_px)); }

// A visible gradient and an LWIR image with a hot square: thermal priority shows the colour-
// mapped LWIR over the whole square, the visible beyond its reach; alpha mixes where both
// exist; where only one band sees, that band.
TEST(Fusion, ThermalPriorityOverlaysHotRegions) {
  const cv::Size size(200, 100);
  cv::Mat vis(size, CV_32F), lwir(size, CV_32F, cv::Scalar(1000));
  for (int r = 0; r < size.height; ++r)
    for (int c = 0; c < size.width; ++c) vis.at<float>(r, c) = float(c);
  const cv::Rect hot(20, 20, 30, 30);
  lwir(hot).setTo(5000);
  cv::Mat noise(size, CV_32F);
  cv::randn(noise, 0, 5);
  lwir += noise;
  cv::Mat vis_cov(size, CV_8U, cv::Scalar(255)), lwir_valid(size, CV_8U, cv::Scalar(255));
  vis_cov(cv::Rect(150, 0, 50, 100)).setTo(0);  // only LWIR sees the right edge
  FusionOptions o;
  o.clip = 0;
  const cv::Mat visible = Fuse(vis, vis_cov, lwir, lwir_valid, FusionMode::kVisible, o);
  const cv::Mat fused = Fuse(vis, vis_cov, lwir, lwir_valid, FusionMode::kThermalPriority, o);
  const cv::Mat thermal = Fuse(vis, vis_cov, lwir, lwir_valid, FusionMode::kColormap, o);
  ASSERT_EQ(fused.type(), CV_8UC3);
  const int d = Reach(o);
  const cv::Rect fringe(hot.x - d, hot.y - d, hot.width + 2 * d, hot.height + 2 * d);
  for (int r = 0; r < size.height; ++r)
    for (int c = 0; c < 150; ++c) {
      if (hot.contains({c, r})) EXPECT_EQ(fused.at<cv::Vec3b>(r, c), thermal.at<cv::Vec3b>(r, c)) << r << "," << c;
      else if (!fringe.contains({c, r})) EXPECT_EQ(fused.at<cv::Vec3b>(r, c), visible.at<cv::Vec3b>(r, c)) << r << "," << c;
    }
  EXPECT_EQ(visible.at<cv::Vec3b>(70, 100)[0], visible.at<cv::Vec3b>(70, 100)[2]);  // grey
  EXPECT_EQ(visible.at<cv::Vec3b>(70, 175), cv::Vec3b(0, 0, 0));  // no visible there
  EXPECT_NE(fused.at<cv::Vec3b>(70, 175), cv::Vec3b(0, 0, 0));     // the LWIR instead
  o.alpha = 0.25;
  const cv::Mat alpha = Fuse(vis, vis_cov, lwir, lwir_valid, FusionMode::kAlpha, o);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(alpha.at<cv::Vec3b>(70, 100)[k], 0.25 * visible.at<cv::Vec3b>(70, 100)[k] + 0.75 * thermal.at<cv::Vec3b>(70, 100)[k], 1);
  EXPECT_THROW(Fuse(vis, vis_cov, cv::Mat(), cv::Mat(), FusionMode::kAlpha, o), InputError);
}

// An LWIR core in counts: 40 counts per kelvin, NETD 50 mK (2 counts of noise), its optics a
// Gaussian blur of 0.7 px; a 16-bit layer at a large offset, as a raw thermal core gives it.
constexpr double kCountsPerK = 40, kNetdK = 0.05;
cv::Mat ThermalCore(const cv::Mat& kelvin, uint64_t seed) {
  cv::Mat blurred, noise(kelvin.size(), CV_32F), counts;
  cv::GaussianBlur(kelvin, blurred, cv::Size(), 0.7);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, kNetdK);
  cv::Mat(blurred + noise).convertTo(counts, CV_16U, kCountsPerK, 8000 - 290 * kCountsPerK);
  return counts;
}

// The speckle the issue names: a uniformly warm road (and one warming by 5 K across the frame)
// with the camera's NETD noise gives no hot region at all (the hottest-pixels rule it replaced
// lit 5 % of them, pixel by pixel).
TEST(Fusion, AUniformWarmSurfaceGivesNoSpeckle) {
  const cv::Size size(320, 240);
  cv::Mat flat(size, CV_32F, cv::Scalar(305)), ramp(size, CV_32F);
  for (int r = 0; r < size.height; ++r)
    for (int c = 0; c < size.width; ++c) ramp.at<float>(r, c) = float(303 + 5.0 * c / size.width);
  const cv::Mat valid(size, CV_8U, cv::Scalar(255));
  for (const auto& [name, kelvin] : {std::pair<const char*, cv::Mat>{"flat", flat}, {"ramp", ramp}})
    for (uint64_t seed = 1; seed <= 5; ++seed)
      EXPECT_EQ(cv::countNonZero(HotRegionWeight(ThermalCore(kelvin, seed), valid) > 0), 0) << name << " seed " << seed;
}

// A small hot object (5 x 5 px, 10 K above its background) on the same surface is shown whole:
// every pixel of it at the LWIR's full weight, nothing beyond its reach, and no region below
// the minimum area.
TEST(Fusion, ASmallHotObjectIsShownWhole) {
  const cv::Size size(320, 240);
  const cv::Mat valid(size, CV_8U, cv::Scalar(255));
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    cv::Mat kelvin(size, CV_32F, cv::Scalar(305));
    const cv::Rect object(100 + 20 * int(seed), 80 + 10 * int(seed), 5, 5);
    kelvin(object).setTo(315);
    const cv::Mat w = HotRegionWeight(ThermalCore(kelvin, seed), valid);
    const int d = Reach(FusionOptions{});
    const cv::Rect fringe(object.x - d, object.y - d, object.width + 2 * d, object.height + 2 * d);
    for (int r = 0; r < size.height; ++r)
      for (int c = 0; c < size.width; ++c) {
        if (object.contains({c, r})) EXPECT_EQ(w.at<float>(r, c), 1.0f) << "seed " << seed << " at " << r << "," << c;
        else if (!fringe.contains({c, r})) EXPECT_EQ(w.at<float>(r, c), 0.0f) << "seed " << seed << " at " << r << "," << c;
      }
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(w > 0, labels, stats, centroids, 8);
    for (int k = 1; k < n; ++k) EXPECT_GE(stats.at<int>(k, cv::CC_STAT_AREA), FusionOptions{}.min_area_px) << "seed " << seed;
  }
}

// The fringe is computed within the kept regions' bounding box grown by its reach: the same
// weight, to the bit, as the whole image's dilation, blur and maximum of the regions' weight
// (blend_px 0), 0 where the layer sees nothing. Hot objects at the image's corners, one far
// from them (the box spans the frame) and the layer's left stripe invalid.
TEST(Fusion, TheFringeWithinTheRegionsBoxIsTheWholeImagesFringe) {
  const cv::Size size(320, 240);
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    cv::Mat kelvin(size, CV_32F, cv::Scalar(305));
    kelvin(cv::Rect(0, 0, 7, 6)).setTo(315);
    kelvin(cv::Rect(size.width - 8, size.height - 7, 8, 7)).setTo(316);
    if (seed > 1) kelvin(cv::Rect(150 + 10 * int(seed), 100, 6, 6)).setTo(314);
    cv::Mat valid(size, CV_8U, cv::Scalar(255));
    valid(cv::Rect(0, 40, 12, 60)).setTo(0);
    const cv::Mat lwir = ThermalCore(kelvin, seed);
    FusionOptions bare;
    bare.blend_px = 0;
    const cv::Mat regions = HotRegionWeight(lwir, valid, bare), w = HotRegionWeight(lwir, valid);
    ASSERT_GT(cv::countNonZero(regions), 60) << "seed " << seed;
    const FusionOptions o;
    const int k = 2 * int(std::ceil(2 * o.blend_px)) + 1;
    cv::Mat grown, fringe, expected;
    cv::dilate(regions, grown, cv::Mat());
    cv::GaussianBlur(grown, fringe, cv::Size(k, k), o.blend_px, o.blend_px, cv::BORDER_REPLICATE);
    expected = cv::max(regions, fringe);
    expected.setTo(0, valid == 0);
    EXPECT_EQ(cv::norm(w, expected, cv::NORM_INF), 0) << "seed " << seed;
  }
}

TEST(Fusion, StretchIgnoresWhatTheMaskLeavesOut) {
  cv::Mat img(10, 10, CV_32F, cv::Scalar(50));
  img(cv::Rect(0, 0, 5, 10)).setTo(60);
  img.at<float>(9, 9) = 1e6;  // outside the mask: must not set the scale
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(255));
  mask.at<uint8_t>(9, 9) = 0;
  const cv::Mat s = StretchTo8Bit(img, mask, 0);
  EXPECT_EQ(s.at<uint8_t>(0, 0), 255);
  EXPECT_EQ(s.at<uint8_t>(0, 8), 0);
  EXPECT_EQ(s.at<uint8_t>(9, 9), 0);
}

}  // namespace
}  // namespace panoptes::pano
