#include "sim/imu_simulator.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/imu/allan.h"
#include "core/common/units.h"

namespace panoptes::sim {
namespace {


// The analytic body rates agree with the attitude's derivative (central differences of R).
TEST(ImuTrajectory, AnalyticRatesMatchAttitudeDerivative) {
  const auto jig = MakeJig6(2.0, 3.0, 0.01, 1, 9.81);
  const auto table = MakeTurntable(30 * kDeg, 3.14159265358979323846, 1.0, 9.81);
  const FlightTrajectory flight(60, 9.81), grounded(60, 9.81, 7.0);  // at rest for 7 s, then the weave
  for (const ImuTrajectory* tr : {static_cast<const ImuTrajectory*>(jig.get()), static_cast<const ImuTrajectory*>(table.get()),
                                  static_cast<const ImuTrajectory*>(&flight), static_cast<const ImuTrajectory*>(&grounded)}) {
    for (double t = 0.3; t < tr->Duration() - 0.3; t += 0.37) {
      const double h = 1e-5;
      const Eigen::Matrix3d dR = tr->At(t - h).R_world_imu.transpose() * tr->At(t + h).R_world_imu;
      const Eigen::AngleAxisd aa(dR);
      const Eigen::Vector3d numeric = aa.axis() * aa.angle() / (2 * h);
      EXPECT_LT((numeric - tr->At(t).omega_imu).norm(), 1e-6) << "t = " << t;
    }
  }
  // Static: specific force is gravity up, |f| = g.
  EXPECT_NEAR(jig->At(1.0).f_imu.z(), 9.81, 1e-12);
  // The pre-flight rest holds the weave's initial attitude with zero rate and |f| = g; the weave
  // then runs as without the rest, delayed.
  EXPECT_EQ(grounded.At(3.0).omega_imu.norm(), 0.0);
  EXPECT_NEAR(grounded.At(3.0).f_imu.norm(), 9.81, 1e-12);
  EXPECT_LT((grounded.At(3.0).R_world_imu - flight.At(0.0).R_world_imu).norm(), 1e-15);
  EXPECT_LT((grounded.At(7.0 + 12.3).omega_imu - flight.At(12.3).omega_imu).norm(), 1e-15);
  EXPECT_LT((grounded.At(7.0 + 12.3).f_imu - flight.At(12.3).f_imu).norm(), 1e-12);
}

TEST(ImuSimulator, SameSeedSameStreamAndLongerRecordsExtendShorterOnes) {
  const ImuModel m = ImuPreset("mpu9150", 3);
  const auto shorter = SimulateImu(*MakeStatic(Eigen::Matrix3d::Identity(), 5.0, m.gravity), m, 11);
  const auto longer = SimulateImu(*MakeStatic(Eigen::Matrix3d::Identity(), 9.0, m.gravity), m, 11);
  ASSERT_EQ(shorter.samples.size(), 1001u);
  for (size_t k = 0; k < shorter.samples.size(); ++k) {
    ASSERT_EQ(shorter.samples[k].gyro, longer.samples[k].gyro) << k;
    ASSERT_EQ(shorter.samples[k].accel, longer.samples[k].accel) << k;
  }
  const auto other = SimulateImu(*MakeStatic(Eigen::Matrix3d::Identity(), 5.0, m.gravity), m, 12);
  EXPECT_NE(shorter.samples[10].gyro, other.samples[10].gyro);
}

// The simulator proves itself: the Allan deviation of a 3 h static record with the mpu9150
// preset's white noise and bias instability, and K raised to where 3 h resolve it (as in
// tests/e2e/allan_monte_carlo_test.cc, which repeats this over seeds), recovers the configured
// ARW within 5 %, and B and K within their fitted uncertainty (3 sigma) and 25 %.
TEST(ImuSimulator, AllanAnalysisRecoversConfiguredNoise) {
  ImuModel m = ImuPreset("ideal", 0);
  const ImuModel mpu = ImuPreset("mpu9150", 0);
  m.rate_hz = 100;
  m.gyro.white_density = mpu.gyro.white_density;
  m.gyro.bias_instability = mpu.gyro.bias_instability;
  m.gyro.rrw = 2e-4 * kDeg;
  const auto rec = SimulateImu(*MakeStatic(Eigen::Matrix3d::Identity(), 3 * 3600.0, m.gravity), m, 7);
  std::vector<double> y;
  y.reserve(rec.samples.size());
  for (const auto& s : rec.samples) y.push_back(s.gyro.x());
  imu::AllanOptions o;
  o.tau0_s = 1.0 / m.rate_hz;
  const auto terms = imu::ExtractNoiseTerms(imu::ComputeAllan(y, o));
  EXPECT_NEAR(terms.arw, m.gyro.white_density, 0.05 * m.gyro.white_density);
  EXPECT_NEAR(terms.bias_instability, m.gyro.bias_instability, std::max(3 * terms.bias_instability_std, 1e-12));
  EXPECT_NEAR(terms.bias_instability, m.gyro.bias_instability, 0.25 * m.gyro.bias_instability);
  EXPECT_NEAR(terms.rrw, m.gyro.rrw, std::max(3 * terms.rrw_std, 1e-12));
  EXPECT_NEAR(terms.rrw, m.gyro.rrw, 0.25 * m.gyro.rrw);
}

TEST(ImuSimulator, BiasFollowsTemperature) {
  ImuModel m = ImuPreset("ideal", 0);
  m.gyro.bias_temp_coeff = 0.01 * kDeg;  // 0.01 deg/s per K
  m.temperature_ramp_K_per_s = 0.1;      // 10 K over the 100 s record
  const auto rec = SimulateImu(*MakeStatic(Eigen::Matrix3d::Identity(), 100.0, m.gravity), m, 1);
  EXPECT_NEAR(rec.samples.back().gyro.x() - rec.samples.front().gyro.x(), 10 * 0.01 * kDeg, 1e-12);
  EXPECT_NEAR(rec.gyro_bias.back().z(), 10 * 0.01 * kDeg, 1e-12);
}

TEST(ImuSimulator, QuantisationAndSaturation) {
  ImuModel m = ImuPreset("mpu9150", 1);
  const auto rec = SimulateImu(*MakeTurntable(400 * kDeg, 3.14159265358979323846, 0.5, m.gravity), m, 2);
  bool saturated = false;
  for (const auto& s : rec.samples) {
    saturated |= s.saturated;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(s.gyro[i]), m.gyro.full_scale + 1e-12);
      EXPECT_NEAR(std::remainder(s.gyro[i], m.gyro.lsb), 0.0, 1e-9 * m.gyro.lsb);
    }
  }
  EXPECT_TRUE(saturated);  // 400 deg/s mean (800 peak) exceeds the 250 deg/s range
}

}  // namespace
}  // namespace panoptes::sim
