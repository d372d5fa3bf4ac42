#include "core/imu/gyro_attitude.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/imu/record_checks.h"

namespace panoptes::imu {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A turntable record built directly: rest, then about each axis a raised-cosine turn of 90 deg
// one way and back, measured as (1 + s) w + b + white noise.
struct Table {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> w;
  std::vector<RotationSegment> segments;
  Table(const Eigen::Vector3d& scale, const Eigen::Vector3d& bias, double sigma, uint64_t seed) {
    std::mt19937_64 g(seed);
    std::normal_distribution<double> n(0, sigma);
    const double dt = 0.005, turn = kPi / 2, dur = 3.0;
    double time = 0;
    auto emit = [&](const Eigen::Vector3d& rate) {
      t.push_back(time);
      w.push_back(scale.cwiseProduct(rate) + bias + Eigen::Vector3d(n(g), n(g), n(g)));
      time += dt;
    };
    for (int i = 0; i < 400; ++i) emit(Eigen::Vector3d::Zero());
    for (int a = 0; a < 3; ++a)
      for (int sign : {-1, 1}) {
        const double t0 = time;
        for (int i = 0; i < int(dur / dt); ++i) {
          const double u = (time - t0) / dur;
          emit(Eigen::Vector3d::Unit(a) * sign * turn / dur * (1 - std::cos(2 * kPi * u)));
        }
        segments.push_back({t0 - 0.5 * dt, time, a, sign});
        for (int i = 0; i < 200; ++i) emit(Eigen::Vector3d::Zero());
      }
  }
};

// Eq. (3): over many seeds the scale error spread matches the reported standard deviation
// within +-20 % and the mean error is within 3 standard errors of zero; the bias cancels.
TEST(GyroCalibration, TurntableScaleMatchesItsReportedUncertainty) {
  const Eigen::Vector3d scale(1.021, 0.985, 1.007), bias(0.3, -0.2, 0.1);  // rad/s bias: large on purpose
  const double sigma = 0.02;
  constexpr int kTrials = 300;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), sum = Eigen::Vector3d::Zero(), sd_sum = Eigen::Vector3d::Zero();
  for (int trial = 0; trial < kTrials; ++trial) {
    const Table tab(scale, bias, sigma, trial);
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int i = 0; i < 400; ++i) b += tab.w[i];
    b /= 400;
    Eigen::Vector3d sd;
    const Eigen::Vector3d k = GyroScaleFromTurntable(tab.t, tab.w, tab.segments, b, kPi / 2, Eigen::Vector3d::Constant(sigma), &sd);
    const Eigen::Vector3d e = k - scale;
    sq += e.cwiseAbs2();
    sum += e;
    sd_sum += sd;
  }
  for (int a = 0; a < 3; ++a) {
    const double spread = std::sqrt(sq[a] / kTrials), reported = sd_sum[a] / kTrials;
    EXPECT_GT(spread / reported, 0.8) << a;
    EXPECT_LT(spread / reported, 1.2) << a;
    EXPECT_LT(std::abs(sum[a] / kTrials), 3 * reported / std::sqrt(double(kTrials))) << a;
  }
}

TEST(GyroCalibration, DetectedSegmentsGiveTheSameScale) {
  const Eigen::Vector3d scale(1.021, 0.985, 1.007), bias(0.3, -0.2, 0.1);
  const Table tab(scale, bias, 0.002, 1);
  const auto segs = DetectRotationSegments(tab.t, tab.w, bias, 0.05, 0.5);
  ASSERT_EQ(segs.size(), 6u);
  const Eigen::Vector3d k = GyroScaleFromTurntable(tab.t, tab.w, segs, bias, kPi / 2);
  EXPECT_LT((k - scale).cwiseAbs().maxCoeff(), 1e-3);
  auto missing = segs;
  missing.pop_back();
  EXPECT_THROW(GyroScaleFromTurntable(tab.t, tab.w, missing, bias, kPi / 2), InputError);
}

TEST(RecordChecks, ClippedRunsAreCountedAndNoiseIsNot) {
  const Eigen::Vector3d scale(1, 1, 1), bias(0, 0, 0);
  Table tab(scale, bias, 0.002, 2);
  std::string msg;
  EXPECT_EQ(CountSaturatedSamples(tab.w, &msg), 0u);
  EXPECT_TRUE(msg.empty());
  for (auto& v : tab.w) v.y() = std::min(v.y(), 0.8);  // clip the y turns at 0.8 rad/s
  EXPECT_GT(CountSaturatedSamples(tab.w, &msg), 100u);
  EXPECT_NE(msg.find("axis y"), std::string::npos) << msg;
}

