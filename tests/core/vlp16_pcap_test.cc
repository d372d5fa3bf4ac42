// The VLP-16 packet codec (issue 8) and revolution assembler (issue 19): a revolution on the
// firing grid through packets and a PCAP file and back — every point within the format's
// resolution (2 mm range, 0.01 deg azimuth), its ring and its firing time to the microsecond;
// the packet layout of the manual; a real sensor's capture (product byte 0x21); revolutions cut
// at a configured azimuth; reordered and duplicated packets; a free-running device clock across
// the hour; position packets; corrupted captures refused naming the record, random payloads
// counted as foreign, never a crash.
#include "core/io/vlp16_pcap.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/io/pcap.h"
#include "core/rig/vlp16.h"
#include "tests/common/vlp16_revolution.h"

namespace panoptes::io {
namespace {

namespace fs = std::filesystem;


rig::LidarScan Revolution(int64_t t0_ns) { return testing::SyntheticVlp16Revolution(t0_ns); }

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

std::vector<rig::LidarScan> FeedAll(Vlp16Assembler& a, const std::vector<std::pair<int64_t, Vlp16Packet>>& packets) {
  std::vector<rig::LidarScan> out;
  for (const auto& [host, p] : packets) EXPECT_TRUE(a.Feed(p.data(), p.size(), host, out));
  a.Finish(out);
  return out;
}

// Packets of revolutions starting at t0 + k x 100 ms (10 Hz), received `latency` after their time.
std::vector<std::pair<int64_t, Vlp16Packet>> Stream(int64_t t0, int revolutions, int64_t latency = 500'000) {
  std::vector<std::pair<int64_t, Vlp16Packet>> out;
  for (int r = 0; r < revolutions; ++r) {
    const int64_t t = t0 + r * 100'000'000LL;
    const auto packets = EncodeVlp16Packets(Revolution(t), 10, rig::LidarReturnMode::kStrongest);
    for (size_t i = 0; i < packets.size(); ++i)
      out.emplace_back(Vlp16PacketTimeNs(t, int(i), rig::LidarReturnMode::kStrongest) + latency, packets[i]);
  }
  return out;
}

double AzimuthDeg(const rig::LidarPoint& p) {
  const double a = std::atan2(double(p.xyz.x()), double(p.xyz.y())) * 180 / M_PI;
  return a < 0 ? a + 360 : a;
}

// The real capture: every return decoded with VLP-16 timing although its product byte is the
// HDL-32E's (warned once); the first return as an independent decoder of the manual reads it;
// cut at 0 deg into the part before and the part after the crossing.
TEST(Vlp16Pcap, RealCaptureWithAnotherProductByte) {
  Vlp16Stats stats;
  const auto scans = ReadVlp16Pcap(std::string(PANOPTES_TEST_DATA_DIR) + "/vlp16-real/vlp16_capture.pcap", "lidar0", &stats);
  EXPECT_EQ(stats.packets, 84);
  EXPECT_EQ(stats.other_product, 84);
  ASSERT_EQ(stats.warnings.size(), 1u);
  EXPECT_NE(stats.warnings[0].find("0x21"), std::string::npos);
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0].points.size() + scans[1].points.size(), 19579u);
  const auto& first = scans[0].points[0];
  EXPECT_LT((first.xyz - Eigen::Vector3f(-3.0347f, -1.0836f, -0.8634f)).norm(), 1e-3);
  EXPECT_EQ(first.intensity, 44);
  EXPECT_EQ(first.ring, 0);
  // Part one spans 250.35..360 deg, part two starts at the crossing; times never go back.
  for (const auto& p : scans[0].points) EXPECT_GE(AzimuthDeg(p), 250.3);
  EXPECT_LT(AzimuthDeg(scans[1].points[0]), 1.0);
  int64_t last = 0;
  for (const auto& s : scans)
    for (const auto& p : s.points) {
      ASSERT_GE(p.t_ns, last);
      last = p.t_ns;
    }
  // 110 deg at 10 Hz is about 30 ms.
  EXPECT_NEAR(double(scans[1].t_ns - scans[0].t_ns), (360 - 250.35) / 3600 * 1e9, 1.5e6);
}

