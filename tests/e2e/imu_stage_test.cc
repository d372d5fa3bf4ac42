// Acceptance of the IMU stage at the mpu9150 preset (issue: IMU simulator and procedures).
#include <cmath>

#include <gtest/gtest.h>

#include "tests/common/headline.h"
#include "validation/imu_stage.h"

namespace panoptes::validation {
namespace {

TEST(ImuStage, Mpu9150CalibrationsAndAllanRecoverTruth) {
  ImuStageOptions o;
  o.plots = false;
  o.write_data = false;
  const auto r = RunImuStage(o);
  const auto& m = r.metrics;
  // The headline bounds (validation/report.h): levelled roll and pitch within 0.05 deg after
  // calibration; Mahony roll and pitch on the weaving flight within 1 deg RMS; gyro scale
  // within 0.1 %.
  EXPECT_TRUE(panoptes::testing::HeadlinesHold(m, "imu"));
  // Accelerometer (|g| fit): errors within 4 of the reported standard deviations.
  EXPECT_LT(m["accel_scale_err_sigma"].get<double>(), 4.0);
  EXPECT_LT(m["accel_bias_err_sigma"].get<double>(), 4.0);
  // Every static position and turn found by the detectors (31 holds, 3 axes x 2 directions).
  EXPECT_EQ(m["accel_static_intervals"].get<int>(), 31);
  EXPECT_EQ(m["gyro_turns_detected"].get<int>(), 6);
  // 3 h static record: ARW within 5 %, bias instability within 25 % (issue bounds), and B and K
  // within 3 of the standard deviations the analysis reports. At this preset the Allan minimum
  // sits at 500 s and K's slope hardly clears the floor within 3 h, so 25 % is not asked of K
  // here (its sd says how little 3 h tell); the Monte Carlo test checks K where 3 h resolve it.
  const auto& N = m["allan_arw_dps_per_sqrt_hz"];
  const auto& B = m["allan_bias_instability_dps"];
  const auto& K = m["allan_rrw_dps_per_sqrt_s"];
  ASSERT_FALSE(N["rel_err"].is_null());
  ASSERT_FALSE(B["rel_err"].is_null());
  EXPECT_LT(std::abs(N["rel_err"].get<double>()), 0.05);
  EXPECT_LT(std::abs(B["rel_err"].get<double>()), 0.25);
  EXPECT_LT(B["err_sigma"].get<double>(), 3.0);
  // K: within 3 sd where the record resolves it; otherwise null with the reason, never 0.
  if (K["err_sigma"].is_null()) EXPECT_TRUE(K["unresolved"].is_string());
  else EXPECT_LT(K["err_sigma"].get<double>(), 3.0);
  // 6-position jig (eq. 1-2, 0.2 deg face errors): scale and bias within 4 of their sds.
  EXPECT_LT(m["accel_scale_err_sigma_6pos"].get<double>(), 4.0);
  EXPECT_LT(m["accel_bias_err_sigma_6pos"].get<double>(), 4.0);
  // Gyro bias at rest against the bias the record carried: within 4 sd of the rest mean.
  EXPECT_LT(m["gyro_bias_err_dps"].get<double>(), 4 * m["gyro_bias_std_dps"].get<double>());
  // Gyro scale from the turntable within 4 of the reported (white-noise) sd. (Its headline 0.1 %
  // above: the bias cancels between + and - turns; white noise over 3 s turns leaves ~1e-4 of a
  // 90 deg turn. Mahony's 1 deg RMS above: the flight's 0.1 g uncoordinated lateral accelerations
  // tilt the accelerometer's vertical by up to 5.7 deg at a 20 s period; the filter's 50 s time
  // constant attenuates that swing ~16-fold.)
  EXPECT_LT(m["gyro_scale_err_sigma"].get<double>(), 4.0);
}

// An unresolved noise term is null with its reason, so "within 3 sd" cannot pass by default.
TEST(ScoreNoiseTerm, UnresolvedTermIsNullWithItsReason) {
  const auto resolved = ScoreNoiseTerm(1.1e-4, 1e-5, 1e-4, "");
  EXPECT_NEAR(resolved["rel_err"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(resolved["err_sigma"].get<double>(), 1.0, 1e-9);
  const auto unresolved = ScoreNoiseTerm(0.0, 0.0, 1e-4, "rate random walk not identifiable from this record");
  for (const char* k : {"value", "std", "rel_err", "err_sigma"}) EXPECT_TRUE(unresolved[k].is_null()) << k;
  EXPECT_EQ(unresolved["unresolved"], "rate random walk not identifiable from this record");
  EXPECT_TRUE(ScoreNoiseTerm(2e-5, std::nan(""), 1e-5, "")["err_sigma"].is_null());
}

}  // namespace
}  // namespace panoptes::validation