// A still IMU's accelerometer (noise 0.01 m/s^2, quantised at 4 g's LSB) with 9 of every 21
// records (42 %) corrupted as a 252-byte FIFO burst read past its 139th byte corrupts them
// (register-file bytes: zeros, other registers, a rate read as an acceleration): they are left
// out, every one, and the mean is the truth within 4 standard errors; without them nothing is
// left out and the mean is the plain one.
TEST(RecordChecks, RobustRestMeanLeavesOutCorruptedRecords) {
  const Eigen::Vector3d g(0.3, -0.2, 9.79);
  const double sigma = 0.01, lsb = 9.80665 / 8192;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, sigma);
  std::vector<Eigen::Vector3d> still;
  for (int i = 0; i < 1000; ++i) {
    Eigen::Vector3d a = g + Eigen::Vector3d(n(rng), n(rng), n(rng));
    for (int k = 0; k < 3; ++k) a[k] = lsb * std::round(a[k] / lsb);
    still.push_back(a);
  }
  Eigen::Vector3d plain = Eigen::Vector3d::Zero();
  for (const auto& a : still) plain += a;
  plain /= double(still.size());
  size_t left_out = 99;
  EXPECT_EQ((RobustRestMean(still, 5, &left_out) - plain).norm(), 0.0);
  EXPECT_EQ(left_out, 0u);

  std::vector<Eigen::Vector3d> corrupted = still;
  const Eigen::Vector3d junk[] = {{0, 0, 0}, {20.2, -24.2, 0.91}, {0, 0.0024, 0}, {2.45, 0, 0}, {0.3, 9.79, 0.21}};
  size_t bad = 0;
  for (size_t i = 0; i < corrupted.size(); i += 21)
    for (size_t j = 12; j < 21 && i + j < corrupted.size(); ++j, ++bad) corrupted[i + j] = junk[(i + j) % 5];
  ASSERT_GT(bad, 100u);
  Eigen::Vector3d plain_corrupted = Eigen::Vector3d::Zero();
  for (const auto& a : corrupted) plain_corrupted += a;
  plain_corrupted /= double(corrupted.size());
  EXPECT_GT((plain_corrupted - g).norm(), 0.5);  // what the plain mean would give
  const Eigen::Vector3d robust = RobustRestMean(corrupted, 5, &left_out);
  EXPECT_EQ(left_out, bad);
  const double standard_error = sigma / std::sqrt(double(corrupted.size() - bad));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(robust[k], g[k], 4 * standard_error) << k;

  const std::vector<Eigen::Vector3d> equal(50, g);  // every reading the same quantum
  EXPECT_LT((RobustRestMean(equal, 5, &left_out) - g).norm(), 1e-12);
  EXPECT_EQ(left_out, 0u);
  EXPECT_THROW(RobustRestMean({}, 5, &left_out), InputError);
}

// Eq. (4) against known attitudes, and the Mahony filter holding a static attitude.
TEST(Attitude, LevellingAndMahonyRecoverRollAndPitch) {
  for (double roll : {-0.7, -0.1, 0.0, 0.4}) {
    for (double pitch : {-0.9, -0.2, 0.3, 1.0}) {
      const Eigen::Matrix3d R = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
      const Eigen::Vector3d f = R.transpose() * Eigen::Vector3d(0, 0, 9.81);  // specific force at rest
      const Eigen::Vector2d rp = LevelFromGravity(f);
      EXPECT_NEAR(rp.x(), roll, 1e-12);
      EXPECT_NEAR(rp.y(), pitch, 1e-12);
      // Start level: the filter must converge. With gains of 0.5 and 0.01 its slow mode is
      // ki / kp = 0.02 /s (the integrator first learns a spurious bias from the transient), so
      // run 1000 s.
      MahonyOptions fast;
      fast.kp = 0.5, fast.ki = 0.01;
      MahonyFilter m(fast);
      m.Initialise(Eigen::Vector3d(0, 0, 9.81));
      for (int k = 0; k < 200000; ++k) m.Update(Eigen::Vector3d::Zero(), f, 9.81, 0.005);
      EXPECT_NEAR(m.RollPitch().x(), roll, 1e-6);
      EXPECT_NEAR(m.RollPitch().y(), pitch, 1e-6);
    }
  }
}

}  // namespace
}  // namespace panoptes::imu

