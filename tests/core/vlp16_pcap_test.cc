// The VLP-16 packet codec (issue 8): a revolution on the firing grid through packets and a PCAP
// file and back — every point within the format's resolution (2 mm range, 0.01 deg azimuth),
// its ring and its firing time to the microsecond; the packet layout of the manual; and
// corrupted captures refused naming the record, never a crash.
#include "core/io/vlp16_pcap.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/rig/vlp16.h"

namespace panoptes::io {
namespace {

namespace fs = std::filesystem;

// A revolution at 10 Hz of a room-like scene: ranges 2-30 m varying with azimuth and laser;
// one firing in seven returns nothing. t0 is 20 ms before the top of an hour, so the
// revolution crosses it.
rig::LidarScan Revolution(int64_t t0_ns) {
  rig::LidarScan s;
  s.t_ns = t0_ns;
  s.sensor = "lidar0";
  const int seqs = int(1e6 / (10 * rig::kVlp16CyclePeriodUs));
  for (int c = 0; c < seqs; ++c)
    for (int k = 0; k < 16; ++k) {
      if ((c * 16 + k) % 7 == 3) continue;
      const double t_us = c * rig::kVlp16CyclePeriodUs + k * rig::kVlp16FiringPeriodUs;
      const double az = 2 * M_PI * 10 * t_us * 1e-6, el = rig::kVlp16ElevationDeg[k] * M_PI / 180;
      const double r = 2 + 28 * (0.5 + 0.5 * std::sin(3 * az + k));
      rig::LidarPoint p;
      p.xyz = Eigen::Vector3f(float(r * std::cos(el) * std::sin(az)), float(r * std::cos(el) * std::cos(az)), float(r * std::sin(el)));
      p.intensity = float((c + k) % 101);
      p.ring = uint16_t(rig::Vlp16Ring(k));
      p.t_ns = t0_ns + std::llround(t_us * 1e3);
      s.points.push_back(p);
    }
  return s;
}

constexpr int64_t kHour = 3600LL * 1'000'000'000LL;

TEST(Vlp16Pcap, PacketLayoutFollowsTheManual) {
  const auto packets = EncodeVlp16Packets(Revolution(5 * kHour + 1'000'000), 10, rig::LidarReturnMode::kStrongest);
  ASSERT_EQ(packets.size(), 76u);  // 1808 sequences, 24 per packet
  const auto& p = packets[1];
  for (int b = 0; b < 12; ++b) {
    EXPECT_EQ(p[b * 100], 0xFF);
    EXPECT_EQ(p[b * 100 + 1], 0xEE);
  }
  // Block 0 of packet 1: sequence 24 at 10 Hz, 24 x 55.296 us x 3600 deg/s = 4.78 deg.
  EXPECT_EQ(p[2] | (p[3] << 8), std::lround(24 * 55.296e-6 * 3600 * 100));
  const uint32_t ts = p[1200] | (p[1201] << 8) | (p[1202] << 16) | (uint32_t(p[1203]) << 24);
  EXPECT_EQ(ts, uint32_t(1000 + std::llround(24 * 55.296)));  // us past the hour
  EXPECT_EQ(p[1204], 0x37);
  EXPECT_EQ(p[1205], 0x22);
}

TEST(Vlp16Pcap, RoundTripThroughAPcapFile) {
  const std::string path = (fs::temp_directory_path() / "panoptes_vlp16.pcap").string();
  const auto a = Revolution(7 * kHour - 20'000'000), b = Revolution(7 * kHour + 80'000'000);
  WriteVlp16Pcap(path, {a, b}, 10, rig::LidarReturnMode::kLast);
  const auto scans = ReadVlp16Pcap(path);
  ASSERT_EQ(scans.size(), 2u);
  for (int s = 0; s < 2; ++s) {
    const auto& in = s ? b : a;
    const auto& out = scans[s];
    EXPECT_EQ(out.t_ns, in.t_ns - in.t_ns % 1000);
    ASSERT_EQ(out.points.size(), in.points.size());
    for (size_t i = 0; i < in.points.size(); ++i) {
      const auto &p = in.points[i], &q = out.points[i];
      const double r = p.xyz.norm();
      ASSERT_LT((p.xyz - q.xyz).norm(), 0.0011 + r * 0.0101 * M_PI / 180) << "point " << i;  // 2 mm / 2, 0.01 deg
      EXPECT_EQ(q.ring, p.ring);
      EXPECT_EQ(q.intensity, p.intensity);
      EXPECT_LE(std::abs(q.t_ns - p.t_ns), 1000) << "point " << i;
    }
  }
}

TEST(Vlp16Pcap, CorruptPacketsAreRefusedNamingWhat) {
  auto packets = EncodeVlp16Packets(Revolution(kHour), 10, rig::LidarReturnMode::kStrongest);
  auto expect_refused = [](const Vlp16Packet& p, size_t size, const std::string& why) {
    try {
      DecodeVlp16Packet(p.data(), size, 0, "packet 9");
      ADD_FAILURE() << "accepted: " << why;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("packet 9"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  auto p = packets[3];
  expect_refused(p, 1000, "1206");
  p[500] = 0x12;  // block 5's flag
  expect_refused(p, 1206, "0xFFEE");
  p = packets[3];
  p[302] = 0xFF, p[303] = 0xFF;  // block 3's azimuth 65535
  expect_refused(p, 1206, "azimuth");
  p = packets[3];
  p[1204] = 0x40;
  expect_refused(p, 1206, "return-mode");
  p = packets[3];
  p[1205] = 0x21;
  expect_refused(p, 1206, "product");
}

// Random corruption anywhere in a capture: a clean read or an InputError, never a crash or hang.
TEST(Vlp16Pcap, FuzzedCapturesNeverCrash) {
  const std::string path = (fs::temp_directory_path() / "panoptes_vlp16_fuzz.pcap").string();
  WriteVlp16Pcap(path, {Revolution(kHour)}, 10, rig::LidarReturnMode::kStrongest);
  std::ifstream f(path, std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(f)), {});
  std::mt19937_64 g(11);
  int refused = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::string bytes = good;
    for (int i = 0; i < 1 + int(g() % 20); ++i) bytes[g() % bytes.size()] = char(g());
    if (trial % 5 == 0) bytes.resize(g() % bytes.size());
    std::ofstream(path, std::ios::binary) << bytes;
    try {
      ReadVlp16Pcap(path);
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
}

TEST(Vlp16Pcap, OffGridPointsAndExtraReturnsAreRefused) {
  auto s = Revolution(kHour);
  auto twice = s;
  twice.points.push_back(twice.points[9]);
  EXPECT_THROW(EncodeVlp16Packets(twice, 10, rig::LidarReturnMode::kStrongest), InputError);  // two returns, single mode
  twice.points.push_back(twice.points[9]);
  EXPECT_THROW(EncodeVlp16Packets(twice, 10, rig::LidarReturnMode::kDual), InputError);  // three
  s.points[5].t_ns += 700;  // between two firings
  EXPECT_THROW(EncodeVlp16Packets(s, 10, rig::LidarReturnMode::kStrongest), InputError);
}

// Dual returns (the manual's 9.3.2): 6 firing blocks per packet in (last, strongest) pairs of
// one azimuth; a firing with two returns gives both back, one with a single return gives it
// once (the repeated strongest block is not a second point).
TEST(Vlp16Pcap, DualReturnsRoundTrip) {
  auto in = Revolution(3 * kHour + 5'000'000);
  const size_t singles = in.points.size();
  for (size_t i = 0; i < singles; i += 11) {  // a nearer, weaker second return on some firings
    rig::LidarPoint p = in.points[i];
    p.xyz *= 0.5f;
    p.intensity = 7;
    in.points.push_back(p);
  }
  const auto packets = EncodeVlp16Packets(in, 10, rig::LidarReturnMode::kDual);
  ASSERT_EQ(packets.size(), 151u);  // 1808 sequences, 12 per packet
  EXPECT_EQ(packets[0][1204], 0x39);
  EXPECT_EQ(packets[0][2] | (packets[0][3] << 8), packets[0][102] | (packets[0][103] << 8));  // a pair shares its azimuth
  std::vector<rig::LidarPoint> out;
  for (size_t i = 0; i < packets.size(); ++i) {
    const auto pts = DecodeVlp16Packet(packets[i].data(), packets[i].size(), 3 * kHour, "packet");
    out.insert(out.end(), pts.begin(), pts.end());
  }
  ASSERT_EQ(out.size(), in.points.size());
  // Every input point comes back once, at its firing time, within the format's resolution.
  std::multimap<int64_t, const rig::LidarPoint*> by_time;
  for (const auto& q : out) by_time.emplace(q.t_ns, &q);
  for (const auto& p : in.points) {
    bool found = false;  // the packet's timestamp is in whole microseconds
    for (auto it = by_time.lower_bound(p.t_ns - 1000); it != by_time.end() && it->first <= p.t_ns + 1000 && !found; ++it)
      found = (it->second->xyz - p.xyz).norm() < 0.0011 + p.xyz.norm() * 0.0101 * M_PI / 180 && it->second->intensity == p.intensity;
    ASSERT_TRUE(found) << "point at " << p.t_ns << " ns, range " << p.xyz.norm();
  }
}

}  // namespace
}  // namespace panoptes::io
