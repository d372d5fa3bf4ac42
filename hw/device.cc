#include "hw/device.h"

#include <algorithm>
#include <deque>
#include <sstream>
#include <thread>

#include "core/common/error.h"
#include "core/io/columns.h"
#include "hw/emulators/mpu9150_emulator.h"

namespace panoptes::hw {

rig::Stamp Device::FromDevice(int64_t device_ns, int64_t host_ns) {
  if (host_clock_) return {device_ns, host_ns, device_ns + offset_ns_};
  clock_.Add(device_ns, host_ns);
  return {device_ns, host_ns, clock_.ToHost(device_ns) + offset_ns_};
}

std::string Device::ClockHealth() const {
  std::ostringstream s;
  s.precision(3);
  if (host_clock_) return "clock: the device's, on the host's";
  if (clock_.pairs() == 0) return "clock: host time";
  s << "clock: offset " << clock_.offset_ns() * 1e-6 << " ms, drift " << clock_.drift_ppm() << " ppm, residual "
    << clock_.residual_ns() * 1e-3 << " us" << (clock_.Ready() ? "" : " (settling)");
  return s.str();
}

namespace {

int64_t Incomplete(const AravisCameraStats& st) {
  int64_t n = 0;
  for (const auto& [status, count] : st.incomplete) n += count;
  return n;
}
int64_t Incomplete(const V4l2CameraStats& st) { return st.Errors(); }

// A camera driver (AravisCamera, V4l2Camera): frames with the device's stamp and the host's.
template <class Camera, class Options>
class CameraDevice : public Device {
 public:
  CameraDevice(const Options& o, const rig::Sensor& s) : Device(s.name, s.time_offset_ns), camera_(o) {}
  void Start() override { camera_.Start(); }
  void Stop() override { camera_.Stop(); }
  std::optional<rig::Measurement> Next(std::chrono::milliseconds timeout) override {
    auto frame = camera_.Next(timeout);
    if (!frame) return std::nullopt;
    // A camera that gives no timestamp (V4L2 without a monotonic stamp, a GigE camera's 0): the
    // host's receive time.
    const rig::Stamp stamp = frame->meta.device_t_ns > 0 ? FromDevice(frame->meta.device_t_ns, frame->meta.host_t_ns)
                                                         : FromHost(frame->meta.host_t_ns);
    frame->t_ns = stamp.rig_ns;
    return rig::Measurement{sensor(), stamp, std::move(*frame)};
  }
  std::string Health() const override {
    const auto st = camera_.stats();
    std::ostringstream s;
    s << st.frames << " frames, " << Incomplete(st) << " incomplete, " << st.lost << " lost, " << st.timeouts << " timeouts; " << ClockHealth();
    return s.str();
  }

 private:
  Camera camera_;
};

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// bus "emulated": the register-level emulator in this process, its truth the IMU record
// interpolated at (realtime - offset); outside the record the chip takes no samples, as the
// emulated cameras show nothing outside the sequence (holding its first sample would hand the
// attitude filter's rest one sample's noise as its level: a constant 0.3 deg horizon offset).
std::unique_ptr<I2cBus> EmulatedBus(const Mpu9150Device& o) {
  io::ImuRecordOptions ro;
  ro.has_time_unit = true, ro.time_unit = io::TimeUnit::kNanoseconds;
  auto record = io::ReadImuRecord(o.emulated_imu_csv, ro);
  PANOPTES_INPUT_CHECK(record.euroc && record.samples.size() >= 2, o.emulated_imu_csv, "is not a EuRoC IMU record of 2 samples or more");
  Mpu9150EmulatorOptions e;
  e.now_ns = RealtimeNs;
  e.magnetometer = o.options.magnetometer;
  e.truth = [samples = std::move(record.samples), offset = o.emulated_offset_ns](int64_t t_ns) -> std::optional<rig::ImuSample> {
    const int64_t t = t_ns - offset;
    if (t < samples.front().t_ns || t > samples.back().t_ns) return std::nullopt;
    auto it = std::lower_bound(samples.begin(), samples.end(), t, [](const rig::ImuSample& s, int64_t v) { return s.t_ns < v; });
    if (it == samples.begin()) return samples.front();
    const auto& a = *(it - 1);
    const double f = double(t - a.t_ns) / double(it->t_ns - a.t_ns);
    rig::ImuSample s;
    s.t_ns = t_ns;
    s.gyro = a.gyro + f * (it->gyro - a.gyro), s.accel = a.accel + f * (it->accel - a.accel);
    return s;
  };
  return std::make_unique<Mpu9150Emulator>(e);
}

std::unique_ptr<I2cBus> OwnBus(const Mpu9150Device& o, I2cBus* given) {
  if (given) return nullptr;
  if (o.bus == "emulated") return EmulatedBus(o);
  return std::make_unique<LinuxI2cBus>(o.bus);
}

class ImuDevice : public Device {
 public:
  ImuDevice(const Mpu9150Device& o, const rig::Sensor& s, I2cBus* bus)
      : Device(s.name, s.time_offset_ns), own_bus_(OwnBus(o, bus)), imu_(bus ? *bus : *own_bus_, o.options),
        period_(std::chrono::microseconds(1'000'000 / o.options.sample_rate_hz)) {}
  void Start() override { imu_.Read(); }  // drops what queued during set-up
  void Stop() override {}
  std::optional<rig::Measurement> Next(std::chrono::milliseconds timeout) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (queue_.empty()) {
      for (auto& smp : imu_.Read().imu) queue_.push_back(smp);
      if (!queue_.empty()) break;
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return std::nullopt;
      // A few records per read, far from the FIFO's 1024 bytes; never past the caller's deadline.
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(4 * period_, deadline - now));
    }
    rig::ImuSample smp = queue_.front();
    queue_.pop_front();
    const rig::Stamp stamp = FromHost(smp.t_ns);
    smp.t_ns = stamp.rig_ns;
    return rig::Measurement{sensor(), stamp, smp};
  }
  std::string Health() const override {
    const auto& st = imu_.stats();
    std::ostringstream s;
    s << st.samples << " samples, " << st.overflows << " FIFO overflows, " << st.bad_counts << " bad counts; FIFO period "
      << imu_.clock().period_ns() * 1e-3 << " us";
    return s.str();
  }

