// Counter-based random numbers: a value is a pure function of (seed, stream, counters), so a
// result never depends on thread count, chunking or evaluation order (docs/design.md: one seeded,
// counter-based stream per sensor keyed by seed, sensor, frame, pixel/sample).
// The mixer is SplitMix64's finaliser (Steele, Lea, Flood 2014), applied as a sponge.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace panoptes {

inline uint64_t Mix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class CounterRng {
 public:
  // `seed` is the user's seed, `stream` names the sensor / purpose (e.g. a hash of "cam0/shot").
  constexpr CounterRng(uint64_t seed, uint64_t stream) : key_(seed * 0xD1B54A32D192ED03ull ^ stream) {}

  uint64_t Bits(uint64_t a, uint64_t b = 0, uint64_t c = 0) const { return FromPrefix(Prefix(a, b), c); }
  // Bits(a, b, c) in two steps, for many c under one (a, b) (the samples of one pixel):
  // FromPrefix(Prefix(a, b), c) == Bits(a, b, c).
  uint64_t Prefix(uint64_t a, uint64_t b) const { return Mix64(Mix64(key_ ^ Mix64(a)) ^ b); }
  static uint64_t FromPrefix(uint64_t prefix, uint64_t c) { return Mix64(prefix ^ c); }
  // Uniform in [0, 1), 53 random bits.
  double Uniform(uint64_t a, uint64_t b = 0, uint64_t c = 0) const {
    return double(Bits(a, b, c) >> 11) * 0x1.0p-53;
  }
  // Standard normal (Box–Muller on two counter-derived uniforms).
  double Normal(uint64_t a, uint64_t b = 0, uint64_t c = 0) const {
    const double u1 = 1.0 - Uniform(a, b, 2 * c);  // (0, 1]
    const double u2 = Uniform(a, b, 2 * c + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

  // Two independent standard normals from one Box–Muller draw (both of its outputs), for bulk
  // noise (image pixels, IMU samples), where millions are drawn: both uniforms come from one
  // 64-bit draw (32 bits each) and the transcendentals run in single precision. Its tails end at 6.7 sigma
  // (P = 2e-11); each value is within ~1e-6 of the double-precision transform of the same draw.
  void NormalPair(uint64_t a, uint64_t b, uint64_t c, double* n0, double* n1) const {
    const uint64_t bits = Bits(a, b, c);
    const float u1 = 1.0f - float(bits >> 32) * 0x1.0p-32f;  // (0, 1]
    const float u2 = float(bits & 0xFFFFFFFFu) * 0x1.0p-32f;
    const float r = std::sqrt(-2.0f * std::log(std::max(u1, 0x1.0p-32f))), phi = 6.2831853f * u2;
    *n0 = double(r * std::cos(phi));
    *n1 = double(r * std::sin(phi));
  }

  // FNV-1a hash of a name, for stream ids ("cam0/shot_noise").
  static constexpr uint64_t StreamId(std::string_view name) {
    uint64_t h = 0xCBF29CE484222325ull;
    for (char c : name) h = (h ^ uint64_t(static_cast<unsigned char>(c))) * 0x100000001B3ull;
    return h;
  }

 private:
  uint64_t key_;
};

// The seed of one named random stream of a run: a hash of (master seed, stream name, index), so
// two records, sensors or trials never share noise (docs/design.md: never `seed + k`, under which
// the jig record of seed S would replay the tumble of seed S + 1).
inline uint64_t StreamSeed(uint64_t master_seed, std::string_view stream, uint64_t index = 0) {
  return CounterRng(master_seed, CounterRng::StreamId(stream)).Bits(index, 0x5EEDull);
}

}  // namespace panoptes
