// The pano stage (issue 9) on the default rig with its *true* calibration: what remains is the
// depth's error alone. With the lidar's points the ROI registers within the bound the issue sets
// for estimated calibrations; without range the near zone misregisters by the parallax of the
// cameras' baselines (docs/method.md 8: 20-25 arcmin in the paper), at least 5 times more.
#include <iostream>

#include <gtest/gtest.h>

#include "tests/common/headline.h"
#include "tests/e2e/default_scenario_runs.h"
#include "tests/e2e/pano_expectations.h"
#include "validation/pano_stage.h"

namespace panoptes::validation {
namespace {

TEST(PanoStage, TrueCalibrationRegistersWithRangeAndNotWithout) {
  const auto& s = DefaultScenarioForTests();
  PanoStageOptions o;
  o.out_dir = TestOutDir("pano");
  o.roi.width = 512, o.roi.height = 384;
  const auto r = RunPanoStage(s, s.TruthRig(), o);
  const auto& m = r.metrics;
  for (const auto& key : {"with_range", "lidar_paper", "lrf", "lrf_continuous", "no_range", "viewer_offset", "viewer_offset_ignored"})
    std::cout << key << ": median " << m[key]["err_arcmin_median"] << ", p95 " << m[key]["err_arcmin_p95"] << ", near median "
              << m[key]["near_err_arcmin_median"] << " arcmin, " << m[key]["range_points"] << " points\n";
  ASSERT_FALSE(m["with_range"]["err_arcmin_median"].is_null());
  EXPECT_TRUE(panoptes::testing::HeadlinesHold(m["with_range"], "pano.with_range"));
  EXPECT_GT(m["with_range"]["vis_vis_arcmin"]["samples"].get<int>(), 1000);  // the ROI spans a VIS seam
  ASSERT_FALSE(m["no_range"]["near_err_arcmin_median"].is_null());
  EXPECT_GT(m["no_range"]["near_err_arcmin_median"].get<double>(), 5 * m["with_range"]["near_err_arcmin_median"].get<double>());
  ExpectPanoExperiments(m);
  std::cout << "lrf_sweep " << m["lrf_sweep"].dump() << "\n";
  for (const auto& [key, pairs] : m["image_registration"].items())
    for (const auto& p : pairs)
      std::cout << key << " " << p.dump() << "\n";
}

}  // namespace
}  // namespace panoptes::validation
