// The Dimetix-protocol rangefinder driver against its emulator on a pty (the line a USB-serial
// adapter gives): exact distances, the module's errors as invalid readings, garbage and cut
// lines skipped and counted (never read as a distance), silence as a timeout, tracking mode;
// and the line parser on random bytes.
#include "hw/rangefinder/dimetix.h"

#include <chrono>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "hw/emulators/dimetix_emulator.h"

namespace panoptes::hw {
namespace {

DimetixOptions Driver(const DimetixEmulator& emu, std::chrono::milliseconds timeout = std::chrono::milliseconds(500)) {
  DimetixOptions o;
  o.serial.port = emu.slave_path();
  o.timeout = timeout;
  o.latency_ns = 2'000'000;
  return o;
}

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

TEST(DimetixLine, ParsesTheProtocolStrictly) {
  auto p = ParseDimetixLine("g0g+00123456");
  EXPECT_EQ(p.kind, DimetixLine::Kind::kDistance);
  EXPECT_EQ(p.tenths_mm, 123456);
  EXPECT_EQ(p.command, 'g');
  EXPECT_EQ(ParseDimetixLine("g3h+00000010").module, 3);
  p = ParseDimetixLine("g0@E255");
  EXPECT_EQ(p.kind, DimetixLine::Kind::kError);
  EXPECT_EQ(p.error_code, 255);
  EXPECT_EQ(ParseDimetixLine("g0?").kind, DimetixLine::Kind::kStopped);
  for (const char* bad : {"", "g0g+0012", "g0g+001234567", "g0g+0012345x", "x0g+00123456", "g0g-00123456", "g0@E25", "g0@Exyz", "gg+00123456"})
    EXPECT_EQ(ParseDimetixLine(bad).kind, DimetixLine::Kind::kInvalid) << bad;
}

// Random bytes (and random edits of a good line) are never a distance unless they are one.
TEST(DimetixLine, RandomBytesNeverCrashOrReadAsADistance) {
  std::mt19937 rng(3);
  int distances = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::string s = "g0g+00123456";
    if (trial % 2) {
      s.assign(size_t(rng() % 20), '\0');
      for (auto& c : s) c = char(rng() % 256);
    } else {
      s[rng() % s.size()] = char(rng() % 256);
      if (rng() % 3 == 0) s.resize(rng() % s.size());
    }
    const auto p = ParseDimetixLine(s);
    if (p.kind == DimetixLine::Kind::kDistance) {
      ++distances;
      ASSERT_EQ(s.size(), 12u) << s;
      ASSERT_EQ(std::to_string(p.tenths_mm).size() <= 8, true);
    }
  }
  EXPECT_GT(distances, 0);  // edits of a digit stay distances
}

TEST(Dimetix, SingleMeasurementsAreExactAndStampedOnTheHostClock) {
  DimetixEmulatorOptions e;
  e.distance_m = [](int64_t k) { return 1.2345 + 0.1 * double(k); };
  DimetixEmulator emu(e);
  DimetixRangefinder lrf(Driver(emu));
  for (int k = 0; k < 5; ++k) {
    const int64_t before = RealtimeNs();
    const auto r = lrf.Measure();
    ASSERT_TRUE(r) << k;
    EXPECT_TRUE(r->valid);
    EXPECT_NEAR(r->range_m, 1.2345 + 0.1 * k, 1e-9);  // 0.1 mm steps, exact
    EXPECT_EQ(r->sensor, "range0");
    EXPECT_GE(r->t_ns, before - 2'000'000);  // receive time less the 2 ms latency
    EXPECT_LE(r->t_ns, RealtimeNs() - 2'000'000);
  }
  EXPECT_EQ(lrf.stats().readings, 5);
  EXPECT_EQ(lrf.stats().invalid_lines, 0);
}

// Garbage before every 2nd reply, every 3rd reply cut short, every 5th an error code: each
// measurement is a good distance, the module's error (invalid reading), or a timeout where the
// cut line was the only answer; never a wrong distance.
TEST(Dimetix, AFaultyLineNeverGivesAWrongDistance) {
  DimetixEmulatorOptions e;
  e.distance_m = [](int64_t k) { return 5.0 + 0.001 * double(k); };
  e.garbage_every = 2;
  e.truncate_every = 3;
  e.error_every = 5;
  DimetixEmulator emu(e);
  DimetixRangefinder lrf(Driver(emu, std::chrono::milliseconds(200)));
  int good = 0, errors = 0, timeouts = 0;
  for (int k = 0; k < 30; ++k) {
    const auto r = lrf.Measure();
    if (!r) {
      ++timeouts;
      continue;
    }
    if (!r->valid) {
      ++errors;
      EXPECT_EQ(lrf.last_error(), 255);
      continue;
    }
    ++good;
    EXPECT_GE(r->range_m, 5.0 - 1e-9);
    EXPECT_LE(r->range_m, 5.0 + 0.001 * 30 + 1e-9);
    EXPECT_NEAR(std::fmod(r->range_m * 1e4, 10.0), 0.0, 1e-6) << r->range_m;  // whole mm: the emulator's steps
  }
  EXPECT_EQ(good + errors + timeouts, 30);
  EXPECT_EQ(errors, 4);     // replies 5, 10, 20, 25 (15 and 30 are cut as well)
  EXPECT_EQ(timeouts, 10);  // replies 3, 6, ... 30 cut short: no whole answer
  EXPECT_GT(lrf.stats().invalid_lines, 15);  // the garbage and the cut lines, counted
}

TEST(Dimetix, ASilentModuleIsATimeoutWithinItsBound) {
  DimetixEmulatorOptions e;
  e.silent_after = 2;
  DimetixEmulator emu(e);
  DimetixRangefinder lrf(Driver(emu, std::chrono::milliseconds(100)));
  ASSERT_TRUE(lrf.Measure());
  ASSERT_TRUE(lrf.Measure());
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(lrf.Measure());
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.1);
  EXPECT_LT(waited, 1.0);
  EXPECT_EQ(lrf.stats().timeouts, 1);
}

TEST(Dimetix, TrackingStreamsUntilStopped) {
  DimetixEmulatorOptions e;
  e.tracking_hz = 100;
  e.distance_m = [](int64_t k) { return 2.0 + 1e-4 * double(k); };
  DimetixEmulator emu(e);
  DimetixRangefinder lrf(Driver(emu));
  lrf.StartTracking();
  int64_t last_t = 0;
  for (int k = 0; k < 20; ++k) {
    const auto r = lrf.NextTracking(std::chrono::milliseconds(500));
    ASSERT_TRUE(r) << k;
    EXPECT_NEAR(r->range_m, 2.0 + 1e-4 * k, 1e-9);
    EXPECT_GT(r->t_ns, last_t);
    last_t = r->t_ns;
  }
  lrf.StopTracking();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const int64_t replies = emu.replies();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(emu.replies(), replies);  // stopped
}

TEST(Dimetix, BadPortsAndOptionsAreNamed) {
  DimetixOptions o;
  o.serial.port = "/dev/panoptes-no-such-port";
  try {
    DimetixRangefinder lrf(o);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/panoptes-no-such-port: cannot open"), std::string::npos) << e.what();
  }
  o.serial.port = "/dev/null";  // not a tty
  EXPECT_THROW(DimetixRangefinder{o}, InputError);
  o.serial.baud = 12345;
  EXPECT_THROW(DimetixRangefinder{o}, InputError);
}

}  // namespace
}  // namespace panoptes::hw
