// The clock model (core/rig/clock.h) against a simulated device clock: a known offset and drift,
// a receive latency of a fixed floor plus an exponential tail.
#include "core/rig/clock.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"

namespace panoptes::rig {
namespace {

// 30 Hz for 20 s; host = device + 5 s + 40 ppm * device + 200 us + Exp(mean 1 ms). The envelope
// is the floor plus the least of ~37 exponential draws per bucket (expected 1 ms / 37 = 27 us),
// so the mapped time is the truth plus the floor to within 100 us, and the drift is found to
// about the envelope's scatter over the span (27 us / 20 s ~ 1.4 ppm).
// Offsets of 5 s and of a realtime host against a boot-time device clock (1.7e18 ns: where a
// double's step is 256 ns, so the fit must work relative to the first pair).
class ClockSyncOffsets : public ::testing::TestWithParam<int64_t> {};
INSTANTIATE_TEST_SUITE_P(Offsets, ClockSyncOffsets, ::testing::Values(int64_t{5'000'000'000}, int64_t{1'700'000'000'000'000'000}));

TEST_P(ClockSyncOffsets, FindsOffsetAndDriftFromTheLatencyEnvelope) {
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> tail(1.0 / 1e6);  // ns
  const int64_t kOffset = GetParam();
  constexpr int64_t kFloor = 200'000;
  constexpr double kDrift = 40e-6;
  auto true_host = [&](int64_t d) { return d + kOffset + int64_t(std::llround(kDrift * double(d))); };
  ClockSync sync;
  int64_t device = 1'000'000'000;
  for (int k = 0; k < 600; ++k, device += 33'333'333) sync.Add(device, true_host(device) + kFloor + int64_t(tail(rng)));
  ASSERT_TRUE(sync.Ready());
  EXPECT_NEAR(sync.drift_ppm(), 40, 3);
  for (int64_t d : {device - 15'000'000'000, device - 33'333'333, device + 1'000'000'000})
    EXPECT_NEAR(double(sync.ToHost(d) - true_host(d)), double(kFloor), 100'000) << d;
  EXPECT_GT(sync.residual_ns(), 0);
  EXPECT_LT(sync.residual_ns(), 100'000);
}

TEST(ClockSync, OnePairGivesAnOffsetOnly) {
  ClockSync sync;
  sync.Add(100, 1'000'100);
  EXPECT_FALSE(sync.Ready());
  EXPECT_EQ(sync.ToHost(200), 1'000'200);
}

// A device clock that resets, or stamps in another unit, is refused with a reason.
TEST(ClockSync, RefusesAClockResetAndAnImpossibleDrift) {
  ClockSync sync;
  sync.Add(2'000'000'000, 5'000'000'000);
  EXPECT_THROW(sync.Add(1'000'000'000, 5'100'000'000), InputError);
  // A pair the drift check refuses is not kept: the model is as before and the next good pair fits.
  sync.Add(4'000'000'000, 7'000'000'000);
  const int64_t before = sync.ToHost(5'000'000'000);
  EXPECT_THROW(sync.Add(6'000'000'000, 60'000'000'000), InputError);
  EXPECT_EQ(sync.ToHost(5'000'000'000), before);
  EXPECT_EQ(sync.pairs(), 2u);
  sync.Add(6'000'000'000, 9'000'000'000);
  EXPECT_EQ(sync.ToHost(7'000'000'000), 10'000'000'000);
  ClockSync us;  // microseconds taken for nanoseconds: the host advances 1000 times faster
  us.Add(1'000'000, 0);
  try {
    us.Add(3'000'000'000, 3'000'000'000'000);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ppm"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ClockSync(ClockSyncOptions{0, 16, 1, 500}), InputError);
}

}  // namespace
}  // namespace panoptes::rig
