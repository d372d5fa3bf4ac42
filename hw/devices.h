// devices.yaml: which driver serves each of the rig file's sensors, and where it is (docs/
// formats.md). Read strictly: an unknown key, driver or value is an InputError naming the file
// and the device; `panoptes emulate` writes one for its emulated devices, `record` and `live`
// read it.
//   format_version: 1
//   devices:
//     cam0_vis: {driver: aravis, id: 127.0.0.2, pixel_format: Mono8, exposure_us: 5000}
//     cam2_lwir: {driver: v4l2, device: /dev/video0, pixel_format: Y16, width: 640, height: 512}
//     imu0:     {driver: mpu9150, bus: /dev/i2c-1, address: 0x68, sample_rate_hz: 200}
//     range0:   {driver: dimetix, port: /dev/ttyUSB0, baud: 19200}
//     lidar0:   {driver: vlp16, bind: 192.168.1.100, device: 192.168.1.201, port: 2368}
#pragma once

#include <map>
#include <set>
#include <string>
#include <variant>

#include "core/rig/rig.h"
#include "hw/camera/aravis_camera.h"
#include "hw/camera/v4l2_camera.h"
#include "hw/imu/mpu9150.h"
#include "hw/lidar/vlp16_udp.h"
#include "hw/rangefinder/dimetix.h"

namespace panoptes::hw {

struct Mpu9150Device {
  std::string bus;  // /dev/i2c-N, or "emulated": no kernel i2c device can be made without one,
                    // so `emulate` has the recorder run the register-level emulator in-process
  Mpu9150Options options;
  // bus "emulated" only: the IMU record (EuRoC data.csv) the emulator's truth interpolates, and
  // the realtime clock's lead on that record's times (realtime = record time + offset).
  std::string emulated_imu_csv;
  int64_t emulated_offset_ns = 0;
};

using DeviceOptions = std::variant<AravisCameraOptions, Mpu9150Device, DimetixOptions, Vlp16UdpOptions, V4l2CameraOptions>;

struct Devices {
  std::map<std::string, DeviceOptions> by_sensor;  // the rig file's sensor name -> its driver
  // Optional, per sensor (`sensor_yaml:`): the EuRoC sensor.yaml that describes it (a datasheet's
  // noise densities, range sigma, model) and that `record` writes for it.
  std::map<std::string, std::string> sensor_yaml;
  // Sensors whose own timestamps are already on the host's realtime clock (`clock: host`: a
  // PTP- or GPS-disciplined device, or an emulated one on this host); the others (`clock:
  // model`, the default) are mapped through their rig::ClockSync.
  std::set<std::string> host_clock;
};

// The driver's name in devices.yaml ("aravis", "mpu9150", "dimetix", "vlp16", "v4l2") and the kind of
// sensor it serves.
std::string DriverName(const DeviceOptions& d);
rig::SensorKind DriverKind(const DeviceOptions& d);

Devices ReadDevicesYaml(const std::string& path);
void WriteDevicesYaml(const std::string& path, const Devices& devices);
// InputError(source) unless every device names a sensor of the rig of its driver's kind.
void CheckDevicesAgainstRig(const Devices& devices, const rig::Rig& rig, const std::string& source);

}  // namespace panoptes::hw
