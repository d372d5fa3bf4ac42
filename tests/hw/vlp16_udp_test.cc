// The VLP-16 listener against captures replayed onto loopback at their recorded timing: the
// revolutions it assembles from kernel-stamped datagrams are the PCAP reader's (the same
// assembler), also with dropped, duplicated and reordered datagrams; a real sensor's capture;
// datagrams from another sender or of another shape counted, never decoded; the replay refuses
// any address outside 127.0.0.0/8.
#include "hw/lidar/vlp16_udp.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/io/pcap.h"
#include "core/io/vlp16_pcap.h"
#include "core/rig/vlp16.h"
#include "tests/common/vlp16_revolution.h"
#include "hw/emulators/udp_replay.h"

namespace panoptes::hw {
namespace {

namespace fs = std::filesystem;
constexpr int64_t kHour = 3600LL * 1'000'000'000LL;


rig::LidarScan Revolution(int64_t t0_ns) { return testing::SyntheticVlp16Revolution(t0_ns); }

std::string SyntheticCapture(int revolutions) {
  const std::string path = (fs::temp_directory_path() / ("panoptes_vlp16_udp_" + std::to_string(::getpid()) + ".pcap")).string();
  std::vector<rig::LidarScan> scans;
  for (int r = 0; r < revolutions; ++r) scans.push_back(Revolution(5 * kHour + 40'000'000 + r * 100'000'000LL));
  io::WriteVlp16Pcap(path, scans, 10, rig::LidarReturnMode::kStrongest);
  return path;
}

Vlp16UdpOptions Listener() {
  Vlp16UdpOptions o;
  o.bind_address = "127.0.0.1";
  o.device_address = "127.0.0.2";
  o.data_port = o.position_port = 0;  // free ports: tests may run side by side
  return o;
}

UdpReplayOptions Replay(const std::string& pcap, const Vlp16Udp& l) {
  UdpReplayOptions o;
  o.pcap = pcap;
  o.ports = {{io::kVlp16DataPort, l.data_port()}, {io::kVlp16PositionPort, l.position_port()}};
  return o;
}

// Everything the listener assembles while the replay runs and just after it (bounded in time).
std::vector<rig::LidarScan> Collect(Vlp16Udp& l, UdpReplay& replay) {
  std::vector<rig::LidarScan> out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!replay.done() && std::chrono::steady_clock::now() < deadline)
    if (auto s = l.NextScan(std::chrono::milliseconds(50))) out.push_back(std::move(*s));
  EXPECT_TRUE(replay.done());
  EXPECT_EQ(replay.error(), "");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the last datagrams in flight
  for (auto& s : l.Finish()) out.push_back(std::move(s));
  return out;
}

// The listener resolves the hour against now, the reader against the 1970 record times: the
// same points, all shifted by one whole number of hours.
void ExpectSameRevolutions(const std::vector<rig::LidarScan>& got, const std::vector<rig::LidarScan>& want) {
  ASSERT_EQ(got.size(), want.size());
  ASSERT_FALSE(want.empty());
  const int64_t shift = got[0].t_ns - want[0].t_ns;
  EXPECT_EQ(shift % kHour, 0);
  for (size_t k = 0; k < got.size(); ++k) {
    ASSERT_EQ(got[k].points.size(), want[k].points.size()) << "revolution " << k;
    for (size_t i = 0; i < got[k].points.size(); ++i) {
      const auto &a = got[k].points[i], &b = want[k].points[i];
      ASSERT_EQ(a.t_ns - shift, b.t_ns);
      ASSERT_EQ(a.xyz, b.xyz);
      ASSERT_EQ(a.intensity, b.intensity);
    }
  }
}

TEST(Vlp16Udp, ReplayedCaptureGivesThePcapReadersRevolutions) {
  const std::string pcap = SyntheticCapture(4);
  Vlp16Udp listener(Listener());
  UdpReplay replay(Replay(pcap, listener));
  const auto got = Collect(listener, replay);
  ExpectSameRevolutions(got, io::ReadVlp16Pcap(pcap));
  EXPECT_EQ(listener.stats().datagrams, replay.sent());
  EXPECT_EQ(listener.assembler_stats().foreign, 0);
  fs::remove(pcap);
}

// Drops, duplicates and swaps: the listener gives what the reader gives on the datagrams that
// arrived (the kept ones, in order), every duplicate counted and none decoded twice.
TEST(Vlp16Udp, DroppedDuplicatedAndReorderedDatagrams) {
  const std::string pcap = SyntheticCapture(4);
  Vlp16Udp listener(Listener());
  auto o = Replay(pcap, listener);
  o.drop = o.duplicate = o.reorder = 0.05;
  o.seed = 3;
  UdpReplay replay(o);
  const auto got = Collect(listener, replay);
  ASSERT_GT(replay.dropped().size(), 5u);
  ASSERT_GT(replay.duplicated(), 5);
  EXPECT_EQ(listener.assembler_stats().duplicates, replay.duplicated());
  EXPECT_EQ(listener.assembler_stats().late, 0);
  // The expected: the capture without the dropped records, through the same assembler.
  io::PcapUdpReader r(pcap);
  io::Vlp16Assembler a;
  std::vector<rig::LidarScan> want;
  size_t drop = 0;
  while (auto d = r.Next()) {
    if (drop < replay.dropped().size() && replay.dropped()[drop] == d->record) {
      ++drop;
      continue;
    }
    a.Feed(d->payload.data(), d->payload.size(), d->t_ns, want);
  }
  a.Finish(want);
  ExpectSameRevolutions(got, want);
  fs::remove(pcap);
}

TEST(Vlp16Udp, RealSensorsCapture) {
  Vlp16Udp listener(Listener());
  UdpReplay replay(Replay(std::string(PANOPTES_TEST_DATA_DIR) + "/vlp16-real/vlp16_capture.pcap", listener));
  const auto got = Collect(listener, replay);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].points.size() + got[1].points.size(), 19579u);
  EXPECT_EQ(listener.stats().positions, 16);
  EXPECT_EQ(listener.stats().pps_status, 0);  // no GPS: the device's own clock
  EXPECT_EQ(listener.assembler_stats().other_product, 84);
  EXPECT_EQ(listener.assembler_stats().warnings.size(), 1u);
}