TEST(Vlp16Assembler, CutsAtTheConfiguredAzimuth) {
  Vlp16AssemblerOptions o;
  o.cut_azimuth_deg = 90;
  Vlp16Assembler a(o);
  const auto scans = FeedAll(a, Stream(2 * kHour + 1'000'000, 3));
  ASSERT_EQ(scans.size(), 4u);  // 0..90, three from 90 to 90, the rest
  size_t total = 0;
  for (const auto& s : scans) total += s.points.size();
  EXPECT_EQ(total, 3 * Revolution(0).points.size());
  for (size_t k = 1; k + 1 < scans.size(); ++k) {
    EXPECT_NEAR(AzimuthDeg(scans[k].points.front()), 90, 0.5);
    EXPECT_NEAR(AzimuthDeg(scans[k].points.back()), 90, 0.5);
    EXPECT_NEAR(double(scans[k].points.back().t_ns - scans[k].points.front().t_ns), 1e8, 2e5);
  }
}

// Reordered pairs and duplicates (UDP gives both) come out as the clean stream does.
TEST(Vlp16Assembler, ReorderedAndDuplicatedPacketsAreRepaired) {
  const auto clean = Stream(kHour + 3'000'000, 2);
  auto messy = clean;
  for (size_t i = 0; i + 1 < messy.size(); i += 7) std::swap(messy[i], messy[i + 1]);
  int dups = 0;
  for (size_t i = 3; i < messy.size(); i += 10, ++dups) messy.insert(messy.begin() + long(i), messy[i - 1]);
  Vlp16Assembler ref, a;
  const auto want = FeedAll(ref, clean), got = FeedAll(a, messy);
  EXPECT_EQ(a.stats().duplicates, dups);
  EXPECT_EQ(a.stats().late, 0);
  EXPECT_EQ(a.stats().packets, ref.stats().packets);
  ASSERT_EQ(got.size(), want.size());
  for (size_t k = 0; k < got.size(); ++k) {
    ASSERT_EQ(got[k].points.size(), want[k].points.size());
    EXPECT_EQ(got[k].t_ns, want[k].t_ns);
    for (size_t i = 0; i < got[k].points.size(); ++i) ASSERT_EQ(got[k].points[i].t_ns, want[k].points[i].t_ns);
  }
}

