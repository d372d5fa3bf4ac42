#include "core/common/counter_rng.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

namespace panoptes {
namespace {

// Moments of 2e6 draws against N(0, 1): mean and correlation within 4 standard errors
// (1 / sqrt(n)), variance within 4 sqrt(2 / n), and the two-sided tail beyond 3 sigma at its
// 0.27 % within 4 binomial standard errors. Both generators, and both outputs of a pair.
TEST(CounterRng, NormalsHaveStandardMomentsAndTails) {
  const CounterRng rng(2019, CounterRng::StreamId("test/normal"));
  constexpr int kPairs = 1'000'000;
  const double n = 2.0 * kPairs, p3 = std::erfc(3 / std::sqrt(2.0));
  for (const bool pair : {false, true}) {
    double sum = 0, sum2 = 0, cross = 0, tail = 0;
    for (int i = 0; i < kPairs; ++i) {
      double a, b;
      if (pair) {
        rng.NormalPair(7, uint64_t(i), 0, &a, &b);
      } else {
        a = rng.Normal(7, uint64_t(i), 0);
        b = rng.Normal(7, uint64_t(i), 1);
      }
      sum += a + b;
      sum2 += a * a + b * b;
      cross += a * b;
      tail += (std::abs(a) > 3) + (std::abs(b) > 3);
    }
    EXPECT_NEAR(sum / n, 0.0, 4 / std::sqrt(n)) << pair;
    EXPECT_NEAR(sum2 / n, 1.0, 4 * std::sqrt(2 / n)) << pair;
    EXPECT_NEAR(cross / kPairs, 0.0, 4 / std::sqrt(double(kPairs))) << pair;
    EXPECT_NEAR(tail / n, p3, 4 * std::sqrt(p3 * (1 - p3) / n)) << pair;
  }
}

// A value is a pure function of its counters.
TEST(CounterRng, SameCountersSameValue) {
  const CounterRng a(5, 11), b(5, 11), c(6, 11);
  EXPECT_EQ(a.Bits(1, 2, 3), b.Bits(1, 2, 3));
  EXPECT_NE(a.Bits(1, 2, 3), c.Bits(1, 2, 3));
  EXPECT_NE(a.Bits(1, 2, 3), a.Bits(1, 2, 4));
  EXPECT_EQ(CounterRng::FromPrefix(a.Prefix(1, 2), 3), a.Bits(1, 2, 3));  // the two-step form
}


// Named streams: every (master seed, name, index) gets its own seed, deterministic, and the
// arithmetic neighbours that `seed + k` would have confused stay distinct.
TEST(CounterRng, StreamSeedsAreDistinctPerNameIndexAndTrial) {
  EXPECT_EQ(StreamSeed(2019, "imu/jig6"), StreamSeed(2019, "imu/jig6"));
  std::set<uint64_t> seen;
  const char* names[] = {"imu/tumble", "imu/jig6", "imu/turntable", "imu/allan_static", "imu/flight", "imu/device"};
  for (uint64_t master = 0; master < 50; ++master)
    for (const char* n : names)
      for (uint64_t i = 0; i < 4; ++i) seen.insert(StreamSeed(master, n, i));
  EXPECT_EQ(seen.size(), 50u * 6u * 4u);
  // The jig record of trial S no longer replays the tumble of trial S + 1.
  for (uint64_t s = 0; s < 100; ++s) EXPECT_NE(StreamSeed(s, "imu/jig6"), StreamSeed(s + 1, "imu/tumble"));
  // Seeds are well mixed: one bit of the master seed flips about half of the output bits.
  double flipped = 0;
  for (uint64_t s = 0; s < 1000; ++s) flipped += __builtin_popcountll(StreamSeed(s, "x") ^ StreamSeed(s ^ 1, "x"));
  EXPECT_NEAR(flipped / 1000, 32.0, 1.0);
}

}  // namespace
}  // namespace panoptes