 private:
  std::unique_ptr<I2cBus> own_bus_;
  Mpu9150 imu_;
  std::chrono::microseconds period_;
  std::deque<rig::ImuSample> queue_;
};

class RangefinderDevice : public Device {
 public:
  RangefinderDevice(const DimetixOptions& o, const rig::Sensor& s) : Device(s.name, s.time_offset_ns), range_(o) {}
  void Start() override { range_.StartTracking(); }
  void Stop() override { range_.StopTracking(); }
  std::optional<rig::Measurement> Next(std::chrono::milliseconds timeout) override {
    auto r = range_.NextTracking(timeout);
    if (!r) return std::nullopt;
    const rig::Stamp stamp = FromHost(r->t_ns);
    r->t_ns = stamp.rig_ns;
    return rig::Measurement{sensor(), stamp, std::move(*r)};
  }
  std::string Health() const override {
    const auto& st = range_.stats();
    std::ostringstream s;
    s << st.readings << " readings, " << st.errors << " module errors, " << st.invalid_lines << " invalid lines, " << st.timeouts << " timeouts";
    return s.str();
  }

 private:
  DimetixRangefinder range_;
};

class LidarDevice : public Device {
 public:
  LidarDevice(const Vlp16UdpOptions& o, const rig::Sensor& s) : Device(s.name, s.time_offset_ns), lidar_(o) {}
  void Start() override {}
  void Stop() override {}
  std::optional<rig::Measurement> Next(std::chrono::milliseconds timeout) override {
    auto scan = lidar_.NextScan(timeout);
    if (!scan) return std::nullopt;
    return Stamped(std::move(*scan));
  }
  std::vector<rig::Measurement> Finish() override {
    std::vector<rig::Measurement> out;
    for (auto& scan : lidar_.Finish()) out.push_back(Stamped(std::move(scan)));
    return out;
  }
  // The device clock (resolved past-the-hour) to the host's, through the last packet's pair.
  rig::Measurement Stamped(rig::LidarScan scan) {
    const auto [device_ns, host_ns] = lidar_.assembler_stats().clock_pair;
    const rig::Stamp at = FromDevice(device_ns, host_ns);
    const int64_t shift = at.rig_ns - device_ns;
    const rig::Stamp stamp{scan.t_ns, host_ns, scan.t_ns + shift};
    for (auto& p : scan.points) p.t_ns += shift;
    scan.t_ns = stamp.rig_ns;
    return rig::Measurement{sensor(), stamp, std::move(scan)};
  }
  std::string Health() const override {
    const auto& a = lidar_.assembler_stats();
    const auto& st = lidar_.stats();
    std::ostringstream s;
    s << a.scans << " revolutions, " << a.packets << " packets, " << a.foreign << " foreign, " << a.duplicates << " duplicates, "
      << a.late << " late, " << st.other_senders << " from other senders, PPS " << st.pps_status << "; " << ClockHealth();
    return s.str();
  }

 private:
  Vlp16Udp lidar_;
};

}  // namespace

std::unique_ptr<Device> OpenDevice(const DeviceOptions& options, const rig::Sensor& sensor, I2cBus* bus) {
  PANOPTES_INPUT_CHECK(sensor.kind == DriverKind(options), sensor.name, "is not of the kind the " << DriverName(options) << " driver serves");
  return std::visit([&](const auto& o) -> std::unique_ptr<Device> {
    using T = std::decay_t<decltype(o)>;
    if constexpr (std::is_same_v<T, AravisCameraOptions>) return std::make_unique<CameraDevice<AravisCamera, T>>(o, sensor);
    else if constexpr (std::is_same_v<T, V4l2CameraOptions>) return std::make_unique<CameraDevice<V4l2Camera, T>>(o, sensor);
    else if constexpr (std::is_same_v<T, Mpu9150Device>) return std::make_unique<ImuDevice>(o, sensor, bus);
    else if constexpr (std::is_same_v<T, DimetixOptions>) return std::make_unique<RangefinderDevice>(o, sensor);
    else {
      static_assert(std::is_same_v<T, Vlp16UdpOptions>, "a driver without a Device");
      return std::make_unique<LidarDevice>(o, sensor);
    }
  }, options);
}

std::vector<std::unique_ptr<Device>> OpenDevices(const Devices& devices, const rig::Rig& rig, const std::string& source) {
  CheckDevicesAgainstRig(devices, rig, source);
  std::vector<std::unique_ptr<Device>> out;
  for (const auto& [name, options] : devices.by_sensor) {
    out.push_back(OpenDevice(options, rig.Get(name, source)));
    if (devices.host_clock.count(name)) out.back()->UseHostClock();
  }
  return out;
}

}  // namespace panoptes::hw