// A sensor without GPS counts from the top of its own hour, 25 minutes off the host's: the
// device time stays continuous across its hour (no 1 h jump) and equals the packets' own.
TEST(Vlp16Assembler, FreeRunningClockIsContinuousAcrossTheHour) {
  const int64_t t0 = 9 * kHour - 150'000'000;  // the device's hour turns in revolution 2
  auto stream = Stream(t0, 4, 25 * 60'000'000'000LL + 700'000);
  std::mt19937_64 g(5);
  for (auto& [host, p] : stream) host += int64_t(g() % 400'000);  // receive jitter
  Vlp16Assembler a;
  const auto scans = FeedAll(a, stream);
  size_t n = 0;
  int64_t last = 0;
  for (const auto& s : scans)
    for (const auto& p : s.points) {
      ASSERT_GT(p.t_ns, last);
      last = p.t_ns;
      ++n;
    }
  EXPECT_EQ(n, 4 * Revolution(0).points.size());
  EXPECT_EQ(scans.front().t_ns, t0 - t0 % 1000);
  EXPECT_NEAR(double(last - scans.front().t_ns), 4e8, 1e6);
}

TEST(Vlp16Assembler, HourResolvedAgainstTheReceiveTime) {
  // Stamped 2 ms before the hour, received 1 ms after: the previous hour; and the reverse.
  EXPECT_EQ(ResolveVlp16Hour(3600u * 1000000u - 2000, 4 * kHour + 1'000'000), 3 * kHour);
  EXPECT_EQ(ResolveVlp16Hour(1000, 4 * kHour - 1'000'000), 4 * kHour);
  EXPECT_EQ(ResolveVlp16Hour(1800u * 1000000u, 4 * kHour + 1'000'000), 4 * kHour);
}

TEST(Vlp16Position, RealPacketsAndAGprmcSentence) {
  PcapUdpReader r(std::string(PANOPTES_TEST_DATA_DIR) + "/vlp16-real/vlp16_capture.pcap");
  int positions = 0;
  while (auto d = r.Next()) {
    if (d->dst_port != kVlp16PositionPort) continue;
    const auto p = DecodeVlp16Position(d->payload.data(), d->payload.size());
    ASSERT_TRUE(p);
    EXPECT_EQ(p->pps_status, 0);
    EXPECT_TRUE(p->nmea.empty());
    EXPECT_FALSE(p->gprmc_utc_ns);
    EXPECT_NEAR(p->past_hour_us, 332.92e6, 0.2e6);  // the data packets' hour
    ++positions;
  }
  EXPECT_EQ(positions, 16);
  std::array<uint8_t, kVlp16PositionBytes> b{};
  const std::string body = "GPRMC,123519.50,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W";
  uint8_t sum = 0;
  for (char c : body) sum ^= uint8_t(c);
  char cs[4];
  std::snprintf(cs, sizeof cs, "%02X", sum);
  const std::string sentence = "$" + body + "*" + cs + "\r\n";
  std::memcpy(b.data() + 206, sentence.data(), sentence.size());
  b[202] = 2;
  auto p = DecodeVlp16Position(b.data(), b.size());
  ASSERT_TRUE(p && p->gprmc_utc_ns);
  EXPECT_EQ(p->pps_status, 2);
  EXPECT_EQ(*p->gprmc_utc_ns, 764426119'500'000'000LL);  // 1994-03-23 12:35:19.5 UTC
  b[207] = 'X';  // checksum no longer matches
  EXPECT_FALSE(DecodeVlp16Position(b.data(), b.size())->gprmc_utc_ns);
  // Untrusted bytes, each with a valid checksum: an exponent in the seconds gives the decimal
  // digits before it only; a byte above 0x7F in the time, or a checksum that is not hex, gives none.
  auto sentence_of = [](const std::string& body, bool hex_checksum = true) {
    uint8_t x = 0;
    for (char c : body) x ^= uint8_t(c);
    char cs[4];
    std::snprintf(cs, sizeof cs, "%02X", x);
    return "$" + body + "*" + (hex_checksum ? std::string(cs) : std::string("zz"));
  };
  auto utc_of = [&](const std::string& sentence) {
    b.fill(0);
    std::memcpy(b.data() + 206, sentence.data(), sentence.size());
    const auto q = DecodeVlp16Position(b.data(), b.size());
    EXPECT_TRUE(q);
    return q ? q->gprmc_utc_ns : std::nullopt;
  };
  EXPECT_EQ(utc_of(sentence_of("GPRMC,123519.5e300,A,1,N,1,E,0,0,230394,0,W")), 764426119'500'000'000LL);
  EXPECT_FALSE(utc_of(sentence_of("GPRMC,12\xb9" "19,A,1,N,1,E,0,0,230394,0,W")));
  EXPECT_FALSE(utc_of(sentence_of("GPRMC,123519.50,A,1,N,1,E,0,0,230394,0,W", false)));
  std::string why;
  EXPECT_FALSE(DecodeVlp16Position(b.data(), 100, &why));
  EXPECT_NE(why.find("512"), std::string::npos);
}

// Random, truncated, oversized and bit-flipped payloads: counted as foreign or decoded, never a
// crash; the assembler goes on with the clean packets after them.
TEST(Vlp16Assembler, FuzzedPayloadsAreForeign) {
  const auto clean = Stream(kHour, 1);
  std::mt19937_64 g(17);
  Vlp16Assembler a;
  std::vector<rig::LidarScan> out;
  int64_t foreign = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> b;
    if (trial % 3 == 0) {
      b.resize(g() % 3000);
      for (auto& x : b) x = uint8_t(g());
    } else {
      const auto& p = clean[g() % clean.size()].second;
      b.assign(p.begin(), p.end());
      for (int i = 0; i < 1 + int(g() % 8); ++i) b[g() % b.size()] = uint8_t(g());
      if (trial % 3 == 1) b.resize(g() % 1500);
    }
    if (!Vlp16PacketProblem(b.data(), b.size()).empty()) ++foreign;
    a.Feed(b.data(), b.size(), kHour + int64_t(g() % 1'000'000'000), out);
  }
  EXPECT_EQ(a.stats().foreign, foreign);
  EXPECT_GT(foreign, 600);
  EXPECT_FALSE(a.stats().last_foreign.empty());
}

}  // namespace
}  // namespace panoptes::io
