// The calibration monitor's rule on estimate series whose truth is set: a consistent shift
// beyond the bound with its std well below it warns after `frames` consecutive estimates, once
// per episode, naming the pair and the direction; a shift within the bound, a std too large
// to tell, too few tiles, or shifts beyond the bound that do not agree never warn. (tests/e2e/cli_pano_test.sh: a rig file with a camera
// turned by 5 arcmin on a simulated flight.)
#include "core/pano/registration_monitor.h"

#include "core/common/error.h"

#include <gtest/gtest.h>

namespace panoptes::pano {
namespace {

PairRegistration Estimate(double right_px, double down_px, double std_px, int tiles = 8) {
  PairRegistration r;
  r.a = "cam0_vis", r.b = "cam1_swir";
  r.tiles.resize(size_t(tiles));
  r.consistent_shift_px = cv::Point2d(right_px, down_px);
  r.consistent_shift_std_px = cv::Point2d(std_px, std_px);
  return r;
}

TEST(RegistrationMonitor, WarnsOnceAfterConsecutiveEstimatesBeyondTheBound) {
  RegistrationMonitor m;  // 3 arcmin, std <= 1 arcmin, 3 frames, 5 tiles
  const double arcmin_per_px = 2;
  EXPECT_FALSE(m.Add(1, Estimate(2.5, 0, 0.2), arcmin_per_px));  // 5 arcmin right
  EXPECT_FALSE(m.Add(2, Estimate(2.5, 0.5, 0.2), arcmin_per_px));
  const auto w = m.Add(3, Estimate(2.5, -1.5, 0.2), arcmin_per_px);  // 5 right, 3 up
  ASSERT_TRUE(w);
  EXPECT_EQ(w->a, "cam0_vis");
  EXPECT_EQ(w->b, "cam1_swir");
  EXPECT_EQ(w->t_ns, 3);
  EXPECT_NEAR(w->right_arcmin, 5, 1e-12);
  EXPECT_NEAR(w->down_arcmin, (0 + 1 - 3) / 3.0, 1e-12);
  EXPECT_NE(w->message.find("cam0_vis-cam1_swir"), std::string::npos) << w->message;
  EXPECT_NE(w->message.find(" right, "), std::string::npos) << w->message;
  EXPECT_NE(w->message.find(" up)"), std::string::npos) << w->message;
  EXPECT_FALSE(m.Add(4, Estimate(2.5, 0, 0.2), arcmin_per_px));  // the same episode
  EXPECT_FALSE(m.Add(5, Estimate(0.5, 0, 0.2), arcmin_per_px));  // 1 arcmin: over
  for (int k = 0; k < 2; ++k) EXPECT_FALSE(m.Add(6 + k, Estimate(-2.5, 0, 0.2), arcmin_per_px));
  EXPECT_TRUE(m.Add(8, Estimate(-2.5, 0, 0.2), arcmin_per_px));  // a new episode, to the left
  EXPECT_EQ(m.warnings().size(), 2u);
  EXPECT_NE(m.warnings()[1].message.find(" left, "), std::string::npos) << m.warnings()[1].message;
  const auto j = m.ToJson();
  EXPECT_EQ(j["pairs"][0]["series"].size(), 8u);
  EXPECT_EQ(j["warnings"].size(), 2u);
}

TEST(RegistrationMonitor, NeverWarnsWithinTheBoundOrWithoutTheEvidence) {
  RegistrationMonitor m;
  for (int k = 0; k < 20; ++k) {
    EXPECT_FALSE(m.Add(k, Estimate(1.4, 0.3, 0.1), 2)) << "within 3 arcmin";
    EXPECT_FALSE(m.Add(k, Estimate(5, 0, 0.6), 2)) << "std 1.2 arcmin: not a third of the bound";
    EXPECT_FALSE(m.Add(k, Estimate(5, 0, 0.1, 4), 2)) << "4 tiles";
    PairRegistration none = Estimate(0, 0, 0);
    none.consistent_shift_px.reset(), none.consistent_shift_std_px.reset();
    EXPECT_FALSE(m.Add(k, none, 2));
  }
  EXPECT_TRUE(m.warnings().empty());
  // Beyond the bound each time but not one shift: right, then left, then right.
  RegistrationMonitor flip;
  for (int k = 0; k < 6; ++k) EXPECT_FALSE(flip.Add(k, Estimate(k % 2 ? -2.5 : 2.5, 0, 0.1), 2)) << k;
  RegistrationMonitorOptions bad;
  bad.frames = 0;
  EXPECT_THROW(RegistrationMonitor{bad}, InputError);
}

}  // namespace
}  // namespace panoptes::pano
