#include "hw/devices.h"

#include <cmath>

#include "core/io/yaml_strict.h"

namespace panoptes::hw {
namespace {

using io::yaml::CheckKeys;
using io::yaml::Required;

template <typename T>
T Optional(const YAML::Node& n, const std::string& key, T fallback, const std::string& where) {
  return n[key] ? Required<T>(n, key, where) : fallback;
}

std::chrono::milliseconds Ms(double ms) { return std::chrono::milliseconds(std::llround(ms)); }

AravisCameraOptions ReadAravis(const YAML::Node& n, const std::string& sensor, const std::string& where) {
  CheckKeys(n, {"driver", "id", "pixel_format", "exposure_us", "gain_db", "frame_rate_hz", "trigger", "buffers", "timeout_ms", "packet_resend"}, where);
  AravisCameraOptions o;
  o.sensor = sensor;
  o.id = Required<std::string>(n, "id", where);
  o.pixel_format = Optional<std::string>(n, "pixel_format", o.pixel_format, where);
  o.exposure_us = Optional(n, "exposure_us", o.exposure_us, where);
  o.gain_db = Optional(n, "gain_db", o.gain_db, where);
  o.frame_rate_hz = Optional(n, "frame_rate_hz", o.frame_rate_hz, where);
  const std::string trigger = Optional<std::string>(n, "trigger", "free", where);
  PANOPTES_INPUT_CHECK(trigger == "free" || trigger == "software", where + ": trigger", "'" << trigger << "' is not free or software");
  o.trigger_software = trigger == "software";
  o.buffers = Optional(n, "buffers", o.buffers, where);
  o.timeout = Ms(Optional(n, "timeout_ms", double(o.timeout.count()), where));
  o.gv_packet_resend = Optional(n, "packet_resend", o.gv_packet_resend, where);
  return o;
}

Mpu9150Device ReadMpu(const YAML::Node& n, const std::string& sensor, const std::string& where) {
  CheckKeys(n, {"driver", "bus", "address", "sample_rate_hz", "dlpf_hz", "gyro_fs_dps", "accel_fs_g", "magnetometer", "fifo_temperature",
                "emulated_imu_csv", "emulated_offset_ns"}, where);
  Mpu9150Device d;
  d.bus = Required<std::string>(n, "bus", where);
  if (d.bus == "emulated") {
    d.emulated_imu_csv = Required<std::string>(n, "emulated_imu_csv", where);
    d.emulated_offset_ns = Required<int64_t>(n, "emulated_offset_ns", where);
  } else {
    PANOPTES_INPUT_CHECK(!n["emulated_imu_csv"] && !n["emulated_offset_ns"], where, "emulated_* keys need bus: emulated");
  }
  Mpu9150Options& o = d.options;
  o.sensor = sensor;
  const int address = Optional(n, "address", int(o.address), where);
  PANOPTES_INPUT_CHECK(address == 0x68 || address == 0x69, where + ": address", address << " is not 0x68 or 0x69");
  o.address = uint8_t(address);
  o.sample_rate_hz = Optional(n, "sample_rate_hz", o.sample_rate_hz, where);
  o.dlpf_hz = Optional(n, "dlpf_hz", o.dlpf_hz, where);
  o.gyro_fs_dps = Optional(n, "gyro_fs_dps", o.gyro_fs_dps, where);
  o.accel_fs_g = Optional(n, "accel_fs_g", o.accel_fs_g, where);
  o.magnetometer = Optional(n, "magnetometer", o.magnetometer, where);
  o.fifo_temperature = Optional(n, "fifo_temperature", o.fifo_temperature, where);
  return d;
}

DimetixOptions ReadDimetix(const YAML::Node& n, const std::string& sensor, const std::string& where) {
  CheckKeys(n, {"driver", "port", "baud", "data_bits", "parity", "stop_bits", "module", "latency_ms", "timeout_ms"}, where);
  DimetixOptions o;
  o.sensor = sensor;
  o.serial.port = Required<std::string>(n, "port", where);
  o.serial.baud = Optional(n, "baud", o.serial.baud, where);
  o.serial.data_bits = Optional(n, "data_bits", o.serial.data_bits, where);
  const std::string parity = Optional<std::string>(n, "parity", std::string(1, o.serial.parity), where);
  PANOPTES_INPUT_CHECK(parity.size() == 1, where + ": parity", "'" << parity << "' is not N, E or O");
  o.serial.parity = parity[0];
  o.serial.stop_bits = Optional(n, "stop_bits", o.serial.stop_bits, where);
  o.module = Optional(n, "module", o.module, where);
  o.latency_ns = std::llround(Optional(n, "latency_ms", 0.0, where) * 1e6);
  o.timeout = Ms(Optional(n, "timeout_ms", double(o.timeout.count()), where));
  return o;
}

Vlp16UdpOptions ReadVlp16(const YAML::Node& n, const std::string& sensor, const std::string& where) {
  CheckKeys(n, {"driver", "bind", "device", "port", "position_port", "cut_azimuth_deg"}, where);
  Vlp16UdpOptions o;
  o.assembler.sensor = sensor;
  o.bind_address = Required<std::string>(n, "bind", where);
  o.device_address = Required<std::string>(n, "device", where);
  auto port = [&](const char* key, uint16_t fallback) {
    const int p = Optional(n, key, int(fallback), where);
    PANOPTES_INPUT_CHECK(p >= 0 && p < 65536, where + ": " + key, p << " is not a UDP port");
    return uint16_t(p);
  };
  o.data_port = port("port", o.data_port);
  o.position_port = port("position_port", o.position_port);
  o.assembler.cut_azimuth_deg = Optional(n, "cut_azimuth_deg", o.assembler.cut_azimuth_deg, where);
  return o;
}

V4l2CameraOptions ReadV4l2(const YAML::Node& n, const std::string& sensor, const std::string& where) {
  CheckKeys(n, {"driver", "device", "pixel_format", "width", "height", "frame_rate_hz", "buffers", "timeout_ms"}, where);
  V4l2CameraOptions o;
  o.sensor = sensor;
  o.device = Required<std::string>(n, "device", where);
  o.pixel_format = Optional<std::string>(n, "pixel_format", o.pixel_format, where);
  o.width = Optional(n, "width", o.width, where);
  o.height = Optional(n, "height", o.height, where);
  o.frame_rate_hz = Optional(n, "frame_rate_hz", o.frame_rate_hz, where);
  o.buffers = Optional(n, "buffers", o.buffers, where);
  o.timeout = Ms(Optional(n, "timeout_ms", double(o.timeout.count()), where));
  return o;
}

// Each driver's own IsValid, so a bad value is named before any device is opened.
bool Valid(const DeviceOptions& d, std::string* why) {
  return std::visit([&](const auto& o) {
    if constexpr (std::is_same_v<std::decay_t<decltype(o)>, Mpu9150Device>) return o.options.IsValid(why);
    else return o.IsValid(why);
  }, d);
}

}  // namespace

std::string DriverName(const DeviceOptions& d) {
  static const char* kNames[] = {"aravis", "mpu9150", "dimetix", "vlp16", "v4l2"};
  return kNames[d.index()];
}

rig::SensorKind DriverKind(const DeviceOptions& d) {
  static const rig::SensorKind kKinds[] = {rig::SensorKind::kCamera, rig::SensorKind::kImu, rig::SensorKind::kRangefinder,
                                           rig::SensorKind::kLidar, rig::SensorKind::kCamera};
  return kKinds[d.index()];
}

Devices ReadDevicesYaml(const std::string& path) {
  const YAML::Node root = io::yaml::Load(path);
  CheckKeys(root, {"format_version", "devices"}, path);
  PANOPTES_INPUT_CHECK(Required<int>(root, "format_version", path) == 1, path, "format_version is not 1");
  const YAML::Node devices = root["devices"];
  PANOPTES_INPUT_CHECK(devices && devices.IsMap() && devices.size() > 0, path, "'devices' is not a mapping of sensor names");
  Devices out;
  for (const auto& kv : devices) {
    const std::string sensor = kv.first.as<std::string>(), where = path + ": " + sensor;
    YAML::Node n = kv.second;
    PANOPTES_INPUT_CHECK(n.IsMap(), where, "is not a mapping");
    if (n["sensor_yaml"]) {
      out.sensor_yaml[sensor] = Required<std::string>(n, "sensor_yaml", where);
      n.remove("sensor_yaml");
    }
    if (n["clock"]) {
      const std::string clock = Required<std::string>(n, "clock", where);
      PANOPTES_INPUT_CHECK(clock == "host" || clock == "model", where + ": clock", "'" << clock << "' is not host or model");
      if (clock == "host") out.host_clock.insert(sensor);
      n.remove("clock");
    }
    const std::string driver = Required<std::string>(n, "driver", where);
    DeviceOptions d;
    if (driver == "aravis") d = ReadAravis(n, sensor, where);
    else if (driver == "mpu9150") d = ReadMpu(n, sensor, where);
    else if (driver == "dimetix") d = ReadDimetix(n, sensor, where);
    else if (driver == "vlp16") d = ReadVlp16(n, sensor, where);
    else if (driver == "v4l2") d = ReadV4l2(n, sensor, where);
    else throw InputError(where, "driver '" + driver + "' is not aravis, v4l2, mpu9150, dimetix or vlp16");
    std::string why;
    PANOPTES_INPUT_CHECK(Valid(d, &why), where, why);
    out.by_sensor.emplace(sensor, std::move(d));
  }
  return out;
}

void WriteDevicesYaml(const std::string& path, const Devices& devices) {
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "format_version" << YAML::Value << 1 << YAML::Key << "devices" << YAML::Value << YAML::BeginMap;
  for (const auto& [sensor, d] : devices.by_sensor) {
    e << YAML::Key << sensor << YAML::Value << YAML::BeginMap << YAML::Key << "driver" << YAML::Value << DriverName(d);
    auto kv = [&](const char* k, const auto& v) { e << YAML::Key << k << YAML::Value << v; };
    if (const auto it = devices.sensor_yaml.find(sensor); it != devices.sensor_yaml.end()) kv("sensor_yaml", it->second);
    if (devices.host_clock.count(sensor)) kv("clock", "host");
    if (const auto* o = std::get_if<AravisCameraOptions>(&d)) {
      kv("id", o->id), kv("pixel_format", o->pixel_format), kv("trigger", o->trigger_software ? "software" : "free");
      kv("buffers", o->buffers), kv("timeout_ms", double(o->timeout.count())), kv("packet_resend", o->gv_packet_resend);
      if (!std::isnan(o->exposure_us)) kv("exposure_us", o->exposure_us);
      if (!std::isnan(o->gain_db)) kv("gain_db", o->gain_db);
      if (!std::isnan(o->frame_rate_hz)) kv("frame_rate_hz", o->frame_rate_hz);
    } else if (const auto* m = std::get_if<Mpu9150Device>(&d)) {
      kv("bus", m->bus), kv("address", int(m->options.address)), kv("sample_rate_hz", m->options.sample_rate_hz);
      kv("dlpf_hz", m->options.dlpf_hz), kv("gyro_fs_dps", m->options.gyro_fs_dps), kv("accel_fs_g", m->options.accel_fs_g);
      kv("magnetometer", m->options.magnetometer), kv("fifo_temperature", m->options.fifo_temperature);
      if (m->bus == "emulated") kv("emulated_imu_csv", m->emulated_imu_csv), kv("emulated_offset_ns", m->emulated_offset_ns);
    } else if (const auto* r = std::get_if<DimetixOptions>(&d)) {
      kv("port", r->serial.port), kv("baud", r->serial.baud), kv("data_bits", r->serial.data_bits);
      kv("parity", std::string(1, r->serial.parity)), kv("stop_bits", r->serial.stop_bits), kv("module", r->module);
      kv("latency_ms", double(r->latency_ns) * 1e-6), kv("timeout_ms", double(r->timeout.count()));
    } else if (const auto* v = std::get_if<V4l2CameraOptions>(&d)) {
      kv("device", v->device), kv("pixel_format", v->pixel_format), kv("width", v->width), kv("height", v->height);
      if (!std::isnan(v->frame_rate_hz)) kv("frame_rate_hz", v->frame_rate_hz);
      kv("buffers", v->buffers), kv("timeout_ms", double(v->timeout.count()));
    } else if (const auto* l = std::get_if<Vlp16UdpOptions>(&d)) {
      kv("bind", l->bind_address), kv("device", l->device_address), kv("port", int(l->data_port));
      kv("position_port", int(l->position_port)), kv("cut_azimuth_deg", l->assembler.cut_azimuth_deg);
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap << YAML::EndMap;
  io::yaml::Write(path, e);
}

void CheckDevicesAgainstRig(const Devices& devices, const rig::Rig& rig, const std::string& source) {
  for (const auto& [sensor, d] : devices.by_sensor) {
    const rig::Sensor& s = rig.Get(sensor, source);
    PANOPTES_INPUT_CHECK(s.kind == DriverKind(d), source, sensor << ": the rig's sensor is not of the kind the " << DriverName(d) << " driver serves");
  }
}

}  // namespace panoptes::hw
