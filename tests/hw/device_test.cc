// The drivers behind the one Device interface, each against its emulator: measurements in the
// rig's time (the rig file's offset applied once, the lidar's device clock mapped to the host's),
// the payloads the emulators served.
#include "hw/device.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "core/io/vlp16_pcap.h"
#include "core/rig/vlp16.h"
#include "hw/emulators/dimetix_emulator.h"
#include "hw/emulators/mpu9150_emulator.h"
#include "hw/emulators/udp_replay.h"
#include "tests/common/vlp16_revolution.h"

namespace panoptes::hw {
namespace {

namespace fs = std::filesystem;

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

uint16_t FreePort() { return UdpSocket("127.0.0.1", 0).port(); }

rig::Sensor Sensor(const std::string& name, rig::SensorKind kind, int64_t offset_ns) {
  rig::Sensor s;
  s.name = name, s.kind = kind, s.time_offset_ns = offset_ns;
  return s;
}

TEST(Device, RangefinderReadingsOnTheRigClock) {
  DimetixEmulatorOptions eo;
  eo.distance_m = [](int64_t k) { return 5.0 + 0.01 * double(k); };
  DimetixEmulator emu(eo);
  DimetixOptions o;
  o.serial.port = emu.slave_path();
  o.latency_ns = 1'000'000;
  auto dev = OpenDevice(o, Sensor("range0", rig::SensorKind::kRangefinder, 7'000'000), nullptr);
  dev->Start();
  for (int k = 0; k < 5; ++k) {
    const int64_t before = RealtimeNs();
    auto m = dev->Next(std::chrono::milliseconds(500));
    ASSERT_TRUE(m);
    const auto& r = std::get<rig::RangeReading>(m->data);
    EXPECT_EQ(m->stamp.device_ns, -1);
    EXPECT_EQ(m->stamp.rig_ns, m->stamp.host_ns + 7'000'000);  // offset once; latency already out
    EXPECT_EQ(r.t_ns, m->stamp.rig_ns);
    EXPECT_GT(m->stamp.host_ns, before - 1'000'000 - 50'000'000);  // tracking at 50 Hz: within a period
    EXPECT_TRUE(r.valid);
    EXPECT_NEAR(r.range_m, 5.0, 0.5);
  }
  dev->Stop();
  EXPECT_NE(dev->Health().find("5 readings"), std::string::npos) << dev->Health();
}

TEST(Device, ImuSamplesFromTheRegisterEmulator) {
  Mpu9150EmulatorOptions eo;
  eo.now_ns = RealtimeNs;
  eo.truth = [](int64_t t) {
    rig::ImuSample s;
    s.t_ns = t;
    s.gyro = Eigen::Vector3d(0.1, -0.2, 0.3);
    s.accel = Eigen::Vector3d(0.5, -0.25, 9.81);
    return s;
  };
  Mpu9150Emulator emu(eo);
  Mpu9150Device o;
  o.bus = "emulated";
  auto dev = OpenDevice(o, Sensor("imu0", rig::SensorKind::kImu, 0), &emu);
  dev->Start();
  const size_t before_start = emu.read_times().size();  // records Start() drops
  std::vector<rig::Measurement> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (got.size() < 100 && std::chrono::steady_clock::now() < deadline)
    if (auto m = dev->Next(std::chrono::milliseconds(100))) got.push_back(std::move(*m));
  ASSERT_EQ(got.size(), 100u);
  const double gyro_lsb = M_PI / 180 / 65.5, accel_lsb = 9.80665 / 8192;  // +-500 dps, +-4 g
  for (size_t i = 0; i < got.size(); ++i) {
    const auto& s = std::get<rig::ImuSample>(got[i].data);
    EXPECT_LT((s.gyro - Eigen::Vector3d(0.1, -0.2, 0.3)).cwiseAbs().maxCoeff(), gyro_lsb);
    EXPECT_LT((s.accel - Eigen::Vector3d(0.5, -0.25, 9.81)).cwiseAbs().maxCoeff(), accel_lsb);
    EXPECT_EQ(got[i].stamp.rig_ns, s.t_ns);
    // The FIFO clock's estimate against the chip's true sample times: within a period from the
    // first read (its bound before the period is known).
    const double err = double(s.t_ns - emu.read_times()[before_start + i]);
    EXPECT_LT(std::abs(err), 5e6) << "sample " << i;
  }
  EXPECT_NE(dev->Health().find("0 FIFO overflows"), std::string::npos) << dev->Health();
}

// The lidar's device clock (a 1970 capture's hour, resolved against now) is mapped onto the
// host's: a revolution's last return is stamped within the assembler's hold (8 packets, 10.6 ms)
// and the loopback's latency before the host has it.
TEST(Device, LidarRevolutionsOnTheHostClock) {
  const std::string pcap = (fs::temp_directory_path() / ("panoptes_device_" + std::to_string(::getpid()) + ".pcap")).string();
  std::vector<rig::LidarScan> scans;
  for (int r = 0; r < 4; ++r) scans.push_back(testing::SyntheticVlp16Revolution(3600LL * 1'000'000'000 * 5 + r * 100'000'000LL));
  io::WriteVlp16Pcap(pcap, scans, 10, rig::LidarReturnMode::kStrongest);
  Vlp16UdpOptions o;
  o.device_address = "127.0.0.2";
  o.data_port = FreePort(), o.position_port = FreePort();
  auto dev = OpenDevice(o, Sensor("lidar0", rig::SensorKind::kLidar, 0), nullptr);
  UdpReplayOptions ro;
  ro.pcap = pcap;
  ro.ports = {{io::kVlp16DataPort, o.data_port}};
  UdpReplay replay(ro);
  std::vector<rig::Measurement> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (got.size() < 3 && std::chrono::steady_clock::now() < deadline)
    if (auto m = dev->Next(std::chrono::milliseconds(100))) {
      const int64_t now = RealtimeNs();
      const auto& scan = std::get<rig::LidarScan>(m->data);
      EXPECT_EQ(scan.t_ns, m->stamp.rig_ns);
      EXPECT_LE(scan.points.back().t_ns, now);
      EXPECT_GE(scan.points.back().t_ns, now - 40'000'000);
      got.push_back(std::move(*m));
    }
  ASSERT_EQ(got.size(), 3u);  // the fourth is held until the stream ends
  EXPECT_NEAR(double(got[2].stamp.rig_ns - got[1].stamp.rig_ns), 1e8, 2e6);
  replay.Wait();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the last datagrams in flight
  dev->Stop();
  const auto rest = dev->Finish();  // the end of the stream: the fourth, on the same clock
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_EQ(std::get<rig::LidarScan>(rest[0].data).points.size(), scans[3].points.size());
  EXPECT_NEAR(double(rest[0].stamp.rig_ns - got[2].stamp.rig_ns), 1e8, 2e6);
  EXPECT_NE(dev->Health().find("0 foreign"), std::string::npos) << dev->Health();
  fs::remove(pcap);
}

}  // namespace
}  // namespace panoptes::hw
