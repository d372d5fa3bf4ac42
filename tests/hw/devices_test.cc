// devices.yaml: a written file reads back as written; every malformed entry is one InputError
// naming the file, the device and what is wrong; devices are checked against the rig's sensors.
#include "hw/devices.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/common/error.h"

namespace panoptes::hw {
namespace {

namespace fs = std::filesystem;

std::string Temp(const std::string& name, const std::string& text = "") {
  const std::string path = (fs::temp_directory_path() / ("panoptes_" + std::to_string(::getpid()) + "_" + name)).string();
  if (!text.empty()) std::ofstream(path) << text;
  return path;
}

constexpr char kExample[] = R"(format_version: 1
devices:
  cam0_vis: {driver: aravis, id: 127.0.0.2, pixel_format: Mono16, exposure_us: 5000, gain_db: 3, trigger: software}
  imu0: {driver: mpu9150, bus: /dev/i2c-1, address: 0x69, sample_rate_hz: 100, gyro_fs_dps: 1000}
  range0: {driver: dimetix, port: /dev/ttyUSB0, baud: 115200, data_bits: 8, parity: N, latency_ms: 2.5, sensor_yaml: /etc/dls-c.yaml}
  lidar0: {driver: vlp16, bind: 127.0.0.1, device: 127.0.0.5, port: 2368, cut_azimuth_deg: 90}
  cam2_lwir: {driver: v4l2, device: /dev/video2, pixel_format: Y16, width: 640, height: 512, frame_rate_hz: 30, clock: host}
)";

TEST(DevicesYaml, ReadsEveryDriverAndRoundTrips) {
  const auto d = ReadDevicesYaml(Temp("devices.yaml", kExample));
  ASSERT_EQ(d.by_sensor.size(), 5u);
  const auto& lwir = std::get<V4l2CameraOptions>(d.by_sensor.at("cam2_lwir"));
  EXPECT_EQ(lwir.device, "/dev/video2");
  EXPECT_EQ(lwir.pixel_format, "Y16");
  EXPECT_EQ(lwir.width, 640);
  EXPECT_EQ(lwir.frame_rate_hz, 30);
  EXPECT_EQ(d.host_clock, std::set<std::string>{"cam2_lwir"});
  const auto& cam = std::get<AravisCameraOptions>(d.by_sensor.at("cam0_vis"));
  EXPECT_EQ(cam.id, "127.0.0.2");
  EXPECT_EQ(cam.sensor, "cam0_vis");
  EXPECT_EQ(cam.pixel_format, "Mono16");
  EXPECT_EQ(cam.exposure_us, 5000);
  EXPECT_TRUE(cam.trigger_software);
  const auto& imu = std::get<Mpu9150Device>(d.by_sensor.at("imu0"));
  EXPECT_EQ(imu.bus, "/dev/i2c-1");
  EXPECT_EQ(imu.options.address, 0x69);
  EXPECT_EQ(imu.options.sample_rate_hz, 100);
  EXPECT_EQ(imu.options.gyro_fs_dps, 1000);
  const auto& range = std::get<DimetixOptions>(d.by_sensor.at("range0"));
  EXPECT_EQ(range.serial.baud, 115200);
  EXPECT_EQ(range.serial.parity, 'N');
  EXPECT_EQ(range.latency_ns, 2'500'000);
  EXPECT_EQ(d.sensor_yaml.at("range0"), "/etc/dls-c.yaml");
  EXPECT_EQ(d.sensor_yaml.size(), 1u);
  const auto& lidar = std::get<Vlp16UdpOptions>(d.by_sensor.at("lidar0"));
  EXPECT_EQ(lidar.device_address, "127.0.0.5");
  EXPECT_EQ(lidar.assembler.cut_azimuth_deg, 90);
  EXPECT_EQ(lidar.assembler.sensor, "lidar0");

  const std::string again = Temp("devices_again.yaml");
  WriteDevicesYaml(again, d);
  const auto e = ReadDevicesYaml(again);
  ASSERT_EQ(e.by_sensor.size(), 5u);
  EXPECT_EQ(std::get<V4l2CameraOptions>(e.by_sensor.at("cam2_lwir")).height, 512);
  EXPECT_EQ(e.host_clock, d.host_clock);
  for (const auto& [name, opt] : d.by_sensor) EXPECT_EQ(DriverName(e.by_sensor.at(name)), DriverName(opt));
  EXPECT_EQ(std::get<AravisCameraOptions>(e.by_sensor.at("cam0_vis")).gain_db, 3);
  EXPECT_EQ(std::get<Mpu9150Device>(e.by_sensor.at("imu0")).options.address, 0x69);
  EXPECT_EQ(std::get<DimetixOptions>(e.by_sensor.at("range0")).latency_ns, 2'500'000);
  EXPECT_EQ(std::get<Vlp16UdpOptions>(e.by_sensor.at("lidar0")).data_port, 2368);
  EXPECT_EQ(e.sensor_yaml, d.sensor_yaml);
}

TEST(DevicesYaml, MalformedEntriesAreNamed) {
  const std::pair<const char*, const char*> cases[] = {
      {"devices:\n  cam0: {driver: aravis, id: x}\n", "format_version"},
      {"format_version: 1\ndevices: {}\n", "devices"},
      {"format_version: 1\ndevices:\n  cam0: {driver: v4l3, id: x}\n", "v4l3"},
      {"format_version: 1\ndevices:\n  cam0: {driver: aravis}\n", "id"},
      {"format_version: 1\ndevices:\n  cam0: {driver: aravis, id: x, exposure: 5}\n", "exposure"},
      {"format_version: 1\ndevices:\n  imu0: {driver: mpu9150, bus: /dev/i2c-1, address: 0x50}\n", "address"},
      {"format_version: 1\ndevices:\n  imu0: {driver: mpu9150, bus: /dev/i2c-1, gyro_fs_dps: 300}\n", "imu0"},
      {"format_version: 1\ndevices:\n  range0: {driver: dimetix, port: /dev/ttyS0, baud: 12345}\n", "baud"},
      {"format_version: 1\ndevices:\n  lidar0: {driver: vlp16, bind: 127.0.0.1, device: localhost}\n", "localhost"},
      {"format_version: 1\ndevices:\n  lidar0: {driver: vlp16, bind: 127.0.0.1, device: 127.0.0.2, port: 70000}\n", "port"},
      {"format_version: 1\ndevices:\n  lidar0: {driver: vlp16, bind: 127.0.0.1, device: 127.0.0.2, port: [1]}\n", "port"},
      {"format_version: 1\ndevices:\n  cam0: {driver: v4l2, device: /dev/video0, pixel_format: RGB3}\n", "RGB3"},
      {"format_version: 1\ndevices:\n  cam0: {driver: v4l2, device: /dev/video0, clock: ptp}\n", "clock"},
  };
  for (const auto& [text, why] : cases) {
    const std::string path = Temp("bad_devices.yaml", text);
    try {
      ReadDevicesYaml(path);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
}

TEST(DevicesYaml, CheckedAgainstTheRig) {
  const auto d = ReadDevicesYaml(Temp("devices_rig.yaml", kExample));
  rig::Rig r;
  for (const auto& [name, kind] : std::vector<std::pair<std::string, rig::SensorKind>>{
           {"cam0_vis", rig::SensorKind::kCamera}, {"imu0", rig::SensorKind::kImu}, {"range0", rig::SensorKind::kRangefinder}, {"lidar0", rig::SensorKind::kLidar},
           {"cam2_lwir", rig::SensorKind::kCamera}}) {
    rig::Sensor s;
    s.name = name, s.kind = kind;
    r.sensors.push_back(s);
  }
  EXPECT_NO_THROW(CheckDevicesAgainstRig(d, r, "rig.yaml"));
  r.sensors[1].kind = rig::SensorKind::kLidar;
  EXPECT_THROW(CheckDevicesAgainstRig(d, r, "rig.yaml"), InputError);
  r.sensors.erase(r.sensors.begin() + 1);
  EXPECT_THROW(CheckDevicesAgainstRig(d, r, "rig.yaml"), InputError);
}

}  // namespace
}  // namespace panoptes::hw
