// A user's own VLP-16 capture (issue 21): `lidar info` / `lidar convert` on the real capture
// (counts against an independent decoder's reading of it, tests/data/vlp16-real/README.md), on
// the simulator's captures (the PCDs the strict reader gives, to the byte; partial revolutions at
// both ends when cut at 90 deg) and on a real-shaped one (datagrams to other ports, a foreign
// payload to 2368, a duplicate, a record cut at the snap length, a file ending inside a record).
#include "core/io/vlp16_capture.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/io/pcap.h"
#include "core/io/pcd.h"
#include "core/io/vlp16_pcap.h"
#include "tests/common/test_files.h"
#include "tests/common/vlp16_revolution.h"

namespace panoptes::io {
namespace {

namespace fs = std::filesystem;
constexpr int64_t kHour = 3600LL * 1'000'000'000LL;
const std::string kReal = std::string(PANOPTES_TEST_DATA_DIR) + "/vlp16-real/vlp16_capture.pcap";


std::string PcdBytes(const rig::LidarScan& scan) {
  const std::string path = (fs::temp_directory_path() / "panoptes_capture_ref.pcd").string();
  WritePcd(path, scan);
  return testing::FileBytes(path);
}

std::vector<UdpDatagram> Datagrams(const std::string& path) {
  PcapUdpReader r(path);
  std::vector<UdpDatagram> out;
  while (auto d = r.Next()) out.push_back(std::move(*d));
  return out;
}

TEST(Vlp16Capture, RealCaptureAsAnIndependentDecoderReadsIt) {
  const auto s = ReadVlp16Capture(kReal, {});
  EXPECT_EQ(s.records, 100);
  EXPECT_EQ(s.data_datagrams, 84);
  EXPECT_EQ(s.assembler.packets, 84);
  EXPECT_EQ(s.position_packets, 16);
  EXPECT_EQ(s.other_datagrams, 0);
  EXPECT_EQ(s.Dropped(), 0);
  ASSERT_EQ(s.products.size(), 1u);
  EXPECT_EQ(s.products.at(0x21), 84);
  ASSERT_EQ(s.return_modes.size(), 1u);
  EXPECT_EQ(s.return_modes.at(0x37), 84);
  EXPECT_EQ(s.returns, 19579);
  for (const auto& p : s.positions) EXPECT_TRUE(p.position.nmea.empty() && p.position.pps_status == 0);
  // About 400 deg from 250.35: two pieces around the 0-deg crossing, neither a whole turn.
  ASSERT_EQ(s.revolutions.size(), 2u);
  EXPECT_EQ(s.Complete(), 0);
  EXPECT_NEAR(s.revolutions[0].azimuth_start_deg, 250.35, 0.01);
  EXPECT_NEAR(s.revolutions[0].azimuth_span_deg + s.revolutions[1].azimuth_span_deg, 400, 5);
  // VLP-16 timing at 10 Hz (0.4 deg per block of 110.592 us); 84 packets 1327 us apart.
  ASSERT_TRUE(s.spin_hz);
  EXPECT_NEAR(*s.spin_hz, 10, 0.05);
  EXPECT_NEAR(double(s.last_host_ns - s.first_host_ns), 83 * 1.327e6, 2e6);
  EXPECT_TRUE(s.cut_tail.empty());
  const std::string info = FormatCaptureInfo(s);
  for (const char* want : {"0x21", "strongest", "9.99", "2 (0 complete)", "PPS status 0: 16"})
    EXPECT_NE(info.find(want), std::string::npos) << want << " in\n" << info;
}

// The simulator's captures: each revolution's PCD is the one the strict reader (and so the
// dataset, validation/rig_dataset.cc ThroughVlp16Packets) gives, byte for byte; its CSV holds the
// same numbers.
TEST(Vlp16Capture, ConvertGivesTheReadersScansToTheByte) {
  const fs::path dir = fs::temp_directory_path() / "panoptes_capture_convert";
  fs::remove_all(dir);
  const std::string pcap = (fs::temp_directory_path() / "panoptes_capture_sim.pcap").string();
  std::vector<rig::LidarScan> revolutions;
  for (int r = 0; r < 4; ++r) revolutions.push_back(testing::SyntheticVlp16Revolution(5 * kHour + 3'000'017 + r * 100'000'000LL));
  WriteVlp16Pcap(pcap, revolutions, 10, rig::LidarReturnMode::kStrongest);
  const auto want = ReadVlp16Pcap(pcap);
  ASSERT_EQ(want.size(), 4u);

  const auto s = ConvertVlp16Capture(pcap, (dir / "pcd").string(), ScanFileFormat::kPcd, {});
  ASSERT_EQ(s.revolutions.size(), 4u);
  EXPECT_EQ(s.Complete(), 4);  // each starts at 0 deg and covers 359.8
  for (size_t k = 0; k < 4; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "scan_%06zu.pcd", k);
    EXPECT_EQ(testing::FileBytes((dir / "pcd" / name).string()), PcdBytes(want[k])) << name;
    EXPECT_EQ(s.revolutions[k].points, want[k].points.size());
  }
  std::istringstream index(testing::FileBytes((dir / "pcd" / "revolutions.csv").string()));
  std::string line;
  int rows = 0;
  std::getline(index, line);
  EXPECT_EQ(line, "file,t0_ns,t1_ns,points,azimuth_start_deg,azimuth_span_deg,complete");
  while (std::getline(index, line)) {
    EXPECT_EQ(line.rfind("scan_00000" + std::to_string(rows) + ".pcd," + std::to_string(want[rows].t_ns) + ",", 0), 0u) << line;
    EXPECT_EQ(line.back(), '1');
    ++rows;
  }
  EXPECT_EQ(rows, 4);

