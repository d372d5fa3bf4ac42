// Rangefinder-to-camera calibration (issue 8): synthetic board planes at 1.5-8 m and tilts up to
// 35 deg, readings with the Disto D2's 0.75 mm sigma and plane offsets with a board pose's
// ~0.5 mm; the beam recovered, the reported std against the Monte Carlo spread (+-25 %), and the
// degenerate layouts refused with the reason.
#include "core/calib/rangefinder_calibration.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {

const Eigen::Vector3d kOrigin(0.045, 0.052, 0.012);
const Eigen::Vector3d kDirection = Eigen::Vector3d(0.006, -0.009, 1).normalized();

// Plane offsets carry noise growing as the square of the range (a board pose's depth error),
// `offset_sigma` at 4 m, and every hit states its sigma.
std::vector<BeamHit> Hits(int n, double range_sigma, double offset_sigma, std::mt19937_64& g, double r0 = 1.5, double r1 = 8,
                          double max_tilt_deg = 35) {
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<BeamHit> out;
  for (int i = 0; i < n; ++i) {
    const double r = r0 + (r1 - r0) * (i + 0.5) / n;
    const Eigen::Vector3d axis = Eigen::Vector3d(U(g), U(g), 0).normalized();
    const Eigen::Vector3d normal = Eigen::AngleAxisd(max_tilt_deg * kDeg * std::abs(U(g)), axis) * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d hit = kOrigin + r * kDirection;
    const double plane_sigma = offset_sigma * (r / 4) * (r / 4);
    const double sigma = std::hypot(plane_sigma, range_sigma * normal.dot(kDirection));
    BeamHit h{"view" + std::to_string(i), normal, normal.dot(hit) + plane_sigma * N(g), r + range_sigma * N(g),
              sigma > 0 ? sigma : 1.0};
    out.push_back(h);
  }
  return out;
}

TEST(RangefinderCalibration, ExactReadingsGiveTheBeam) {
  std::mt19937_64 g(1);
  const auto c = CalibrateRangefinder(Hits(12, 0, 0, g));
  EXPECT_LT((c.origin_cam - kOrigin).norm(), 1e-9);
  EXPECT_LT(std::acos(std::min(1.0, c.direction_cam.dot(kDirection))), 1e-9);
}

TEST(RangefinderCalibration, ReportedStdMatchesTheSpread) {
  constexpr int kTrials = 400;
  Eigen::Vector3d sq_o = Eigen::Vector3d::Zero(), sd_o = Eigen::Vector3d::Zero();
  double sq_d = 0, sd_d = 0;
  for (int t = 0; t < kTrials; ++t) {
    std::mt19937_64 g(100 + t);
    const auto c = CalibrateRangefinder(Hits(12, 0.00075, 0.0005, g));
    ASSERT_TRUE(c.covariance_ok) << c.covariance_message;
    sq_o += (c.origin_cam - kOrigin).cwiseAbs2();
    sd_o += c.origin_std_m;
    sq_d += std::pow(std::acos(std::min(1.0, c.direction_cam.dot(kDirection))) / kDeg, 2);
    sd_d += c.direction_std_deg;
  }
  for (int i = 0; i < 3; ++i) {
    const double ratio = std::sqrt(sq_o[i] / kTrials) / (sd_o[i] / kTrials);
    EXPECT_GT(ratio, 0.75) << "origin " << i;
    EXPECT_LT(ratio, 1.25) << "origin " << i;
  }
  const double ratio = std::sqrt(sq_d / kTrials) / (sd_d / kTrials);
  EXPECT_GT(ratio, 0.75);
  EXPECT_LT(ratio, 1.25);
}

TEST(RangefinderCalibration, DegenerateLayoutsAreRefusedWithTheReason) {
  std::mt19937_64 g(3);
  auto expect_refused = [](const std::vector<BeamHit>& hits, const std::string& reason) {
    try {
      CalibrateRangefinder(hits);
      ADD_FAILURE() << "accepted; expected: " << reason;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  expect_refused(Hits(12, 0.00075, 0.0005, g, 3.0, 3.1), "one range");
  expect_refused(Hits(12, 0.00075, 0.0005, g, 1.5, 8, 1.0), "parallel");
  expect_refused(Hits(4, 0.00075, 0.0005, g), ">= 6");
  auto bad = Hits(12, 0, 0, g);
  bad[3].range_m = std::nan("");
  expect_refused(bad, "view3");
}

}  // namespace
}  // namespace panoptes::calib