namespace panoptes::imu {
namespace {

// The attitude along a record from its rest: level from the rest's mean specific force, the
// gyro's rest mean taken as its bias; a record in g (not m/s^2) or moving in its rest refused.
TEST(TrackAttitude, LevelsFromTheRestAndRefusesBadRecords) {
  const double g0 = 9.80665, roll = 0.05, pitch = -0.03;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
  std::vector<rig::ImuSample> samples(400);
  const Eigen::Vector3d bias(0.01, -0.02, 0.005);
  for (size_t k = 0; k < samples.size(); ++k) {
    samples[k].t_ns = int64_t(k) * 5'000'000;  // 200 Hz
    samples[k].gyro = bias + 1e-4 * Eigen::Vector3d(std::sin(0.7 * k), std::cos(1.3 * k), std::sin(2.1 * k));
    samples[k].accel = R.transpose() * Eigen::Vector3d(0, 0, g0) + 1e-3 * Eigen::Vector3d(std::cos(0.9 * k), std::sin(1.7 * k), 0);
  }
  const auto track = TrackAttitude(samples, 1.0, g0, "test");
  ASSERT_EQ(track.size(), samples.size());
  const Eigen::Vector2d rp = LevelFromGravity(track.back().q_world_imu.conjugate() * Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(rp.x(), roll, 1e-3);  // the bias removed, the filter holds the level
  EXPECT_NEAR(rp.y(), pitch, 1e-3);
  // The batch procedure written out (the rest's means, the filter levelled on them, every sample
  // after): what the tracker, fed one sample at a time, must give bit for bit.
  Eigen::Vector3d w_mean = Eigen::Vector3d::Zero(), f_mean = Eigen::Vector3d::Zero();
  size_t rest = 0;
  for (; rest < samples.size() && rig::NsToSeconds(samples[rest].t_ns - samples[0].t_ns) <= 1.0; ++rest)
    w_mean += samples[rest].gyro, f_mean += samples[rest].accel;
  w_mean /= double(rest), f_mean /= double(rest);
  MahonyFilter reference;
  reference.Initialise(f_mean);
  AttitudeTracker tracker(1.0, g0, "test");
  for (size_t k = 0; k < samples.size(); ++k) {
    tracker.Feed(samples[k]);
    if (k)
      reference.Update(samples[k].gyro - w_mean, samples[k].accel, g0,
                       rig::NsToSeconds(samples[k].t_ns - samples[0].t_ns) - rig::NsToSeconds(samples[k - 1].t_ns - samples[0].t_ns));
    if (tracker.Started()) ASSERT_EQ(tracker.track()[k].q_world_imu.coeffs(), reference.q_world_imu().coeffs()) << k;
  }
  tracker.Finish();
  ASSERT_EQ(tracker.track().size(), track.size());
  for (size_t k = 0; k < track.size(); ++k) ASSERT_EQ(tracker.track()[k].q_world_imu.coeffs(), track[k].q_world_imu.coeffs()) << k;
  const auto mid = tracker.At(samples[10].t_ns + 2'500'000, 10'000'000);
  ASSERT_TRUE(mid);
  const Eigen::Quaterniond expect = track[10].q_world_imu.slerp(0.5, track[11].q_world_imu);
  EXPECT_LT(mid->angularDistance(expect), 1e-12);
  EXPECT_LT(mid->angularDistance(track[10].q_world_imu), track[11].q_world_imu.angularDistance(track[10].q_world_imu));
  EXPECT_EQ(tracker.At(samples[10].t_ns, 10'000'000)->coeffs(), track[10].q_world_imu.coeffs());
  EXPECT_FALSE(tracker.At(samples.front().t_ns - 1, 10'000'000));
  EXPECT_FALSE(tracker.At(samples.back().t_ns + 50'000'000, 10'000'000));
  EXPECT_FALSE(tracker.At(samples[10].t_ns + 2'500'000, 1'000'000));  // a gap wider than allowed
  // Out of order: refused naming the source.
  AttitudeTracker disordered(1.0, g0, "late.csv");
  disordered.Feed(samples[1]);
  EXPECT_THROW(disordered.Feed(samples[0]), InputError);
  auto in_g = samples;
  for (auto& s : in_g) s.accel /= g0;
  try {
    TrackAttitude(in_g, 1.0, g0, "in_g.csv");
    ADD_FAILURE() << "a record in g was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not m/s^2"), std::string::npos) << e.what();
  }
  auto moving = samples;
  for (size_t k = 0; k < 200; ++k) moving[k].gyro.x() += 0.3 * std::sin(0.05 * double(k));
  EXPECT_THROW(TrackAttitude(moving, 1.0, g0, "moving.csv"), InputError);
}

}  // namespace
}  // namespace panoptes::imu
