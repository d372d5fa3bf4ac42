// A small dataset served by RigEmulator and read back through hw::OpenDevice from the Devices it
// writes into devices.yaml: every frame bit-identical to the source frame at its time (within a
// frame period of the time map), Mono8 and Mono16; ranges (no_return ones as module errors) the
// source's; the lidar's revolutions the capture's; IMU samples within a few LSB of the record
// interpolated at their time. The cameras need 127.0.0.2 and .3 on lo: the ctest
// hw_rig_emulator_netns runs this in a network namespace that has them (and requires them).
#include "hw/emulators/rig_emulator.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/io/vlp16_pcap.h"
#include "core/rig/vlp16.h"
#include "hw/device.h"
#include "tests/common/vlp16_revolution.h"

namespace panoptes::hw {
namespace {

namespace fs = std::filesystem;
constexpr int64_t kT0 = 1'700'000'000'000'000'000;  // the record's clock (any epoch)
constexpr int64_t kFramePeriod = 50'000'000, kImuPeriod = 5'000'000;
constexpr int kFrames = 30, kImuSamples = 300;

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

cv::Mat Frame(int cam, int k) {
  cv::Mat m(48, 64, cam == 0 ? CV_8UC1 : CV_16UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x)
      if (cam == 0) m.at<uint8_t>(y, x) = uint8_t(x * 3 + y * 5 + k * 11);
      else m.at<uint16_t>(y, x) = uint16_t((x * 7 + y * 13 + k * 97) * 31);
  return m;
}

rig::ImuSample ImuTruth(int64_t t) {
  const double s = double(t - kT0) * 1e-9, w = 2 * M_PI * 0.2;
  rig::ImuSample x;
  x.t_ns = t;
  x.gyro = Eigen::Vector3d(0.05 + 0.1 * std::sin(w * s), -0.1 * std::cos(w * s), 0.02);
  x.accel = Eigen::Vector3d(0.5 * std::sin(w * s), 0.3, 9.7 + 0.2 * std::cos(w * s));
  return x;
}

double Range(int k) { return double(25'000 + 37 * k) * 1e-4; }  // whole 0.1 mm
bool NoReturn(int k) { return k % 7 == 3; }


io::SensorYaml Info(io::SensorType type, double rate_hz) {
  io::SensorYaml s;
  s.type = type, s.rate_hz = rate_hz;
  if (type == io::SensorType::kCamera) s.width = 64, s.height = 48, s.band = "vis";
  if (type == io::SensorType::kLidar) s.model = "VLP-16";
  if (type == io::SensorType::kLidar || type == io::SensorType::kRangefinder) s.range_sigma_m = 0.002;
  return s;
}

// The dataset: one flight sequence, 1.5 s of every sensor. Returns the lidar's revolutions as
// the capture decodes them.
std::vector<rig::LidarScan> WriteDataset(const std::string& dir) {
  io::DatasetDescription d;
  d.reference = "cam0";
  io::DatasetWriter w(dir, d);
  w.AddSequence({"seq", io::SequenceKind::kFlight, ""});
  for (const char* cam : {"cam0", "cam1"}) w.AddSensor("seq", cam, Info(io::SensorType::kCamera, 20));
  w.AddSensor("seq", "imu0", Info(io::SensorType::kImu, 200));
  w.AddSensor("seq", "range0", Info(io::SensorType::kRangefinder, 20));
  w.AddSensor("seq", "lidar0", Info(io::SensorType::kLidar, 10));
  for (int k = 0; k < kFrames; ++k)
    for (int cam = 0; cam < 2; ++cam) w.Write("seq", rig::ImageFrame{kT0 + k * kFramePeriod, "cam" + std::to_string(cam), Frame(cam, k), {}});
  std::vector<rig::ImuSample> imu;
  for (int k = 0; k < kImuSamples; ++k) imu.push_back(ImuTruth(kT0 + k * kImuPeriod));
  w.Write("seq", "imu0", imu);
  for (int k = 0; k < kFrames; ++k) w.Write("seq", rig::RangeReading{kT0 + k * kFramePeriod, "range0", NoReturn(k) ? 0 : Range(k), !NoReturn(k)});
  std::vector<rig::LidarScan> revolutions;
  for (int r = 0; r < 3; ++r) revolutions.push_back(testing::SyntheticVlp16Revolution(kT0 + 400'000'000 + r * 100'000'000LL));
  const std::string pcap = (fs::path(w.SensorDir("seq", "lidar0")) / "capture.pcap").string();
  io::WriteVlp16Pcap(pcap, revolutions, 10, rig::LidarReturnMode::kStrongest);
  auto decoded = io::ReadVlp16Pcap(pcap);
  for (const auto& s : decoded) w.Write("seq", s);
  // A colour camera (BGR PNGs): refused.
  w.AddSequence({"colour", io::SequenceKind::kIntrinsics, ""});
  w.AddSensor("colour", "cam0", Info(io::SensorType::kCamera, 20));
  for (int k = 0; k < 3; ++k) w.Write("colour", rig::ImageFrame{kT0 + k * kFramePeriod, "cam0", cv::Mat(48, 64, CV_8UC3, cv::Scalar(k, 2, 3)), {}});
  w.Finish();
  return decoded;
}

// Every measurement the device gives until `until` (realtime), at most `max`.
std::vector<rig::Measurement> Collect(Device& dev, int64_t until, size_t max) {
  std::vector<rig::Measurement> out;
  dev.Start();
  while (RealtimeNs() < until && out.size() < max)
    if (auto m = dev.Next(std::chrono::milliseconds(50))) out.push_back(std::move(*m));
  dev.Stop();
  for (auto& m : dev.Finish()) out.push_back(std::move(m));  // a lidar's last revolution
  return out;
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

// Each frame is stamped with its tick, and shows the source frame of that time, or nothing
// (zeros) before the first and after the last; every source frame is shown, or counted by the
// emulator as skipped (its timer woke a period late on a busy host).
void CheckFrames(const RigEmulator& emu, int cam, const std::vector<rig::Measurement>& got, const std::string& health) {
  ASSERT_GE(got.size(), size_t(kFrames) / 2) << "cam" << cam;
  std::set<int64_t> seen;
  for (const auto& m : got) {
    const auto& f = std::get<rig::ImageFrame>(m.data);
    const int64_t s = emu.ToSource(f.meta.device_t_ns);
    const int64_t k = int64_t(std::floor(double(s - kT0) / double(kFramePeriod) + 0.5));
    if (k < 0 || k >= kFrames) {
      EXPECT_EQ(cv::countNonZero(f.image.reshape(1)), 0) << "cam" << cam << " frame at source time " << s - kT0 << " ns is not blank";
      continue;
    }
    EXPECT_TRUE(Identical(f.image, Frame(cam, int(k)))) << "cam" << cam << " frame at source time " << s - kT0 << " ns is not frame " << k;
    seen.insert(k);
  }
  const int64_t skipped = emu.SkippedFrames().at("cam" + std::to_string(cam));
  std::string missing;
  for (int k = 0; k < kFrames; ++k)
    if (!seen.count(k)) missing += " " + std::to_string(k);
  EXPECT_GE(int64_t(seen.size()) + skipped, kFrames - 1) << "cam" << cam << ": frames of the record neither shown nor counted as skipped:"
                                                         << missing << " (" << skipped << " skipped; driver: " << health << ")";
}

void CheckRanges(const RigEmulator& emu, const std::vector<rig::Measurement>& got) {
  ASSERT_GE(got.size(), size_t(kFrames) / 2);
  int no_returns = 0;
  for (const auto& m : got) {
    const auto& r = std::get<rig::RangeReading>(m.data);
    const int64_t s = emu.ToSource(m.stamp.host_ns);
    bool match = false;  // a source reading nearest some moment within 5 ms before the receipt
    for (int k = 0; k < kFrames; ++k) {
      const int64_t t = kT0 + k * kFramePeriod;
      const bool near = (k == 0 && s < t) || (k == kFrames - 1 && s > t) || std::abs(t - s) <= kFramePeriod / 2 + 5'000'000;
      if (near && r.valid == !NoReturn(k) && (!r.valid || std::abs(r.range_m - Range(k)) < 1e-9)) match = true;
    }
    EXPECT_TRUE(match) << "reading " << r.range_m << " (valid " << r.valid << ") at source time " << s - kT0;
    no_returns += !r.valid;
  }
  EXPECT_GE(no_returns, 2);
}

void CheckImu(const RigEmulator& emu, const Mpu9150Device& d, const std::vector<rig::Measurement>& got) {
  ASSERT_GE(got.size(), size_t(kImuSamples) / 2);
  const double gyro_lsb = d.options.gyro_fs_dps * M_PI / 180 / 32768, accel_lsb = d.options.accel_fs_g * 9.80665 / 32768;
  int checked = 0;
  for (const auto& m : got) {
    const int64_t s = emu.ToSource(m.stamp.host_ns);
    if (s < kT0 + 10'000'000 || s > kT0 + (kImuSamples - 2) * kImuPeriod) continue;  // held at the ends
    const auto& x = std::get<rig::ImuSample>(m.data);
    // Truth over +-3 ms (the host stamp's error) bounds the sample, give or take 3 LSB.
    for (int i = 0; i < 3; ++i) {
      const double g0 = ImuTruth(s - 3'000'000).gyro[i], g1 = ImuTruth(s + 3'000'000).gyro[i];
      const double a0 = ImuTruth(s - 3'000'000).accel[i], a1 = ImuTruth(s + 3'000'000).accel[i];
      EXPECT_GE(x.gyro[i], std::min(g0, g1) - 3 * gyro_lsb) << "axis " << i << " at " << s - kT0;
      EXPECT_LE(x.gyro[i], std::max(g0, g1) + 3 * gyro_lsb) << "axis " << i << " at " << s - kT0;
      EXPECT_GE(x.accel[i], std::min(a0, a1) - 3 * accel_lsb) << "axis " << i << " at " << s - kT0;
      EXPECT_LE(x.accel[i], std::max(a0, a1) + 3 * accel_lsb) << "axis " << i << " at " << s - kT0;
    }
    ++checked;
  }
  EXPECT_GE(checked, kImuSamples / 2);
}

void CheckLidar(const std::vector<rig::LidarScan>& want, const std::vector<rig::Measurement>& got) {
  // The last revolution comes with Finish() at the end of the stream: all three.
  ASSERT_EQ(got.size(), want.size());
  for (size_t k = 0; k < got.size(); ++k) EXPECT_EQ(std::get<rig::LidarScan>(got[k].data).points.size(), want[k].points.size()) << k;
}

TEST(RigEmulator, ServesADatasetAsLiveDevices) {
  const std::string dir = (fs::temp_directory_path() / ("panoptes_rig_emulator_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  const auto revolutions = WriteDataset(dir);
  io::DatasetReader reader(dir);
  RigEmulatorOptions o;
  o.lead = std::chrono::milliseconds(800);
  std::unique_ptr<RigEmulator> emu;
  try {
    emu = std::make_unique<RigEmulator>(reader, "seq", o);
  } catch (const InputError& e) {
    fs::remove_all(dir);
    if (std::string(e.what()).find("no network interface holds") == std::string::npos) throw;
    if (std::getenv("PANOPTES_REQUIRE_RIG_LOOPBACK")) FAIL() << "127.0.0.2/.3 are not on lo: " << e.what();
    GTEST_SKIP() << "127.0.0.2/.3 are not on lo here (hw_rig_emulator_netns runs it where they are): " << e.what();
  }
  const auto& devices = emu->devices().by_sensor;
  ASSERT_EQ(devices.size(), 5u);
  ASSERT_EQ(emu->devices().sensor_yaml.size(), 5u);  // the source's, for record to write
  for (const auto& [name, path] : emu->devices().sensor_yaml) EXPECT_TRUE(fs::exists(path)) << name << ": " << path;
  EXPECT_EQ(emu->ToRealtime(kT0), emu->offset_ns() + kT0);
  EXPECT_EQ(std::get<Mpu9150Device>(devices.at("imu0")).emulated_offset_ns, emu->offset_ns());
  const int64_t until = emu->end_realtime_ns() + 300'000'000;
  std::map<std::string, std::vector<rig::Measurement>> got;
  std::vector<std::thread> threads;
  std::vector<std::unique_ptr<Device>> opened;
  for (const auto& [name, d] : devices) {
    rig::Sensor s;
    s.name = name, s.kind = DriverKind(d);
    opened.push_back(OpenDevice(d, s));
    got[name];
  }
  for (auto& dev : opened) threads.emplace_back([&dev, &got, until] { got[dev->sensor()] = Collect(*dev, until, 2000); });
  for (auto& t : threads) t.join();
  std::map<std::string, std::string> health;
  for (const auto& dev : opened) health[dev->sensor()] = dev->Health();
  CheckFrames(*emu, 0, got["cam0"], health["cam0"]);
  CheckFrames(*emu, 1, got["cam1"], health["cam1"]);
  CheckRanges(*emu, got["range0"]);
  CheckImu(*emu, std::get<Mpu9150Device>(devices.at("imu0")), got["imu0"]);
  CheckLidar(revolutions, got["lidar0"]);
  opened.clear();
  const auto t0 = std::chrono::steady_clock::now();
  emu.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(400));
  fs::remove_all(dir);
}

TEST(RigEmulator, RefusesWhatItCannotServe) {
  const std::string dir = (fs::temp_directory_path() / ("panoptes_rig_emulator_bad_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  WriteDataset(dir);
  fs::remove(fs::path(dir) / "seq/mav0/lidar0/capture.pcap");
  io::DatasetReader reader(dir);
  // Each refused before any device starts (no loopback address needed), naming the sensor.
  auto refused = [&](const std::string& sequence, double speed, const std::string& want) {
    RigEmulatorOptions o;
    o.speed = speed;
    try {
      RigEmulator emu(reader, sequence, o);
      ADD_FAILURE() << "served " << sequence;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  };
  refused("nope", 1, "no sequence 'nope'");
  refused("seq", 1, "lidar0: no capture.pcap");
  refused("seq", 2, "imu0: the emulated IMU bus replays at the recorded pace only");
  refused("colour", 1, "cam0: 3-channel frames");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace panoptes::hw