  ConvertVlp16Capture(pcap, (dir / "csv").string(), ScanFileFormat::kCsv, {});
  std::istringstream csv(testing::FileBytes((dir / "csv" / "scan_000001.csv").string()));
  std::getline(csv, line);
  EXPECT_EQ(line, "# panoptes scan t0_ns=" + std::to_string(want[1].t_ns) + " sensor=lidar0");
  std::getline(csv, line);
  EXPECT_EQ(line, "x_m,y_m,z_m,intensity,ring,t_s");
  size_t i = 0;
  for (; std::getline(csv, line); ++i) {
    ASSERT_LT(i, want[1].points.size());
    const auto& p = want[1].points[i];
    float x, y, z, intensity;
    unsigned ring;
    double t;
    ASSERT_EQ(std::sscanf(line.c_str(), "%f,%f,%f,%f,%u,%lf", &x, &y, &z, &intensity, &ring, &t), 6) << line;
    ASSERT_EQ(Eigen::Vector3f(x, y, z), p.xyz) << line;  // %.9g gives a float back exactly
    ASSERT_EQ(intensity, p.intensity);
    ASSERT_EQ(ring, p.ring);
    ASSERT_EQ(std::llround(t * 1e9), p.t_ns - want[1].t_ns);
  }
  EXPECT_EQ(i, want[1].points.size());

