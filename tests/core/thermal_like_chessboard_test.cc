// Chessboard detection on images that look like real thermal photographs (tests/common/
// board_images.h), each kind named for what it stands for; and corner-level outlier handling:
// a corner off the board model is dropped and named, the view kept; a corner off in many views
// is reported once as a property of the board; a view whose grid is inconsistent as a whole is
// refused.
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/calib/chessboard.h"
#include "core/calib/intrinsics.h"
#include "tests/common/board_images.h"

namespace panoptes::calib {
namespace {

using testing::Background;
using testing::MakeThermalLikeBoardInFrame;
using testing::ThermalLikeOptions;

struct Kind {
  const char* name;  // what real image it stands for
  ThermalLikeOptions o;
  bool inverted_band;  // the camera's band inverts (LWIR): the pattern is negative
};

std::vector<Kind> Kinds() {
  std::vector<Kind> k;
  ThermalLikeOptions o;
  // A 640x512 microbolometer, heated plate warmer than the squares, soft focus.
  o.width = 640, o.height = 512, o.blur_sigma_px = 2.5;
  k.push_back({"640x512 LWIR, 2.5 px blur, heated plate", o, true});
  // The same board colder than its surroundings (sun-heated squares at dusk): polarity flipped.
  o.plate = 0.35, o.squares = 0.55;
  k.push_back({"640x512 LWIR, reversed polarity", o, true});
  // Low contrast (a 3 K plate-to-square difference in 8 bits) with non-uniform heating
  // (the plate 10 % of full scale warmer on one side) over a cold sky.
  o = {};
  o.width = 640, o.height = 480, o.blur_sigma_px = 3.0, o.plate = 0.42, o.squares = 0.36, o.heating_gradient = 0.10;
  o.background = Background::kSky, o.background_level = 0.15, o.noise_sigma = 0.006;
  k.push_back({"640x480 LWIR, low contrast, non-uniform heating, sky", o, true});
  // Strong blur (4 px) over warm grass.
  o = {};
  o.width = 640, o.height = 480, o.blur_sigma_px = 4.0, o.background = Background::kGrass, o.background_level = 0.45;
  k.push_back({"640x480 LWIR, 4 px blur, grass", o, true});
  // A 16-bit raw core: counts around 20000 with a 0.2 of full scale pattern (no 8-bit stretch).
  o = {};
  o.width = 640, o.height = 512, o.blur_sigma_px = 2.0, o.sixteen_bit = true;
  k.push_back({"640x512 LWIR, 16-bit raw counts with an offset", o, true});
  // A 320x240 core saved as a false-colour (inferno) PNG.
  o = {};
  o.width = 320, o.height = 240, o.blur_sigma_px = 2.0, o.false_colour = true, o.board_fraction = 0.7;
  k.push_back({"320x240 LWIR, false-colour palette", o, true});
  // A 160x120 core (Lepton class), false colour, the board filling most of the frame.
  o = {};
  o.width = 160, o.height = 120, o.blur_sigma_px = 1.0, o.false_colour = true, o.board_fraction = 0.8, o.tilt_deg = 15,
  o.cols = 7, o.rows = 5;
  k.push_back({"160x120 LWIR core, false colour, 7x5 board", o, true});
  // SWIR / VIS of the same target: not inverted, board dark on light.
  o = {};
  o.plate = 0.75, o.squares = 0.15, o.blur_sigma_px = 1.0, o.background_level = 0.5;
  k.push_back({"640x480 VIS, printed-like board", o, false});
  return k;
}

// RMS of detected minus true corners (the detection numbers from either end of the board).
double CornerRms(const std::vector<Eigen::Vector2d>& det, const std::vector<Eigen::Vector2d>& truth) {
  double fwd = 0, rev = 0;
  const size_t n = truth.size();
  for (size_t i = 0; i < n; ++i) fwd += (det[i] - truth[i]).squaredNorm(), rev += (det[n - 1 - i] - truth[i]).squaredNorm();
  return std::sqrt(std::min(fwd, rev) / double(n));
}

TEST(ThermalLikeChessboard, EveryKindIsFoundAndItsCornersAreAccurate) {
  std::mt19937_64 rng(11);
  for (const auto& kind : Kinds()) {
    ChessboardOptions co;
    co.cols = kind.o.cols, co.rows = kind.o.rows, co.invert = kind.inverted_band;
    int found = 0, ref_found = 0;
    double worst_rms = 0, worst_ref = 0, sq_here = 0, sq_ref = 0;  // over the views both detectors found
    for (int view = 0; view < 4; ++view) {
      const auto img = MakeThermalLikeBoardInFrame(kind.o, &rng);
      ASSERT_TRUE(img.in_frame) << kind.name;
      const auto det = DetectChessboard(img.image, co);
      EXPECT_TRUE(det.found) << kind.name << " view " << view << ": " << det.message;
      if (!det.found) continue;
      ++found;
      EXPECT_TRUE(det.dropped.empty()) << kind.name << " view " << view << ": " << det.dropped.size() << " corners dropped";
      EXPECT_EQ(det.warnings.empty(), !kind.o.false_colour) << kind.name;
      const double rms = CornerRms(det.corners, img.corners);
      worst_rms = std::max(worst_rms, rms);
      // The reference: OpenCV's best detector (sector-based, EXHAUSTIVE | ACCURACY) on the same
      // image, either polarity.
      const cv::Mat gray = ToGray8(img.image, false);
      std::vector<cv::Point2f> cv_pts;
      const int flags = cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY;
      const cv::Size pattern(co.cols, co.rows);
      if (cv::findChessboardCornersSB(gray, pattern, cv_pts, flags) || cv::findChessboardCornersSB(255 - gray, pattern, cv_pts, flags)) {
        std::vector<Eigen::Vector2d> p;
        for (const auto& q : cv_pts) p.emplace_back(q.x, q.y);
        const double ref = CornerRms(p, img.corners);
        worst_ref = std::max(worst_ref, ref);
        ++ref_found;
        sq_here += rms * rms, sq_ref += ref * ref;
      }
    }
    std::printf("  %-58s found %d/4 (OpenCV %d/4), worst corner RMS %.3f px (OpenCV %.3f px), RMS ratio %.2f\n", kind.name, found,
                ref_found, worst_rms, worst_ref, sq_ref > 0 ? std::sqrt(sq_here / sq_ref) : 0.0);
    // As accurate as OpenCV's own corners on the same images (its sub-pixel search is the
    // published baseline), RMS over the views, within 25 % (measured: 0.95-1.17).
    if (ref_found > 0) EXPECT_LE(std::sqrt(sq_here), 1.25 * std::sqrt(sq_ref)) << kind.name;
    // Where OpenCV finds nothing (low contrast under non-uniform heating), against the truth:
    // a tenth of the 3 px blur, well inside the 1 px the board-model check tolerates.
    if (ref_found == 0) EXPECT_LT(worst_rms, 0.3) << kind.name;
  }
}

// A misprinted corner (the printed pattern moved by 3 px at one inner corner) in every view is a
// property of the board: reported once, left out of every view, every view kept.
TEST(ThermalLikeChessboard, ACornerOffInEveryViewIsABoardDefect) {
  std::mt19937_64 rng(5);
  ThermalLikeOptions o;
  o.misprint = {{20, Eigen::Vector2d(3, -1.5)}};
  ChessboardOptions co;
  co.invert = true;
  std::vector<NamedImage> images;
  for (int v = 0; v < 6; ++v) images.push_back({"view" + std::to_string(v), MakeThermalLikeBoardInFrame(o, &rng).image});
  const auto det = DetectBoardViews(images, co, 0.1);
  ASSERT_EQ(det.views.size(), 6u);
  ASSERT_EQ(det.board_defects.size(), 1u);
  // Numbered from either end of the board: 20 or its 180-degree twin 53 - 20.
  const int idx = det.board_defects[0].index;
  EXPECT_TRUE(idx == 20 || idx == 53 - 20) << idx;
  EXPECT_EQ(det.board_defects[0].views_flagged, 6);
  EXPECT_GT(det.board_defects[0].median_residual_px, 1.0);
  EXPECT_TRUE(det.dropped_corners.empty());
  for (const auto& v : det.views) EXPECT_EQ(v.image_points.size(), 53u);
}

// A corner off in one view only is dropped from that view (named, with its residual), and the
// view kept; a view with a fifth of its corners off is inconsistent as a whole and refused.
TEST(ThermalLikeChessboard, CornerOutliersAreDroppedAndInconsistentGridsRefused) {
  std::mt19937_64 rng(9);
  ThermalLikeOptions o;
  ChessboardOptions co;
  co.invert = true;
  std::vector<NamedImage> images;
  for (int v = 0; v < 5; ++v) images.push_back({"clean" + std::to_string(v), MakeThermalLikeBoardInFrame(o, &rng).image});
  o.misprint = {{30, Eigen::Vector2d(-2.5, 2.0)}};
  images.push_back({"one_off", MakeThermalLikeBoardInFrame(o, &rng).image});
  o.misprint.clear();
  for (int i = 0; i < 14; ++i) o.misprint.push_back({(i * 7) % 54, Eigen::Vector2d(i % 2 ? 3.0 : -3.0, i % 3 ? 2.5 : -2.5)});
  images.push_back({"many_off", MakeThermalLikeBoardInFrame(o, &rng).image});
  const auto det = DetectBoardViews(images, co, 0.1);
  EXPECT_EQ(det.views.size(), 6u);
  ASSERT_EQ(det.dropped_corners.size(), 1u);
  EXPECT_EQ(det.dropped_corners[0].view, "one_off");
  EXPECT_TRUE(det.dropped_corners[0].corner.index == 30 || det.dropped_corners[0].corner.index == 53 - 30);
  EXPECT_GT(det.dropped_corners[0].corner.residual_px, 1.0);
  EXPECT_TRUE(det.board_defects.empty());
  ASSERT_EQ(det.failures.size(), 1u);
  EXPECT_NE(det.failures[0].find("many_off"), std::string::npos) << det.failures[0];
  EXPECT_NE(det.failures[0].find("inconsistent"), std::string::npos) << det.failures[0];
}

// A frame without contrast (a capped lens, an emulated camera before its sequence) has no board:
// refused at once by name, 8- and 16-bit, without the detector's searches.
TEST(ThermalLikeChessboard, AUniformFrameIsNoBoardAtOnce) {
  ChessboardOptions co;
  for (const cv::Mat& img : {cv::Mat(1024, 1280, CV_8UC1, cv::Scalar(0)), cv::Mat(512, 640, CV_16UC1, cv::Scalar(31000))}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto det = DetectChessboard(img, co);
    EXPECT_FALSE(det.found);
    EXPECT_NE(det.message.find("uniform"), std::string::npos) << det.message;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(50));
  }
}

}  // namespace
}  // namespace panoptes::calib
