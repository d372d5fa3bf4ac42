// Monte Carlo over seeds of the simulator's self-test (issue acceptance): from 3 h static
// records, the Allan noise terms are unbiased, ARW is within 5 %, B and K within 25 % of the
// configured truth (K: all but the ~2-sigma tail), and the standard deviations the analysis
// reports are not optimistic (their 95 % intervals hold the truth at the nominal rate).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/imu/allan.h"
#include "sim/imu_simulator.h"
#include "core/common/units.h"

namespace panoptes {
namespace {


struct TermTrials {
  const char* name;
  double truth;
  std::vector<double> estimate, sd;
};

void ExpectHonest(const TermTrials& t, double max_rel_err) {
  const double n = double(t.estimate.size());
  double mean = 0, mean_sd2 = 0;
  int inside95 = 0, within_bound = 0;
  for (size_t i = 0; i < t.estimate.size(); ++i) {
    const double e = t.estimate[i] - t.truth;
    within_bound += std::abs(e) < max_rel_err * t.truth;
    mean += e / n;
    mean_sd2 += t.sd[i] * t.sd[i] / n;
    inside95 += std::abs(e) <= 1.96 * t.sd[i];
  }
  double spread2 = 0;
  for (double v : t.estimate) spread2 += (v - t.truth - mean) * (v - t.truth - mean) / (n - 1);
  const double reported = std::sqrt(mean_sd2), spread = std::sqrt(spread2);
  // No bias beyond 3 standard errors of the mean.
  EXPECT_LT(std::abs(mean), 3 * reported / std::sqrt(n)) << t.name << " mean error " << mean / t.truth;
  // Spread over reported sd: the sample sd of n = 36 values scatters by 1 / sqrt(2 (n - 1)) =
  // 12 %, so 1.36 is 3 sigma above an honest 1: the sd must not be optimistic. It may be
  // conservative down to half (ARW's allows for a quantisation term the data may not have).
  EXPECT_GT(spread / reported, 0.5) << t.name;
  EXPECT_LT(spread / reported, 1.36) << t.name;
  // 95 % intervals: 34.2 of 36 expected; fewer than 31 has probability < 1 %.
  EXPECT_GE(inside95, 31) << t.name;
  // The bounds (ARW 5 %, B and K 25 %) per record. K's sd here is ~12 %, so
  // 25 % is ~2 of its sd and ~5 % of 3 h records exceed it by chance: at least 31 of 36 (fewer
  // has probability ~1 %) must be within.
  EXPECT_GE(within_bound, 31) << t.name << ": records within " << max_rel_err * 100 << " %";
  std::printf("%-4s truth %.4g  mean rel err %+.4f  spread %.4f  reported sd %.4f  ratio %.2f  inside 95 %% %d/%d  "
              "within %.0f %% %d/%d\n", t.name, t.truth, mean / t.truth, spread / t.truth, reported / t.truth,
              spread / reported, inside95, int(n), max_rel_err * 100, within_bound, int(n));
}

// The mpu9150 preset's white noise and bias instability (0.005 deg/s/sqrt(Hz), 4.6 deg/h) with
// K raised from the preset's 1.7e-5 to 2e-4 deg/s/sqrt(s): there the +1/2 slope takes over near
// 55 s and a 3 h record resolves K (at the preset's K the Allan minimum sits at 500 s and the
// slope never clears the floor within 3 h). No quantisation or device errors; 100 Hz keeps the
// run short (the terms do not depend on the rate).
TEST(AllanMonteCarlo, NoiseTermsUnbiasedWithHonestUncertainty) {
  sim::ImuModel m = sim::ImuPreset("ideal", 0);
  const sim::ImuModel mpu = sim::ImuPreset("mpu9150", 0);
  m.rate_hz = 100;
  m.gyro.white_density = mpu.gyro.white_density;
  m.gyro.bias_instability = mpu.gyro.bias_instability;
  m.gyro.rrw = 2e-4 * kDeg;
  TermTrials arw{"ARW", m.gyro.white_density, {}, {}}, b{"B", m.gyro.bias_instability, {}, {}},
      k{"K", m.gyro.rrw, {}, {}};
  const auto still = sim::MakeStatic(Eigen::Matrix3d::Identity(), 3 * 3600.0, m.gravity);
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const auto rec = sim::SimulateImu(*still, m, seed);
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> y;
      y.reserve(rec.samples.size());
      for (const auto& s : rec.samples) y.push_back(s.gyro[axis]);
      imu::AllanOptions o;
      o.tau0_s = 1.0 / m.rate_hz;
      const auto terms = imu::ExtractNoiseTerms(imu::ComputeAllan(y, o));
      arw.estimate.push_back(terms.arw), arw.sd.push_back(terms.arw_std);
      b.estimate.push_back(terms.bias_instability), b.sd.push_back(terms.bias_instability_std);
      k.estimate.push_back(terms.rrw), k.sd.push_back(terms.rrw_std);
    }
  }
  ExpectHonest(arw, 0.05);
  ExpectHonest(b, 0.25);
  ExpectHonest(k, 0.25);
}

}  // namespace
}  // namespace panoptes