  // Cut at 90 deg: 0..90 and 90..360 at the ends are partial, three whole turns between.
  Vlp16AssemblerOptions at90;
  at90.cut_azimuth_deg = 90;
  const auto cut = ReadVlp16Capture(pcap, at90);
  ASSERT_EQ(cut.revolutions.size(), 5u);
  EXPECT_FALSE(cut.revolutions.front().complete);
  EXPECT_FALSE(cut.revolutions.back().complete);
  EXPECT_EQ(cut.Complete(), 3);
  EXPECT_EQ(cut.returns, s.returns);
  EXPECT_NEAR(cut.revolutions.front().azimuth_span_deg, 90, 0.5);
  fs::remove_all(dir);
  fs::remove(pcap);
}

// The real capture as a user's tcpdump gives it: other traffic, a payload to 2368 that is not a
// data packet, a packet sent twice, one record cut at the snap length, the file ending inside
// the last record. Each is counted and the rest decoded; the dataset's strict reader refuses
// the cut file.
TEST(Vlp16Capture, RealShapedCaptureIsTakenAsItComes) {
  auto datagrams = Datagrams(kReal);
  ASSERT_EQ(datagrams.size(), 100u);
  const auto clean = ReadVlp16Capture(kReal, {});
  std::vector<size_t> data;  // indices of the data packets
  for (size_t i = 0; i < datagrams.size(); ++i)
    if (datagrams[i].dst_port == kVlp16DataPort) data.push_back(i);
  auto returns_of = [&](size_t i) {
    return int64_t(DecodeVlp16Packet(datagrams[i].payload.data(), datagrams[i].payload.size(), 0, "packet").size());
  };
  const size_t snapped = data[40], last = data.back();
  ASSERT_EQ(last, datagrams.size() - 1);  // the file's last record is a data packet

  std::vector<UdpDatagram> shaped;
  for (size_t i = 0; i < datagrams.size(); ++i) {
    shaped.push_back(datagrams[i]);
    if (i == data[10]) {
      UdpDatagram other = datagrams[i];
      other.dst_port = 2369;  // a second sensor's data on another port
      shaped.push_back(other);
      UdpDatagram dns = datagrams[i];
      dns.dst_port = 53, dns.payload.assign(60, 7);
      shaped.push_back(dns);
      UdpDatagram foreign = datagrams[i];
      foreign.payload[0] = 0;  // not a block flag: the length of a data packet, not one
      shaped.push_back(foreign);
      UdpDatagram short_one = datagrams[i];
      short_one.payload.resize(512);  // to 2368, of a position packet's length
      shaped.push_back(short_one);
    }
    if (i == data[20]) shaped.push_back(datagrams[i]);  // sent twice
  }
  const std::string path = (fs::temp_directory_path() / "panoptes_capture_shaped.pcap").string();
  {
    PcapUdpWriter w(path);
    for (const auto& d : shaped) w.Write(d);
    w.Close();
  }
  // Snap the record of `snapped` (its original length beyond what was kept) and cut the file
  // 300 bytes into the last record.
  std::string bytes = testing::FileBytes(path);
  size_t at = 24, snapped_at = 0;
  for (const auto& d : shaped) {
    if (&d - shaped.data() == long(snapped + 5)) snapped_at = at;  // five datagrams were added before it
    at += 16 + 42 + d.payload.size();
  }
  ASSERT_EQ(at, bytes.size());
  bytes[snapped_at + 12] = char(uint8_t(bytes[snapped_at + 12]) + 1);  // orig_len one more than incl_len
  bytes.resize(bytes.size() - (42 + 1206 - 300));
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;

  const auto s = ReadVlp16Capture(path, {});
  EXPECT_EQ(s.other_datagrams, 2);
  EXPECT_EQ(s.assembler.foreign, 2);
  EXPECT_EQ(s.assembler.duplicates, 1);
  EXPECT_EQ(s.snapped, 1);
  EXPECT_EQ(s.assembler.packets, 84 - 2);  // the snapped one and the cut one
  EXPECT_EQ(s.returns, clean.returns - returns_of(snapped) - returns_of(last));
  EXPECT_NE(s.cut_tail.find("record " + std::to_string(shaped.size() - 1) + ": truncated"), std::string::npos) << s.cut_tail;
  const std::string line = FormatCaptureSummaryLine(s);
  for (const char* want : {"82 data packets", "3 packets dropped (2 foreign, 1 duplicates", "2 datagrams to other ports",
                           "1 records cut at the snap length", "the file ends inside record"})
    EXPECT_NE(line.find(want), std::string::npos) << want << " in " << line;
  EXPECT_THROW(ReadVlp16Pcap(path), InputError);
  fs::remove(path);
}

TEST(Vlp16Capture, NotACaptureIsAnErrorNamingTheFile) {
  const std::string path = (fs::temp_directory_path() / "panoptes_capture_not.pcap").string();
  std::ofstream(path) << "x_m,y_m\n1,2\n";
  try {
    ReadVlp16Capture(path, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  fs::remove(path);
}

}  // namespace
}  // namespace panoptes::io
