#include "hw/emulators/rig_emulator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"
#include "core/io/pcap.h"
#include "hw/emulators/dimetix_emulator.h"
#include "hw/emulators/gv_fake_camera.h"
#include "hw/emulators/udp_replay.h"
#include "core/common/units.h"
#include "core/common/statistics.h"

namespace panoptes::hw {
namespace {

namespace fs = std::filesystem;

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string Loopback(int octet) { return "127.0.0." + std::to_string(octet); }

// The sensor's rate: sensor.yaml's rate_hz, else from the median interval of its times.
double RateHz(const io::SensorYaml& info, std::vector<int64_t> t, const std::string& where) {
  if (info.rate_hz > 0) {
    PANOPTES_INPUT_CHECK(info.rate_hz <= 1000, where, "rate_hz " << info.rate_hz << " is above 1000 Hz");
    return info.rate_hz;
  }
  PANOPTES_INPUT_CHECK(t.size() >= 2, where, "no rate_hz in sensor.yaml and fewer than 2 measurements to take it from");
  std::vector<int64_t> dt;
  for (size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  const double median = Median(dt), hz = median > 0 ? 1e9 / median : 0;
  PANOPTES_INPUT_CHECK(hz >= 0.01 && hz <= 1000, where, "its measurements' median rate " << hz << " Hz is outside 0.01..1000 Hz");
  return hz;
}

// The last index with t[k] <= s (0 before the first: held at the ends).
size_t LatestAt(const std::vector<int64_t>& t, int64_t s) {
  const auto it = std::upper_bound(t.begin(), t.end(), s);
  return it == t.begin() ? 0 : size_t(it - t.begin() - 1);
}

// The index of the frame nearest s, if within half a period of it; none before the sequence's
// first frame and after its last (the camera sees nothing then).
std::optional<size_t> NearestAt(const std::vector<int64_t>& t, int64_t s, int64_t half_period_ns) {
  const auto it = std::lower_bound(t.begin(), t.end(), s);
  size_t k = size_t(it - t.begin());
  if (k == t.size() || (k > 0 && s - t[k - 1] < t[k] - s)) --k;
  if (std::llabs(t[k] - s) > half_period_ns) return std::nullopt;
  return k;
}

// The range the MPU must cover: the smallest full scale above 1.1 x the record's peak.
int FullScale(double peak, std::initializer_list<int> scales) {
  for (int fs : scales)
    if (peak * 1.1 < fs) return fs;
  return *(scales.end() - 1);
}

// The MPU's rate nearest the source's: 1 kHz / (1 + SMPLRT_DIV), 4..1000 Hz.
int MpuRate(double hz) {
  int best = 1000;
  for (int r = 4; r <= 1000; ++r)
    if (1000 % r == 0 && std::abs(r - hz) < std::abs(best - hz)) best = r;
  return best;
}

}  // namespace

bool RigEmulatorOptions::IsValid(std::string* why) const {
  if (!(speed > 0 && speed <= 100)) return *why = "speed must be in (0, 100]", false;
  if (!(gvsp_lost_packet_ratio >= 0 && gvsp_lost_packet_ratio <= 1)) return *why = "GVSP loss must be in [0, 1]", false;
  if (lead.count() < 0 || lead.count() > 60'000) return *why = "lead must be 0..60 s", false;
  if (first_host_octet < 1 || first_host_octet > 254) return *why = "first host octet must be 1..254", false;
  return true;
}

struct RigEmulator::Camera {
  std::string sensor;
  std::vector<io::StreamFile> files;
  std::vector<int64_t> times;
  std::mutex mutex;
  std::map<size_t, cv::Mat> cache;  // decoded frames, the latest few
  std::unique_ptr<GvFakeCamera> fake;
  int64_t half_period_ns = 0;
  cv::Mat blank;  // outside the sequence: the camera sees nothing
  std::optional<size_t> last_shown;
  std::atomic<int64_t> skipped{0};  // source frames between two shown ones, never shown

  // The frame of source time s (blank outside the sequence); a tick the fake camera's timer
  // missed (it woke a period late) leaves a source frame out, counted.
  cv::Mat Shown(int64_t s) {
    const auto k = NearestAt(times, s, half_period_ns);
    if (!k) return blank;
    if (last_shown && *k > *last_shown + 1) skipped += int64_t(*k - *last_shown - 1);
    if (!last_shown || *k > *last_shown) last_shown = k;
    return At(*k);
  }

  // Frame k, decoded once (the emulated time only moves forward).
  cv::Mat At(size_t k) {
    std::lock_guard<std::mutex> lock(mutex);
    if (auto it = cache.find(k); it != cache.end()) return it->second;
    cv::Mat m = cv::imread(files[k].path, cv::IMREAD_UNCHANGED);
    PANOPTES_INPUT_CHECK(!m.empty(), files[k].path, "cannot read or decode image");
    cache.emplace(k, m);
    while (cache.size() > 3) cache.erase(cache.begin());
    return m;
  }
};

struct RigEmulator::Range {
  std::vector<rig::RangeReading> readings;
  std::vector<int64_t> times;
  std::unique_ptr<DimetixEmulator> emulator;
};

std::vector<std::string> RigEmulator::CameraAddresses(const io::DatasetReader& dataset, const std::string& sequence,
                                                      const RigEmulatorOptions& o) {
  std::vector<std::string> out;
  int octet = o.first_host_octet;
  for (const auto& [name, info] : dataset.Sensors(sequence))
    if (info.type == io::SensorType::kCamera) out.push_back(Loopback(octet++));
  return out;
}

RigEmulator::RigEmulator(const io::DatasetReader& dataset, std::string sequence, RigEmulatorOptions o)
    : sequence_(std::move(sequence)), o_(std::move(o)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), "emulate", why);
  PANOPTES_INPUT_CHECK(dataset.description().Find(sequence_), dataset.dir(), "no sequence '" << sequence_ << "'");
  const auto sensors = dataset.Sensors(sequence_);
  Bounds(dataset, sensors);
  start_realtime_ns_ = AlignedStart(dataset, sensors, RealtimeNs() + std::chrono::nanoseconds(o_.lead).count());
  offset_ns_ = start_realtime_ns_ - first_ns_;
  try {
    int octet = o_.first_host_octet;
    for (const auto& [name, info] : sensors)
      if (info.type == io::SensorType::kCamera) StartCamera(dataset, name, info, octet++);
    for (const auto& [name, info] : sensors) {
      if (info.type == io::SensorType::kLidar) StartLidar(dataset, name, octet++);
      if (info.type == io::SensorType::kRangefinder) StartRange(dataset, name, info);
      if (info.type == io::SensorType::kImu) StartImu(dataset, name, info);
      if (info.type == io::SensorType::kTarget) served_.push_back(name + ": target record, not a device (not served)");
    }
    // The source's own sensor.yaml (noise densities, range sigma) for the recorder to write.
    for (const auto& [name, d] : devices_.by_sensor)
      devices_.sensor_yaml[name] = fs::absolute(fs::path(dataset.SensorDir(sequence_, name)) / "sensor.yaml").lexically_normal().string();
  } catch (...) {
    Stop();
    throw;
  }
}

RigEmulator::~RigEmulator() { Stop(); }

// The sequence's first and last source times, over every stream (the lidar's capture too).
// A fake camera sends its frames at whole multiples of its period on the host's clock: the start
// is delayed (less than a period) so that the first camera's first frame falls on one of them,
// and every frame of a periodic sequence is sent once, at its own time.
int64_t RigEmulator::AlignedStart(const io::DatasetReader& dataset, const std::map<std::string, io::SensorYaml>& sensors, int64_t start) const {
  for (const auto& [name, info] : sensors) {
    if (info.type != io::SensorType::kCamera) continue;
    std::vector<int64_t> times;
    for (const auto& f : dataset.Frames(sequence_, name)) times.push_back(f.t_ns);
    if (times.empty()) return start;
    const int64_t period = std::llround(1e9 / (RateHz(info, times, name) * o_.speed));
    const int64_t w0 = start + std::llround(double(times.front() - first_ns_) / o_.speed);
    return start + (period - w0 % period) % period;
  }
  return start;
}

void RigEmulator::Bounds(const io::DatasetReader& dataset, const std::map<std::string, io::SensorYaml>& sensors) {
  first_ns_ = INT64_MAX, last_ns_ = INT64_MIN;
  auto add = [&](int64_t t) { first_ns_ = std::min(first_ns_, t), last_ns_ = std::max(last_ns_, t); };
  int lidars = 0;
  for (const auto& [name, info] : sensors) {
    if (info.type == io::SensorType::kCamera || info.type == io::SensorType::kLidar)
      for (const auto& f : dataset.Frames(sequence_, name)) add(f.t_ns);
    if (info.type == io::SensorType::kImu)
      for (const auto& s : dataset.Imu(sequence_, name)) add(s.t_ns);
    if (info.type == io::SensorType::kRangefinder)
      for (const auto& r : dataset.Ranges(sequence_, name)) add(r.t_ns);
    // Refused here, before any device starts.
    PANOPTES_INPUT_CHECK(info.type != io::SensorType::kImu || o_.speed == 1, name,
                         "the emulated IMU bus replays at the recorded pace only (speed " << o_.speed << ")");
    if (info.type == io::SensorType::kLidar) {
      const fs::path pcap = fs::path(dataset.SensorDir(sequence_, name)) / "capture.pcap";
      PANOPTES_INPUT_CHECK(fs::exists(pcap), name, "no capture.pcap in " << pcap.parent_path().string()
                                                                          << ": emulate replays a lidar's UDP capture, not its PCD scans");
      PANOPTES_INPUT_CHECK(++lidars == 1, name, "a second lidar: the listener's VLP-16 ports serve one");
      io::PcapUdpReader r(pcap.string());
      while (auto d = r.Next())
        if (d->dst_port == 2368 || d->dst_port == 8308) add(d->t_ns);
    }
  }
  PANOPTES_INPUT_CHECK(first_ns_ <= last_ns_, dataset.dir() + "/" + sequence_, "no measurement to serve");
}

int64_t RigEmulator::ToRealtime(int64_t source_ns) const {
  if (o_.speed == 1) return source_ns + offset_ns_;
  return start_realtime_ns_ + std::llround(double(source_ns - first_ns_) / o_.speed);
}

int64_t RigEmulator::ToSource(int64_t realtime_ns) const {
  if (o_.speed == 1) return realtime_ns - offset_ns_;
  return first_ns_ + std::llround(double(realtime_ns - start_realtime_ns_) * o_.speed);
}

void RigEmulator::StartCamera(const io::DatasetReader& dataset, const std::string& name, const io::SensorYaml& info, int octet) {
  PANOPTES_INPUT_CHECK(octet <= 254, name, "no loopback address left (127.0.0." << octet << ")");
  auto cam = std::make_unique<Camera>();
  cam->sensor = name;
  cam->files = dataset.Frames(sequence_, name);
  PANOPTES_INPUT_CHECK(!cam->files.empty(), name, "no frames in sequence " << sequence_);
  for (const auto& f : cam->files) cam->times.push_back(f.t_ns);
  const cv::Mat first = cam->At(0);
  // Aravis's fake camera could serve RGB8, but the aravis driver (and devices.yaml) read Mono8 and
  // Mono16 only: a colour camera is refused rather than served as something it is not.
  PANOPTES_INPUT_CHECK(first.type() == CV_8UC1 || first.type() == CV_16UC1, name,
                       first.channels() << "-channel frames (" << cam->files[0].path << "): emulate serves Mono8 / Mono16 cameras only");
  const double rate = RateHz(info, cam->times, name) * o_.speed;
  PANOPTES_INPUT_CHECK(rate >= 0.1 && rate <= 1000, name, "frame rate " << rate << " Hz is outside the fake camera's 0.1..1000 Hz");
  GvFakeCameraOptions g;
  g.address = Loopback(octet);
  g.serial = name.substr(0, 15);
  g.gvsp_lost_packet_ratio = o_.gvsp_lost_packet_ratio;
  g.width = first.cols, g.height = first.rows;
  Camera* c = cam.get();
  c->half_period_ns = std::llround(0.5e9 / RateHz(info, c->times, name));  // in source time
  c->blank = cv::Mat::zeros(first.size(), first.type());
  // The cameras run as if triggered together: each frame stamped with its tick (a multiple of the
  // period on the host's clock, as the fake camera's timer aims for), the frame of that time shown.
  const int64_t period = std::llround(1e9 / rate);
  auto tick = [period](int64_t t) { return (t + period / 2) / period * period; };
  g.retime = tick;
  g.frame = [this, c](int64_t, int64_t stamp_ns) { return c->Shown(ToSource(stamp_ns)); };  // the frame its stamp says
  cam->fake = std::make_unique<GvFakeCamera>(g);
  AravisCameraOptions d;
  d.id = g.address;
  d.sensor = name;
  d.pixel_format = first.type() == CV_8UC1 ? "Mono8" : "Mono16";
  d.frame_rate_hz = rate;
  devices_.by_sensor.emplace(name, d);
  devices_.host_clock.insert(name);  // the fake camera stamps its frames with this host's clock
  std::ostringstream s;
  s << name << ": aravis " << g.address << " (" << d.pixel_format << " " << first.cols << "x" << first.rows << ", " << rate << " Hz, "
    << cam->files.size() << " frames)";
  served_.push_back(s.str());
  cameras_.push_back(std::move(cam));
}

void RigEmulator::StartLidar(const io::DatasetReader& dataset, const std::string& name, int octet) {
  const std::string pcap = (fs::path(dataset.SensorDir(sequence_, name)) / "capture.pcap").string();  // checked by Bounds
  PANOPTES_INPUT_CHECK(octet <= 254, name, "no loopback address left (127.0.0." << octet << ")");
  UdpReplayOptions u;
  u.pcap = pcap;
  u.source_address = Loopback(octet);
  u.destination_address = o_.listener_address;
  u.ports = {{2368, o_.lidar_data_port}, {8308, o_.lidar_position_port}};
  u.speed = o_.speed;
  u.start_realtime_ns = start_realtime_ns_, u.start_record_ns = first_ns_;
  lidars_.push_back(std::make_unique<UdpReplay>(u));
  Vlp16UdpOptions d;
  d.bind_address = o_.listener_address;
  d.device_address = u.source_address;
  d.data_port = o_.lidar_data_port, d.position_port = o_.lidar_position_port;
  d.assembler.sensor = name;
  devices_.by_sensor.emplace(name, d);
  served_.push_back(name + ": vlp16 from " + u.source_address + " to " + o_.listener_address + ":" + std::to_string(o_.lidar_data_port) +
                    "/" + std::to_string(o_.lidar_position_port) + " (capture.pcap)");
}

void RigEmulator::StartRange(const io::DatasetReader& dataset, const std::string& name, const io::SensorYaml& info) {
  auto r = std::make_unique<Range>();
  r->readings = dataset.Ranges(sequence_, name);
  PANOPTES_INPUT_CHECK(!r->readings.empty(), name, "no readings in sequence " << sequence_);
  for (const auto& x : r->readings) r->times.push_back(x.t_ns);
  DimetixEmulatorOptions e;
  e.tracking_hz = RateHz(info, r->times, name) * o_.speed;
  PANOPTES_INPUT_CHECK(e.tracking_hz > 0 && e.tracking_hz <= 1000, name, "rate " << e.tracking_hz << " Hz is outside 0..1000 Hz");
  Range* p = r.get();
  // Tracking replies at the readings' own times through the time map, so that a reading and the
  // reference camera's frame of one instant are recorded together (calibrate rig pairs them
  // within its sync tolerance).
  e.next_tracking_ns = [this, p](int64_t now) {
    const auto it = std::upper_bound(p->times.begin(), p->times.end(), ToSource(now));
    return it == p->times.end() ? INT64_MAX : ToRealtime(*it);
  };
  e.distance_m = [this, p](int64_t) {  // the reading nearest the emulated time; no_return: NaN
    const int64_t s = ToSource(RealtimeNs());
    size_t k = LatestAt(p->times, s);
    if (k + 1 < p->times.size() && p->times[k + 1] - s < s - p->times[k]) ++k;
    return p->readings[k].valid ? p->readings[k].range_m : std::nan("");
  };
  r->emulator = std::make_unique<DimetixEmulator>(e);
  DimetixOptions d;
  d.serial.port = r->emulator->slave_path();
  d.module = e.module;
  d.sensor = name;
  devices_.by_sensor.emplace(name, d);
  std::ostringstream s;
  s << name << ": dimetix " << d.serial.port << " (" << r->readings.size() << " readings, " << e.tracking_hz << " Hz)";
  served_.push_back(s.str());
  ranges_.push_back(std::move(r));
}

void RigEmulator::StartImu(const io::DatasetReader& dataset, const std::string& name, const io::SensorYaml& info) {
  const auto samples = dataset.Imu(sequence_, name);
  PANOPTES_INPUT_CHECK(samples.size() >= 2, name, "fewer than 2 IMU samples in sequence " << sequence_);
  std::vector<int64_t> t;
  double gyro = 0, accel = 0;
  for (const auto& s : samples)
    t.push_back(s.t_ns), gyro = std::max(gyro, s.gyro.cwiseAbs().maxCoeff()), accel = std::max(accel, s.accel.cwiseAbs().maxCoeff());
  Mpu9150Device d;
  d.bus = "emulated";
  d.emulated_imu_csv = fs::absolute(fs::path(dataset.SensorDir(sequence_, name)) / "data.csv").lexically_normal().string();
  d.emulated_offset_ns = offset_ns_;
  d.options.sensor = name;
  d.options.sample_rate_hz = MpuRate(RateHz(info, t, name));
  d.options.gyro_fs_dps = FullScale(gyro / kDeg, {250, 500, 1000, 2000});
  d.options.accel_fs_g = FullScale(accel / 9.80665, {2, 4, 8, 16});
  d.options.magnetometer = false;  // a dataset has no field record
  devices_.by_sensor.emplace(name, d);
  std::ostringstream s;
  s << name << ": mpu9150 bus emulated (" << samples.size() << " samples, " << d.options.sample_rate_hz << " Hz, +-"
    << d.options.gyro_fs_dps << " dps, +-" << d.options.accel_fs_g << " g; the recorder runs the chip)";
  served_.push_back(s.str());
}

std::map<std::string, int64_t> RigEmulator::SkippedFrames() const {
  std::map<std::string, int64_t> out;
  for (const auto& c : cameras_) out[c->sensor] = c->skipped;
  return out;
}

void RigEmulator::Stop() {
  // Each fake camera's thread notices within its 100 ms poll: joined side by side.
  std::vector<std::thread> joins;
  for (auto& c : cameras_) joins.emplace_back([&c] { c->fake.reset(); });
  for (auto& j : joins) j.join();
  cameras_.clear();
  ranges_.clear();
  lidars_.clear();
}

}  // namespace panoptes::hw