// Datagrams from a third address are counted and dropped; random, truncated and oversized ones
// from the sensor's address are foreign; the listener goes on.
TEST(Vlp16Udp, ForeignSendersAndPayloads) {
  Vlp16Udp listener(Listener());
  UdpSocket intruder("127.0.0.3", 0), device("127.0.0.2", 0);
  const in_addr host = ParseIpv4("127.0.0.1", "test");
  const auto packets = io::EncodeVlp16Packets(Revolution(kHour), 10, rig::LidarReturnMode::kStrongest);
  for (int i = 0; i < 5; ++i) intruder.SendTo(packets[i].data(), packets[i].size(), host, listener.data_port());
  std::mt19937_64 g(9);
  for (size_t size : {0, 1, 100, 1205, 1207, 1500, 4000, 9000}) {
    std::vector<uint8_t> b(size);
    for (auto& x : b) x = uint8_t(g());
    device.SendTo(b.data(), b.size(), host, listener.data_port());
  }
  for (size_t i = 0; i < packets.size(); ++i) device.SendTo(packets[i].data(), packets[i].size(), host, listener.data_port());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto scans = listener.Finish();
  EXPECT_EQ(listener.stats().other_senders, 5);
  EXPECT_EQ(listener.stats().oversized, 2);  // 4000 and 9000 bytes exceed the 2048-byte buffer
  EXPECT_EQ(listener.assembler_stats().foreign, 8);
  size_t n = 0;
  for (const auto& s : scans) n += s.points.size();
  EXPECT_EQ(n, Revolution(kHour).points.size());
}

// The replay refuses the broadcast and a sensor's factory address before it opens any socket.
TEST(Vlp16Udp, NothingLeavesLoopbackAndBadOptionsAreNamed) {
  UdpReplayOptions o;
  o.pcap = std::string(PANOPTES_TEST_DATA_DIR) + "/vlp16-real/vlp16_capture.pcap";
  o.destination_address = "255.255.255.255";
  EXPECT_THROW(UdpReplay{o}, InputError);
  o.destination_address = "127.0.0.1", o.source_address = "192.168.1.201";
  EXPECT_THROW(UdpReplay{o}, InputError);
  auto l = Listener();
  l.device_address = "";
  try {
    Vlp16Udp{l};
    ADD_FAILURE() << "accepted a listener without a device address";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("device address"), std::string::npos) << e.what();
  }
  UdpSocket taken("127.0.0.1", 0);  // a port another socket holds: the bind fails, named
  l = Listener();
  l.data_port = taken.port();
  try {
    Vlp16Udp{l};
    ADD_FAILURE() << "bound a port already taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(taken.port())), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace panoptes::hw
