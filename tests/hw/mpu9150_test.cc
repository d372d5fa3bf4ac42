// The MPU-9150 / MPU-6050 driver against its register-level emulator in virtual time (no sleeps):
// registers set as configured, samples equal to the emulator's truth within one LSB, sample times
// against the true ones with a chip clock off nominal and jittered reads, the AK8975's sensitivity
// adjustment, overflow (counted, reset, never bridged), saturation, the MPU-6050, a wrong
// WHO_AM_I, glitching FIFO counts and bus errors; and LinuxI2cBus's errors.
#include "hw/imu/mpu9150.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "hw/emulators/mpu9150_emulator.h"

#include "tests/common/test_files.h"

namespace panoptes::hw {
namespace {

using namespace mpu9150;

constexpr int64_t kT0 = 1'700'000'000'000'000'000;  // a CLOCK_REALTIME-like origin
constexpr int64_t kMs = 1'000'000;
constexpr double kGyroLsb = M_PI / 180 / 65.5;          // rad/s at 500 dps
constexpr double kAccelLsb = kStandardGravity / 8192;  // m/s^2 at 4 g

// Every look at the clock finds a bus transfer's worth of time gone (20 us at 400 kHz).
// With `stall_every` > 0, about one look in that many also finds the host stalled for 0.3-1.5 s
// (descheduled under load): between any two bus messages, the FIFO count and its data too.
struct VirtualClock {
  int64_t t = kT0;
  int stall_every = 0;
  std::mt19937 rng{11};
  int64_t Now() {
    t += 20'000;
    if (stall_every > 0 && std::uniform_int_distribution<int>(1, stall_every)(rng) == 1)
      t += std::uniform_int_distribution<int64_t>(300 * kMs, 1500 * kMs)(rng);
    return t;
  }
};

rig::ImuSample Motion(int64_t t_ns) {
  const double s = double(t_ns - kT0) * 1e-9, w = 2 * M_PI;
  rig::ImuSample m;
  m.t_ns = t_ns;
  m.gyro = {0.5 * std::sin(w * 0.7 * s), 0.3 * std::cos(w * 1.1 * s), -0.2 + 0.1 * std::sin(w * 0.3 * s)};
  m.accel = {0.5 * std::sin(w * 0.5 * s), -0.3, kStandardGravity + 0.4 * std::cos(w * 0.9 * s)};
  return m;
}

struct Bench {
  explicit Bench(Mpu9150EmulatorOptions e = {}, Mpu9150Options d = {}) : emu(Emu(std::move(e))), imu(emu, Driver(std::move(d))) {}
  Mpu9150EmulatorOptions Emu(Mpu9150EmulatorOptions e) {
    e.now_ns = [this] { return clock.Now(); };
    if (!e.truth) e.truth = Motion;
    return e;
  }
  Mpu9150Options Driver(Mpu9150Options d) {
    d.now_ns = [this] { return clock.Now(); };
    d.sleep_ns = [this](int64_t ns) { clock.t += ns; };
    return d;
  }
  // `reads` reads, `interval_ms` +- `jitter_ms` (uniform) apart; everything they returned.
  Mpu9150Reading ReadFor(int reads, double interval_ms, double jitter_ms, uint32_t seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-jitter_ms, jitter_ms);
    Mpu9150Reading all;
    for (int i = 0; i < reads; ++i) {
      clock.t += int64_t((interval_ms + jitter(rng)) * kMs);
      Append(imu.Read(), &all);
    }
    return all;
  }
  static void Append(const Mpu9150Reading& r, Mpu9150Reading* all) {
    all->imu.insert(all->imu.end(), r.imu.begin(), r.imu.end());
    all->temperature_c.insert(all->temperature_c.end(), r.temperature_c.begin(), r.temperature_c.end());
    all->mag.insert(all->mag.end(), r.mag.begin(), r.mag.end());
  }
  VirtualClock clock;
  Mpu9150Emulator emu;
  Mpu9150 imu;
};

// Each sample against the truth at the time the emulator sampled it.
void ExpectTruth(const std::vector<rig::ImuSample>& got, const std::vector<int64_t>& true_t, size_t first_true = 0) {
  ASSERT_LE(got.size() + first_true, true_t.size());
  for (size_t i = 0; i < got.size(); ++i) {
    const rig::ImuSample want = Motion(true_t[first_true + i]);
    for (int a = 0; a < 3; ++a) {
      ASSERT_NEAR(got[i].gyro[a], want.gyro[a], kGyroLsb) << i;
      ASSERT_NEAR(got[i].accel[a], want.accel[a], kAccelLsb) << i;
    }
    ASSERT_FALSE(got[i].saturated) << i;
  }
}


TEST(Mpu9150, ConfiguresTheRegistersAsAsked) {
  Bench b;
  EXPECT_EQ(b.emu.reg(kPwrMgmt1), 0x01);  // awake, CLKSEL = PLL on gyro X
  EXPECT_EQ(b.emu.reg(kConfig), 3);       // DLPF_CFG 3: 42 Hz
  EXPECT_EQ(b.emu.reg(kSmplrtDiv), 4);    // 1 kHz / 5 = 200 Hz
  EXPECT_EQ(b.emu.reg(kGyroConfig), 1 << 3);
  EXPECT_EQ(b.emu.reg(kAccelConfig), 1 << 3);
  EXPECT_EQ(b.emu.reg(kFifoEn), 0x78);    // XG, YG, ZG, ACCEL
  EXPECT_EQ(b.emu.reg(kUserCtrl), 0x40);  // FIFO_EN, I2C master off
  EXPECT_EQ(b.emu.reg(kIntPinCfg), kI2cBypassEn);
  EXPECT_DOUBLE_EQ(b.emu.period_ns(), 5e6);
  EXPECT_EQ(b.imu.record_bytes(), 12);

  Mpu9150Options d;
  d.sample_rate_hz = 100, d.dlpf_hz = 20, d.gyro_fs_dps = 2000, d.accel_fs_g = 16, d.fifo_temperature = true;
  Bench c({}, d);
  EXPECT_EQ(c.emu.reg(kConfig), 4);
  EXPECT_EQ(c.emu.reg(kSmplrtDiv), 9);
  EXPECT_EQ(c.emu.reg(kGyroConfig), 3 << 3);
  EXPECT_EQ(c.emu.reg(kAccelConfig), 3 << 3);
  EXPECT_EQ(c.emu.reg(kFifoEn), 0xF8);
  EXPECT_EQ(c.imu.record_bytes(), 14);
  const Mpu9150Reading r = c.ReadFor(10, 20, 0);
  ASSERT_EQ(r.temperature_c.size(), r.imu.size());
  ASSERT_GT(r.imu.size(), 15u);
  for (double t : r.temperature_c) EXPECT_NEAR(t, 25, 1.0 / 340);
  for (size_t i = 0; i < r.imu.size(); ++i)  // 2000 dps, 16 g scales
    EXPECT_NEAR(r.imu[i].accel.z(), Motion(c.emu.read_times()[i]).accel.z(), kStandardGravity / 2048);

  std::string why;
  for (auto bad : {&Mpu9150Options::sample_rate_hz, &Mpu9150Options::dlpf_hz, &Mpu9150Options::gyro_fs_dps, &Mpu9150Options::accel_fs_g}) {
    Mpu9150Options o;
    o.*bad = 333;
    EXPECT_FALSE(o.IsValid(&why));
    EXPECT_NE(testing::InputErrorOf([&] { Bench x({}, o); }).find("imu0: "), std::string::npos);
  }
}

TEST(Mpu9150, SamplesEqualTheTruthWithinOneLsb) {
  Bench b;
  const Mpu9150Reading r = b.ReadFor(100, 20, 5);  // 2 s
  EXPECT_EQ(r.imu.size(), b.emu.read_times().size());
  EXPECT_GT(r.imu.size(), 390u);
  ExpectTruth(r.imu, b.emu.read_times());
  EXPECT_EQ(b.imu.stats().samples, int64_t(r.imu.size()));
  EXPECT_EQ(b.imu.stats().overflows + b.imu.stats().bad_counts + b.imu.stats().fifo_resets, 0);
}

// Where the truth has none (an emulated record's time outside the record) the chip takes no
// sample: nothing is read before the record begins, and every sample after is the truth's.
TEST(Mpu9150, NoSamplesWhereTheTruthHasNone) {
  Mpu9150EmulatorOptions e;
  int64_t begins = INT64_MAX;  // set once the driver is up: the record begins 600 ms later
  e.truth = [&begins](int64_t t) -> std::optional<rig::ImuSample> {
    if (t < begins) return std::nullopt;
    return Motion(t);
  };
  Bench b(e);
  begins = b.clock.t + 600 * kMs;
  const Mpu9150Reading before = b.ReadFor(20, 20, 0);  // 400 ms
  EXPECT_TRUE(before.imu.empty()) << before.imu.size() << " samples before the record";
  const Mpu9150Reading after = b.ReadFor(50, 20, 0);   // 1 s more
  ASSERT_GT(after.imu.size(), 100u);
  EXPECT_GE(b.emu.read_times().front(), begins);
  ExpectTruth(after.imu, b.emu.read_times());
}

// The chip's clock 1.5 % fast, reads 20 +- 9 ms apart with 20 us per bus transfer, 30 draws of
// the read times: the period estimate converges to the true period; every stamp is within a
// period of the truth (a first read knows its newest record only to a period); the worst stamp
// error after 2 s of reads (100 reads) and after 4 s narrows as reads land near sample edges
// (the median over the draws); regression guards: at most 8 % and 5 % of a period, 3.5 % and
// 2.5 % in the median (at 203 Hz 0.4 ms,
// 0.25 ms, 0.17 ms, 0.12 ms; stamping the newest record with the read time, as Linux's
// interrupt-driven formula would here, is up to a whole period late). Measured: 1.4-7.1 % and
// 0.6-3.7 %, medians 2.5 % and 1.7 %. (One draw alone proves little: before the FIFO's status
// was read after each burst, the draw this test took gave 1.1 % and 1.1 %; others up to 6.3 % and 3.9 %.)
TEST(Mpu9150, SampleTimesFollowThePeriodEstimate) {
  std::vector<double> after2s, after4s;
  for (uint32_t seed = 1; seed <= 30; ++seed) {
    Mpu9150EmulatorOptions e;
    e.clock_error = 0.015;
    Bench b(e);
    const Mpu9150Reading r = b.ReadFor(400, 20, 9, seed);  // 8 s
    const auto& truth = b.emu.read_times();
    ASSERT_EQ(r.imu.size(), truth.size());
    const double p = b.emu.period_ns();
    EXPECT_NEAR(b.imu.clock().period_ns(), p, 2e-4 * p) << "draw " << seed;
    double after2 = 0, after4 = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      const double err = std::abs(double(r.imu[i].t_ns - truth[i]));
      ASSERT_LT(err, p) << "draw " << seed << " sample " << i;
      if (i > 0) {
        ASSERT_GT(r.imu[i].t_ns, r.imu[i - 1].t_ns);
      }
      if (truth[i] - kT0 > 2'000 * kMs) after2 = std::max(after2, err / p);
      if (truth[i] - kT0 > 4'000 * kMs) after4 = std::max(after4, err / p);
    }
    after2s.push_back(after2), after4s.push_back(after4);
  }
  const auto median = [](std::vector<double> v) { std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end()); return v[v.size() / 2]; };
  const double max2 = *std::max_element(after2s.begin(), after2s.end()), max4 = *std::max_element(after4s.begin(), after4s.end());
  EXPECT_LT(median(after4s), median(after2s));  // the intervals narrow
  // Regression guards a little above what was measured (no model gives these).
  EXPECT_LT(max2, 0.08);
  EXPECT_LT(max4, 0.05);
  EXPECT_LT(median(after2s), 0.035);
  EXPECT_LT(median(after4s), 0.025);
  std::printf("worst stamp error over 30 draws, in periods: after 2 s median %.2f %% max %.2f %%, after 4 s median %.2f %% max %.2f %%\n",
              100 * median(after2s), 100 * max2, 100 * median(after4s), 100 * max4);
}

TEST(Mpu9150, MagnetometerAppliesTheSensitivityAdjustmentExactly) {
  Mpu9150EmulatorOptions e;
  e.asa = {150, 100, 128};
  e.field_ut = [](int64_t) { return Eigen::Vector3d(20.3, -35.1, 42.7); };
  Bench b(e);
  EXPECT_EQ(b.imu.asa(), e.asa);
  EXPECT_EQ(b.emu.reg(kIntPinCfg), kI2cBypassEn);
  const Mpu9150Reading r = b.ReadFor(20, 20, 0);
  ASSERT_GE(r.mag.size(), 18u);  // every read but the first finds the 7.3 ms conversion done
  auto adj = [&](int i) { return (e.asa[i] - 128) * 0.5 / 128 + 1; };
  const auto& raw = b.emu.ak_raw();
  const Eigen::Vector3d ak(raw[0] * kAkUtPerLsb * adj(0), raw[1] * kAkUtPerLsb * adj(1), raw[2] * kAkUtPerLsb * adj(2));
  int64_t last = 0;
  for (const MagReading& m : r.mag) {
    EXPECT_EQ(m.field_ut, Eigen::Vector3d(ak.y(), ak.x(), -ak.z()));  // the AK8975's y, x, -z
    EXPECT_NEAR(m.field_ut.x(), 20.3, 0.15 * adj(1));
    EXPECT_NEAR(m.field_ut.y(), -35.1, 0.15 * adj(0));
    EXPECT_NEAR(m.field_ut.z(), 42.7, 0.15 * adj(2));
    EXPECT_FALSE(m.overflow);
    EXPECT_GT(m.t_ns, last);
    last = m.t_ns;
  }
  EXPECT_EQ(b.imu.stats().mag_readings, int64_t(r.mag.size()));

  e.field_ut = [](int64_t) { return Eigen::Vector3d(2000, 900, 0); };  // beyond 2400 uT summed: HOFL
  Bench o(e);
  const Mpu9150Reading h = o.ReadFor(3, 20, 0);
  ASSERT_FALSE(h.mag.empty());
  EXPECT_TRUE(h.mag.back().overflow);
}

// Reading 1 s late (200 records into an 85-record FIFO): counted, the FIFO reset, nothing
// returned from it; the samples before and after are true and a gap of >= 100 periods apart.
TEST(Mpu9150, AnOverflowIsCountedResetAndNeverBridged) {
  Bench b;
  Mpu9150Reading all = b.ReadFor(25, 20, 5);
  const size_t before = all.imu.size();
  b.clock.t += 1000 * kMs;
  const Mpu9150Reading late = b.imu.Read();
  EXPECT_TRUE(late.imu.empty());
  EXPECT_GT(b.emu.overflows(), 0);
  EXPECT_EQ(b.imu.stats().overflows, 1);
  EXPECT_EQ(b.imu.stats().fifo_resets, 1);
  Bench::Append(b.ReadFor(25, 20, 5, 2), &all);
  ASSERT_GT(all.imu.size(), before + 80);
  ExpectTruth(all.imu, b.emu.read_times());
  const double p = b.emu.period_ns();
  EXPECT_GT(double(all.imu[before].t_ns - all.imu[before - 1].t_ns), 100 * p);
  for (size_t i = 1; i < all.imu.size(); ++i) {
    ASSERT_LT(std::abs(double(all.imu[i].t_ns - b.emu.read_times()[i])), p) << i;
    if (i != before) {
      ASSERT_LT(double(all.imu[i].t_ns - all.imu[i - 1].t_ns), 2 * p) << i;  // contiguous
    }
  }
  EXPECT_EQ(b.imu.stats().overflows, 1);
}

// Stalls of 0.3-1.5 s (in about one clock look in 40, between any two bus messages) overflow the
// FIFO, during a burst too: its oldest bytes are overwritten while the driver reads, and the burst
// then starts inside a record (one record's accelerometer with the next one's gyro). The bursts
// after a stall are long, up to 82 records in 252-byte messages. With the chip's clock on nominal,
// 1.5 % fast and 3 % slow: no misaligned record comes out (each sample is, within one LSB, the
// truth at a time the emulator sampled, in order) and every stamp is within a period of that time,
// right after a reset too (where a count read the host was preempted in is all the clock knows).
TEST(Mpu9150, StallsAnywhereNeverMisalignOrMisstampARecord) {
  for (const double clock_error : {0.0, 0.015, -0.03}) {
    Mpu9150EmulatorOptions e;
    e.clock_error = clock_error;
    Bench b(e);
    b.clock.stall_every = 40;
    const Mpu9150Reading r = b.ReadFor(3000, 20, 5);
    EXPECT_GT(b.imu.stats().overflows, 100);
    ASSERT_GT(r.imu.size(), 5000u);
    const auto& sampled = b.emu.read_times();  // every record read whole, delivered or dropped with its burst
    const double p = b.emu.period_ns();
    size_t j = 0;
    double worst = 0;
    for (size_t i = 0; i < r.imu.size(); ++i) {
      const auto is = [&](int64_t t) {
        const rig::ImuSample want = Motion(t);
        return (r.imu[i].gyro - want.gyro).cwiseAbs().maxCoeff() <= kGyroLsb && (r.imu[i].accel - want.accel).cwiseAbs().maxCoeff() <= kAccelLsb;
      };
      while (j < sampled.size() && !is(sampled[j])) ++j;
      ASSERT_LT(j, sampled.size()) << "clock error " << clock_error << ": sample " << i << " is no record the chip took";
      worst = std::max(worst, std::abs(double(r.imu[i].t_ns - sampled[j])));
      ASSERT_LT(std::abs(double(r.imu[i].t_ns - sampled[j])), p) << "clock error " << clock_error << ": sample " << i;
      if (i > 0) {
        ASSERT_GT(r.imu[i].t_ns, r.imu[i - 1].t_ns) << i;
      }
      ++j;
    }
    std::printf("clock error %+.3f: %zu samples, %lld overflows, worst stamp error %.2f periods\n", clock_error, r.imu.size(),
                static_cast<long long>(b.imu.stats().overflows), worst / p);
  }
}

// The period the reads before a FIFO reset allowed bounds the one after it, until the reads after
// it contradict that bound: then the part's tolerance bounds it again. Reads every 20 ms of a
// 200 Hz chip 1 % slow (record k at k * 5.05 ms), bracketed by 40 us: the estimate converges; after a reset it
// starts from there; a chip that then runs 3 % fast (a new part behind the same bus, say) is
// followed, not held at the old bound.
TEST(FifoClock, APeriodBoundAcrossAResetYieldsToReadsThatContradictIt) {
  FifoClock clock(5e6);
  auto read = [&clock](double period, int64_t t0, int n_reads) {
    for (int q = 1; q <= n_reads; ++q) {
      const int64_t before = t0 + int64_t(q) * 20 * kMs, after = before + 40'000;
      const int64_t m = int64_t(std::floor(double(before - t0) / period)) + 1;  // records 0..m-1 by `before`
      clock.Observe(m, before, after, true);
    }
  };
  read(5.05e6, kT0, 200);
  EXPECT_NEAR(clock.period_ns(), 5.05e6, 1e-3 * 5.05e6);
  clock.Reset();
  EXPECT_NEAR(clock.period_ns(), 5.05e6, 2e-3 * 5.05e6);  // not nominal: the bound carried over
  read(4.85e6, kT0 + 10'000 * kMs, 200);
  EXPECT_NEAR(clock.period_ns(), 4.85e6, 1e-3 * 4.85e6);
}

TEST(Mpu9150, SaturationIsFlagged) {
  Mpu9150EmulatorOptions e;
  e.truth = [](int64_t t) {
    rig::ImuSample m = Motion(t);
    if ((t - kT0) / (100 * kMs) % 2 == 1) m.gyro.x() = 20, m.accel.y() = -50;  // beyond 500 dps, 4 g
    return m;
  };
  Bench b(e);
  const Mpu9150Reading r = b.ReadFor(50, 20, 0);
  int saturated = 0;
  for (size_t i = 0; i < r.imu.size(); ++i) {
    const bool over = (b.emu.read_times()[i] - kT0) / (100 * kMs) % 2 == 1;
    ASSERT_EQ(r.imu[i].saturated, over) << i;
    if (!over) continue;
    ++saturated;
    EXPECT_DOUBLE_EQ(r.imu[i].gyro.x(), 32767 * kGyroLsb);
    EXPECT_DOUBLE_EQ(r.imu[i].accel.y(), -32768 * kAccelLsb);
  }
  EXPECT_GT(saturated, 50);
}

TEST(Mpu9150, Mpu6050HasNoMagnetometer) {
  Mpu9150EmulatorOptions e;
  e.magnetometer = false;
  Mpu9150Options d;
  d.magnetometer = false;
  Bench b(e, d);
  EXPECT_EQ(b.emu.reg(kIntPinCfg), 0);
  const Mpu9150Reading r = b.ReadFor(20, 20, 5);
  EXPECT_TRUE(r.mag.empty());
  ExpectTruth(r.imu, b.emu.read_times());
  const std::string err = testing::InputErrorOf([&] { Bench x(e); });  // asking for the AK8975 of an MPU-6050
  EXPECT_NE(err.find("0x0c"), std::string::npos) << err;
}

TEST(Mpu9150, AWrongWhoAmIIsAOneLineInputError) {
  Mpu9150EmulatorOptions e;
  e.who_am_i = 0x70;
  const std::string err = testing::InputErrorOf([&] { Bench b(e); });
  EXPECT_EQ(err, "mpu9150 emulator: imu0 at 0x68: WHO_AM_I (0x75) reads 0x70, expected 0x68 (an MPU-6050 / MPU-9150)");
  Mpu9150EmulatorOptions slow;
  slow.reset_ns = 2'000'000'000;  // DEVICE_RESET never clears within the driver's 200 ms
  EXPECT_EQ(testing::InputErrorOf([&] { Bench b(slow); }), "mpu9150 emulator: imu0 at 0x68: PWR_MGMT_1 DEVICE_RESET did not clear");
}

// Every 3rd FIFO_COUNT 5 bytes more or fewer than the FIFO holds: whole records only, none lost
// or read twice, the times still within a period.
TEST(Mpu9150, GlitchingFifoCountsLoseNoRecord) {
  Mpu9150EmulatorOptions e;
  e.glitch_count_every = 3;
  Bench b(e);
  const Mpu9150Reading r = b.ReadFor(100, 20, 5);
  EXPECT_GE(b.imu.stats().bad_counts, 30);
  EXPECT_EQ(b.imu.stats().fifo_resets, 0);
  ASSERT_EQ(r.imu.size(), b.emu.read_times().size());
  ExpectTruth(r.imu, b.emu.read_times());
  for (size_t i = 0; i < r.imu.size(); ++i) EXPECT_LT(std::abs(double(r.imu[i].t_ns - b.emu.read_times()[i])), b.emu.period_ns()) << i;
}

TEST(Mpu9150, BusErrorsPropagateAndTheFifoRestarts) {
  Bench b;
  Mpu9150Reading all = b.ReadFor(5, 20, 0);
  b.emu.FailReads(0x68, kIntStatus, 1);  // before any FIFO byte: nothing to recover
  b.clock.t += 20 * kMs;
  EXPECT_NE(testing::InputErrorOf([&] { b.imu.Read(); }).find("0x68: read of register 0x3a failed: Remote I/O error"), std::string::npos);
  Bench::Append(b.ReadFor(5, 20, 0), &all);
  EXPECT_EQ(b.imu.stats().fifo_resets, 0);
  ASSERT_EQ(all.imu.size(), b.emu.read_times().size());  // none lost
  ExpectTruth(all.imu, b.emu.read_times());

  b.emu.FailReads(0x68, kFifoRw, 1);  // cut short mid-FIFO: the next Read() resets first
  b.clock.t += 20 * kMs;
  EXPECT_THROW(b.imu.Read(), InputError);
  const Mpu9150Reading after = b.ReadFor(10, 20, 0);
  EXPECT_EQ(b.imu.stats().fifo_resets, 1);
  ASSERT_GT(after.imu.size(), 30u);
  ExpectTruth(after.imu, b.emu.read_times(), b.emu.read_times().size() - after.imu.size());

  Mpu9150EmulatorOptions e;
  Bench ok(e);
  ok.emu.FailReads(kAkAddress, kAkSt1, 1);
  ok.clock.t += 20 * kMs;
  EXPECT_THROW(ok.imu.Read(), InputError);
  EXPECT_FALSE(ok.ReadFor(3, 20, 0).mag.empty());  // the magnetometer carries on
}

TEST(Mpu9150Bus, LinuxI2cBusErrorsNameThePathAndAddress) {
  EXPECT_NE(testing::InputErrorOf([] { LinuxI2cBus bus("/dev/panoptes-no-such-i2c"); }).find("/dev/panoptes-no-such-i2c: cannot open"), std::string::npos);
  LinuxI2cBus null("/dev/null");  // not an i2c adapter: the transfer fails
  uint8_t v = 0;
  const std::string err = testing::InputErrorOf([&] { null.Read(0x68, kWhoAmI, &v, 1); });
  EXPECT_NE(err.find("/dev/null: address 0x68: read of 1 bytes from register 0x75 failed"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
}

}  // namespace
}  // namespace panoptes::hw
