// What the pano stage's experiments must show with any calibration the rig stage gives
// (tests/e2e/pano_stage_test.cc with the truth, rig_acceptance_test.cc with the estimate).
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace panoptes::validation {

inline void ExpectPanoExperiments(const nlohmann::json& m) {
  // The viewer offset (docs/method.md 8: t_head = [0, 2, 2] m at 60 x 45 deg). With eq. 12 the near
  // zone registers from the eye within the 1 arcmin median (beyond the lidar's 100 m
  // the depth is the 10 km fallback, and the offset's parallax there is not corrected: the
  // whole ROI's figures are reported, not bounded); with the eye ignored (eq. 11)
  // the near zone shows the offset's parallax: its 2 m across the line of sight at the near
  // zone's 100 m is 69 arcmin, so more than half of that.
  const auto& off = m["viewer_offset"];
  const auto& ign = m["viewer_offset_ignored"];
  ASSERT_FALSE(off["near_err_arcmin_median"].is_null()) << off.dump();
  EXPECT_LE(off["near_err_arcmin_median"].get<double>(), 1.0) << off.dump();
  EXPECT_GT(ign["near_err_arcmin_median"].get<double>(), 0.5 * 2.0 / 100 * 180 / M_PI * 60) << ign.dump();
  // The paper's method with rangefinder readings: the issue's "near zone at least 5 times
  // better than without range" with the stage's 80 readings (at 40 it is about 4 times; the
  // README gives the sweep), against the still view's own no-range variant.
  const auto& lrf = m["lrf"];
  ASSERT_EQ(lrf["range_points"].get<int>(), 80) << lrf.dump();
  ASSERT_FALSE(lrf["near_err_arcmin_median"].is_null()) << lrf.dump();
  const auto& none = m[m.contains("still_no_range") ? "still_no_range" : "no_range"];
  EXPECT_GE(none["near_err_arcmin_median"].get<double>(), 5 * lrf["near_err_arcmin_median"].get<double>())
      << lrf.dump() << none.dump();
  // The image-based registration estimate against the truth: for every pair of layers with
  // at least 5 tiles, its consistent shift within 3 of its own reported std of the true shift
  // of the tiles' structure. At least one pair must qualify, with and without range.
  for (const char* key : {"with_range", "no_range"}) {
    int judged = 0;
    for (const auto& p : m["image_registration"][key]) {
      if (p["tiles"].get<int>() < 5 || p["consistent_err_sigma"].is_null()) continue;
      ++judged;
      EXPECT_LT(p["consistent_err_sigma"].get<double>(), 3.0) << key << " " << p.dump();
    }
    EXPECT_GE(judged, 1) << key << " " << m["image_registration"][key].dump();
  }
}

}  // namespace panoptes::validation
