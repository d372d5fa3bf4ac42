// `panoptes record`: the rig's devices (devices.yaml) recorded into one sequence of a dataset
// that `calibrate rig` and `pano` read (hw/recorder.h: crash-safe, every fault named).
#include <csignal>
#include <cstdio>
#include <memory>

#include "core/io/rig_yaml.h"
#include "core/rig/band.h"
#include "hw/device.h"
#include "hw/devices.h"
#include "hw/recorder.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {
namespace {

struct RecordCli {
  std::string devices, rig, out, sequence, kind = "flight", placement, board = "9x6";
  double square_m = 0.1, duration_s = 0;
};

// A sensor's sensor.yaml: the file devices.yaml names, else what the rig file says of it.
io::SensorYaml Describe(const rig::Sensor& s, const hw::Devices& devices) {
  if (const auto it = devices.sensor_yaml.find(s.name); it != devices.sensor_yaml.end()) return io::ReadSensorYaml(it->second);
  static const io::SensorType kTypes[] = {io::SensorType::kCamera, io::SensorType::kImu, io::SensorType::kLidar, io::SensorType::kRangefinder};
  io::SensorYaml y;
  y.type = kTypes[int(s.kind)];
  y.T_BS = s.T_rig_sensor;
  if (s.band) y.band = rig::BandName(*s.band);
  if (s.kind == rig::SensorKind::kLidar) y.model = "VLP-16";
  return y;
}

io::DatasetDescription Description(const RecordCli& c, const rig::Rig& r) {
  io::DatasetDescription d;
  ParseBoard(c.board, &d.cols, &d.rows);
  d.square_m = c.square_m;
  for (const auto* cam : r.Cameras()) {
    if (cam->role == "reference") d.reference = cam->name;
    if (cam->role == "auxiliary") d.auxiliary = cam->name;
  }
  PANOPTES_INPUT_CHECK(!d.reference.empty(), c.rig, "no camera has role: reference (the rig frame's camera)");
  return d;
}

void Run(const RecordCli& c) {
  std::atomic<bool>& stop = StopOnFirstSignal();  // from the start: a signal while opening ends it as cleanly
  const rig::Rig r = io::ReadRigYaml(c.rig);
  const hw::Devices devices = hw::ReadDevicesYaml(c.devices);
  // Every device opened before the dataset is touched: one that cannot be leaves nothing behind.
  std::vector<std::unique_ptr<hw::Device>> opened = hw::OpenDevices(devices, r, c.devices);
  for (const auto& [name, options] : devices.by_sensor) std::fprintf(stderr, "%s: %s opened\n", name.c_str(), hw::DriverName(options).c_str());
  hw::RecorderOptions o;
  o.sequence = c.sequence;
  o.duration_s = c.duration_s;
  o.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  for (const auto& [name, options] : devices.by_sensor) o.sensors[name] = Describe(r.Get(name, c.rig), devices);
  const io::DatasetSequence sequence{c.sequence, io::ParseSequenceKind(c.kind, "--kind"), c.placement};
  io::DatasetWriterOptions wo;
  wo.add_to_existing = true;
  io::DatasetWriter writer(c.out, Description(c, r), wo);
  writer.AddSequence(sequence);
  const hw::RecordResult result = hw::Record(opened, writer, o, stop);
  std::string faults;
  for (const auto& s : result.sensors) {
    std::printf("%s: %lld recorded, %lld dropped (time back %lld, writer behind %lld), %lld silences, %lld errors; %s\n", s.sensor.c_str(),
                static_cast<long long>(s.recorded), static_cast<long long>(s.backwards + s.queue_drops), static_cast<long long>(s.backwards),
                static_cast<long long>(s.queue_drops), static_cast<long long>(s.silences), static_cast<long long>(s.errors), s.health.c_str());
    if (!s.failure.empty()) faults += (faults.empty() ? "" : "; ") + s.sensor + " given up: " + s.failure;
    else if (s.recorded == 0) faults += (faults.empty() ? "" : "; ") + s.sensor + " recorded nothing";
  }
  PANOPTES_INPUT_CHECK(result.write_error.empty(), c.out, "recording stopped: " << result.write_error << " (what was written before it reads back)");
  PANOPTES_INPUT_CHECK(faults.empty(), c.out, faults << " (the other sensors are recorded)");
  std::printf("%s: sequence %s recorded\n", c.out.c_str(), c.sequence.c_str());
}

}  // namespace

void RegisterRecord(CLI::App& app) {
  auto c = std::make_shared<RecordCli>();
  auto* cmd = app.add_subcommand("record", "Record the rig's devices (devices.yaml, docs/formats.md) into one sequence of a dataset "
                                           "that calibrate rig and pano read: crash-safe (readable at every moment), every fault named "
                                           "on one line. Ends after --duration, on SIGINT / SIGTERM, or when every device has failed.");
  cmd->add_option("--devices", c->devices, "devices.yaml: the driver of each sensor")->required();
  cmd->add_option("--rig", c->rig, "rig file (its sensors, roles and time offsets)")->required();
  cmd->add_option("--out", c->out, "dataset directory (created, or a dataset to add the sequence to)")->required();
  cmd->add_option("--sequence", c->sequence, "the sequence's name (a folder under --out)")->required();
  cmd->add_option("--kind", c->kind, "intrinsics | extrinsics | accel | camera_imu | rangefinder | lidar | flight")->capture_default_str();
  cmd->add_option("--placement", c->placement, "extrinsics: the auxiliary camera's placement");
  cmd->add_option("--board", c->board, "the chessboard's inner corners, <cols>x<rows>")->capture_default_str();
  cmd->add_option("--square", c->square_m, "the chessboard's square, m")->check(Positive())->capture_default_str();
  cmd->add_option("--duration", c->duration_s, "seconds to record (0: until SIGINT / SIGTERM)")->check(NonNegative())->capture_default_str();
  cmd->callback([c] { Run(*c); });
}

}  // namespace panoptes::cli
