// Every driver behind one interface (issue 19's seam, the drivers' side of rig::MeasurementSource):
// a device streams measurements, each stamped with its device time, the host's receive time and
// the rig time — the device time mapped to the host's clock by the sensor's rig::ClockSync where
// the device has a clock (cameras, the lidar), else the host time the driver gave (the MPU's FIFO
// estimate, the rangefinder's receive time less its latency), plus the rig file's time_offset_ns,
// applied here and nowhere downstream.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/rig/clock.h"
#include "core/rig/rig.h"
#include "core/rig/source.h"
#include "hw/devices.h"
#include "hw/i2c/i2c_bus.h"

namespace panoptes::hw {

class Device {
 public:
  virtual ~Device() = default;
  const std::string& sensor() const { return sensor_; }
  virtual void Start() = 0;  // acquisition, tracking, the FIFO
  // The next measurement within `timeout`; nullopt when none came in it.
  virtual std::optional<rig::Measurement> Next(std::chrono::milliseconds timeout) = 0;
  virtual void Stop() = 0;
  // After Stop(): what the driver still holds (a lidar's revolution in progress), stamped.
  virtual std::vector<rig::Measurement> Finish() { return {}; }
  // One line of the driver's counts (drops, errors, foreign packets) and its clock model.
  virtual std::string Health() const = 0;
  // The device's timestamps are on the host's realtime clock already (devices.yaml `clock: host`).
  void UseHostClock() { host_clock_ = true; }

 protected:
  Device(std::string sensor, int64_t time_offset_ns) : sensor_(std::move(sensor)), offset_ns_(time_offset_ns) {}
  // A measurement with a device clock: the pair feeds the clock model, the rig time is mapped
  // (or taken as it is, with a host clock: UseHostClock()).
  rig::Stamp FromDevice(int64_t device_ns, int64_t host_ns);
  // One with host time only.
  rig::Stamp FromHost(int64_t host_ns) const { return {-1, host_ns, host_ns + offset_ns_}; }
  std::string ClockHealth() const;

 private:
  bool host_clock_ = false;
  std::string sensor_;
  int64_t offset_ns_;
  rig::ClockSync clock_;
};

// Opens the device (InputError naming the sensor and the device on failure). `bus`: the MPU's
// bus where it is not a Linux i2c-dev (the emulator in tests and `emulate`); it must outlive
// the device.
std::unique_ptr<Device> OpenDevice(const DeviceOptions& options, const rig::Sensor& sensor, I2cBus* bus = nullptr);
// Every device of devices.yaml (a sensor's `clock: host` applied), in sensor-name order.
std::vector<std::unique_ptr<Device>> OpenDevices(const Devices& devices, const rig::Rig& rig, const std::string& source);

}  // namespace panoptes::hw
