#include "core/pano/bilinear.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace panoptes::pano {
namespace {

// Maps as the ROI makes them over a frame of cols x rows: -1 (seen nowhere) or within
// [0, cols - 1 - 1/32] x [0, rows - 1 - 1/32]. In blocks of 8 columns (the vector loop's): some
// seen nowhere, some with one entry seen nowhere, the rest seen whole; their entries every one of
// the 32 x 32 fractions, the halves between them (rounded to even), the frame's first and last
// interior pixels, or random positions.
void Maps(int cols, int rows, int width, int height, cv::Mat* mu, cv::Mat* mv) {
  std::mt19937 g(7);
  std::uniform_real_distribution<float> U(0, float(cols) - 1 - 1.f / 32), V(0, float(rows) - 1 - 1.f / 32);
  std::uniform_int_distribution<int> X(0, cols - 2), Y(0, rows - 2), F(0, 62);
  mu->create(height, width, CV_32F), mv->create(height, width, CV_32F);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      float& a = mu->at<float>(v, u);
      float& b = mv->at<float>(v, u);
      const int block = (u / 8 + 3 * v) % 5, kind = (u + v) % 4;
      if (block == 0 || (block == 1 && u % 8 == v % 8)) a = b = -1;
      else if (kind == 0) a = float(X(g)) + float(u % 32) / 32, b = float(Y(g)) + float(v % 32) / 32;  // every fraction
      else if (kind == 1) a = float(X(g)) + float(F(g)) / 64, b = float(Y(g)) + float(F(g)) / 64;      // halves: ties
      else if (kind == 2) a = u % 3 ? 0.f : float(cols) - 1 - 1.f / 32, b = v % 2 ? 0.f : float(rows) - 1 - 1.f / 32;
      else a = U(g), b = V(g);
    }
}

// Frames of large contrasts (every value from 0 to the type's maximum, and neighbours differing
// by more than half of it: OpenCV's weights at a whole pixel leave 1 of 2^15 to the lower right).
cv::Mat Frame(int cols, int rows, int type) {
  cv::Mat f(rows, cols, type);
  cv::randu(f, 0, CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256);
  for (int v = 0; v < rows; v += 3) f.row(v).setTo(cv::Scalar::all(0));
  return f;
}

// Both paths, both ways of treating what the map does not see: kKeep is cv::remap's transparent
// border into the destination as it was, kZero the same into a zeroed destination.
TEST(Bilinear, IsOpenCVsRemapToTheBit) {
  for (int type : {CV_8UC1, CV_8UC3, CV_16UC1})
    for (const cv::Size size : {cv::Size(640, 512), cv::Size(37, 5), cv::Size(2, 2)})
      for (const Unseen unseen : {Unseen::kKeep, Unseen::kZero}) {
        const cv::Mat src = Frame(size.width, size.height, type);
        cv::Mat mu, mv;
        Maps(size.width, size.height, 205, 61, &mu, &mv);  // rows not a multiple of the 8 lanes
        const int before = 77, after = unseen == Unseen::kKeep ? before : 0;
        cv::Mat expected(mu.size(), type, cv::Scalar::all(after)), got(mu.size(), type, cv::Scalar::all(before)), portable = got.clone();
        cv::remap(src, expected, mu, mv, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
        RemapBilinear(src, mu, mv, &got, unseen);
        RemapBilinear(src, mu, mv, &portable, unseen, false);  // what a processor without AVX2 runs
        const std::string what = cv::typeToString(type) + " " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                                 (unseen == Unseen::kKeep ? " keep" : " zero");
        EXPECT_EQ(cv::norm(got, expected, cv::NORM_INF), 0) << what;
        EXPECT_EQ(cv::norm(portable, expected, cv::NORM_INF), 0) << what;
        // Where the map sees nothing the destination keeps its value, or is 0.
        size_t unseen_entries = 0;
        for (int v = 0; v < mu.rows; ++v)
          for (int u = 0; u < mu.cols; ++u)
            if (mu.at<float>(v, u) < 0) {
              ASSERT_EQ(got.at<uint8_t>(v, u * int(got.elemSize())), after) << what;
              ++unseen_entries;
            }
        EXPECT_GT(unseen_entries, mu.total() / 6);
      }
}

TEST(Bilinear, AFrameWithinALargerImageIsSampledAsItsOwn) {
  const cv::Mat whole = Frame(300, 200, CV_8UC3), part = whole(cv::Rect(13, 7, 250, 150));
  cv::Mat mu, mv;
  Maps(part.cols, part.rows, 64, 16, &mu, &mv);
  cv::Mat expected(mu.size(), CV_8UC3, cv::Scalar::all(0)), got = expected.clone();
  cv::remap(part.clone(), expected, mu, mv, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  RemapBilinear(part, mu, mv, &got);
  EXPECT_EQ(cv::norm(got, expected, cv::NORM_INF), 0);
}

TEST(BilinearDeathTest, AnEntryOutsideTheFramesInteriorIsRefused) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const cv::Mat src = Frame(64, 48, CV_16UC1);
  for (const auto [u, v] : {std::pair{63.f, 0.f}, std::pair{0.f, 47.f}, std::pair{3e9f, 0.f}}) {
    cv::Mat mu(1, 13, CV_32F, cv::Scalar(1.f)), mv(1, 13, CV_32F, cv::Scalar(1.f)), dst;
    for (int k : {2, 11}) {  // in the vector loop and in its tail
      mu.at<float>(0, k) = u, mv.at<float>(0, k) = v;
      EXPECT_DEATH(RemapBilinear(src, mu, mv, &dst), "outside the 64x48 frame's interior");
      mu.at<float>(0, k) = mv.at<float>(0, k) = 1;
    }
  }
}

}  // namespace
}  // namespace panoptes::pano
