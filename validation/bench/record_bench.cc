// Recording (issue 19's benchmark, not a timed test): does hw::Record keep up with 5 GigE Vision
// cameras at 1280 x 1024 Mono8, 30 Hz, with the IMU and a VLP-16, on this machine's cores?
//   BM_WriterAlone   the baseline: io::DatasetWriter::Write of the same frames (PNG encode + file
//                    write) on 2 threads as fast as they go: frames/s
//   BM_PngEncodeOnly one thread's cv::imencode(".png") of the same frames (no file): ms per frame
//   BM_TransportOnly the 5 cameras' GVSP alone: fake cameras -> Aravis -> Device::Next, frames
//                    discarded (no writer): what the transport takes of the cores
//   BM_Record        hw::Record for --span_s (default 30 s) of 5 GvFakeCamera on 127.0.0.2..6,
//                    the MPU-9150 register emulator on OpenDevice's injectable bus (200 Hz) and a
//                    VLP-16 (UdpReplay of a synthetic capture, 10 Hz): per camera the frames
//                    offered (GvFakeCamera::frames_sent in the span), recorded, dropped by the
//                    recorder's queue, incomplete / lost by the driver; the rate of all cameras
//                    together (recorded_fps: taken into the queues in the span; written_fps: written
//                    by the end, the queues' drain included: what the writers sustain), its ratio to
//                    BM_WriterAlone's, and the CPU (cores) each group of threads took in the span
//                    (from /proc/self/task; cpu_machine_others: the rest of the machine's load).
//                    `offered` is sampled at the span's end, within a frame of the recorder's.
// The emulators run on the same cores as the recorder (a real rig's cameras do not): the
// fake cameras' GVSP sending is counted apart (cpu_fake_cameras).
//
// The cameras need 127.0.0.2..6 on an interface: run it in a private network namespace
// (validation/cli/cmd_emulate.cc's ReexecInNamespace is internal to `panoptes emulate`):
//   unshare --map-root-user --net sh -c "ip link set lo up && for i in 2 3 4 5 6; do \
//     ip addr add 127.0.0.\$i/8 dev lo; done && exec build-bench/validation/bench/record_bench"
// A shorter span: --span_s=5 (or PANOPTES_RECORD_SPAN_S=5); another camera rate: --rate_hz=10
// (or PANOPTES_RECORD_RATE_HZ). Everything is written under a fresh folder in the temp
// directory, removed at the end of each benchmark.
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/dataset.h"
#include "core/io/vlp16_pcap.h"
#include "hw/device.h"
#include "hw/emulators/gv_fake_camera.h"
#include "hw/emulators/mpu9150_emulator.h"
#include "hw/emulators/udp_replay.h"
#include "hw/recorder.h"
#include "tests/common/vlp16_revolution.h"

namespace {

namespace fs = std::filesystem;
using namespace panoptes;
using Clock = std::chrono::steady_clock;

constexpr int kCameras = 5, kWidth = 1280, kHeight = 1024, kPan = 512, kPanStep = 4;
constexpr double kImuHz = 200, kLidarHz = 10;
constexpr const char* kUnshare =
    "unshare --map-root-user --net sh -c \"ip link set lo up && for i in 2 3 4 5 6; do ip addr add 127.0.0.\\$i/8 dev lo; done && "
    "exec build-bench/validation/bench/record_bench\"";

double g_span_s = 30;
double g_rate_hz = 30;  // each camera's
double g_writer_alone_fps = 0;  // BM_WriterAlone's mean in this process (0: it did not run)
int g_writer_alone_runs = 0;

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string Address(int cam) { return "127.0.0." + std::to_string(2 + cam); }
std::string CamName(int cam) { return "cam" + std::to_string(cam); }

// A textured scene per camera, wider than the frame: a smooth gradient with vignetting and a
// low-frequency shading, facades of random grey rectangles (sharp edges), a chessboard, optics'
// blur, then sensor noise (sigma 2 DN). Frame k is a window panning across it (4 px a frame, back
// and forth over 512 px): every frame differs, none is decoded, a frame costs one copy.
class Scene {
 public:
  Scene() {
    for (int cam = 0; cam < kCameras; ++cam) textures_.push_back(Texture(cam));
  }
  cv::Mat Frame(int cam, int64_t k) const {
    const int64_t p = (k * kPanStep) % (2 * kPan);
    const int x = int(p < kPan ? p : 2 * kPan - p);
    return textures_[size_t(cam)](cv::Rect(x, 0, kWidth, kHeight));
  }
  static const Scene& Get() {
    static const Scene s;
    return s;
  }

 private:
  static cv::Mat Texture(int cam) {
    const int w = kWidth + kPan, h = kHeight;
    cv::Mat f(h, w, CV_32F);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        const double u = double(c) / w - 0.5, v = double(r) / h - 0.5;
        f.at<float>(r, c) = float(50 + 70 * (u + 0.5) + 40 * (v + 0.5) - 60 * (u * u + v * v) +
                                  14 * std::sin(c / 97.0 + cam) * std::cos(r / 61.0));
      }
    std::mt19937 g(uint32_t(11 + cam));
    std::uniform_int_distribution<int> X(0, w - 1), Y(0, h - 1), S(8, 160), V(25, 225);
    for (int i = 0; i < 220; ++i) {
      const cv::Point a(X(g), Y(g));
      cv::rectangle(f, cv::Rect(a, cv::Size(S(g), S(g))), cv::Scalar(V(g)), cv::FILLED);
    }
    const cv::Point board(X(g) % (w - 400), Y(g) % (h - 300));
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 7; ++j)
        cv::rectangle(f, cv::Rect(board + cv::Point(40 * i, 40 * j), cv::Size(40, 40)), cv::Scalar((i + j) % 2 ? 230 : 20), cv::FILLED);
    cv::GaussianBlur(f, f, cv::Size(3, 3), 0.8);
    cv::Mat noise(h, w, CV_32F);
    cv::theRNG().state = uint64_t(1234 + cam);
    cv::randn(noise, 0, 2);
    cv::Mat out;
    cv::Mat(f + noise).convertTo(out, CV_8U);  // saturating
    return out;
  }
  std::vector<cv::Mat> textures_;
};

// A fresh folder in the temp directory, removed with everything in it.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& what) : path(fs::temp_directory_path() / ("panoptes_record_bench_" + what + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  uintmax_t Bytes() const {
    uintmax_t n = 0;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(path, ec); it != fs::recursive_directory_iterator(); it.increment(ec))
      if (it->is_regular_file(ec)) n += it->file_size(ec);
    return n;
  }
};

io::DatasetDescription Description() {
  io::DatasetDescription d;
  d.reference = "cam0";
  return d;
}

rig::Sensor Sensor(const std::string& name, rig::SensorKind kind) {
  rig::Sensor s;
  s.name = name, s.kind = kind;
  return s;
}

// CPU seconds of every thread of this process now (utime + stime), with its name.
struct Task {
  std::string comm;
  double cpu_s = 0;
};
std::map<int, Task> Tasks() {
  std::map<int, Task> out;
  const double tick = double(::sysconf(_SC_CLK_TCK));
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/self/task", ec)) {
    std::ifstream f(e.path() / "stat");
    std::string s;
    if (!std::getline(f, s)) continue;
    const auto l = s.find('('), r = s.rfind(')');
    if (l == std::string::npos || r == std::string::npos) continue;
    std::istringstream rest(s.substr(r + 2));
    std::vector<std::string> fields;
    for (std::string x; rest >> x;) fields.push_back(x);
    if (fields.size() < 13) continue;
    out[std::stoi(e.path().filename().string())] = {s.substr(l + 1, r - l - 1), (std::stod(fields[11]) + std::stod(fields[12])) / tick};
  }
  return out;
}

// The threads of this process that `make` started (and that still run), with `label`.
template <class F>
auto BornDuring(const std::string& label, std::map<int, std::string>* labels, F make) {
  const auto before = Tasks();
  auto made = make();
  for (const auto& [tid, t] : Tasks())
    if (!before.count(tid)) (*labels)[tid] = label;
  return made;
}

double ProcessCpuS() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// The machine's busy CPU seconds (every core, /proc/stat: all but idle and iowait) and its cores.
double MachineBusyS() {
  std::ifstream f("/proc/stat");
  std::string cpu;
  double v[10] = {};
  f >> cpu;
  for (double& x : v) f >> x;
  return (v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) / double(::sysconf(_SC_CLK_TCK));
}

double LoadAvg1() {
  std::ifstream f("/proc/loadavg");
  double l = 0;
  f >> l;
  return l;
}

// The five fake cameras; nullptr (and `why`) where this process's interfaces lack the addresses.
std::vector<std::unique_ptr<hw::GvFakeCamera>> FakeCameras(std::string* why, std::map<int, std::string>* labels) {
  const Scene& scene = Scene::Get();
  std::vector<std::unique_ptr<hw::GvFakeCamera>> fakes;
  try {
    for (int cam = 0; cam < kCameras; ++cam) {
      hw::GvFakeCameraOptions g;
      g.address = Address(cam);
      g.serial = CamName(cam);
      g.width = kWidth, g.height = kHeight;
      g.frame = [&scene, cam](int64_t k, int64_t) { return scene.Frame(cam, k); };
      // Its thread: the GVSP sender (the frame's copy, the packets, the kernel's loopback delivery).
      fakes.push_back(BornDuring("fake_cameras", labels, [&] { return std::make_unique<hw::GvFakeCamera>(g); }));
    }
  } catch (const std::exception& e) {
    *why = std::string(e.what()) + " -- run it in a network namespace whose lo holds 127.0.0.2..6: " + kUnshare;
    fakes.clear();
  }
  return fakes;
}

std::unique_ptr<hw::Device> CameraDevice(int cam) {
  hw::AravisCameraOptions o;
  o.id = Address(cam);  // by IP: no discovery
  o.sensor = CamName(cam);
  o.pixel_format = "Mono8";
  o.frame_rate_hz = g_rate_hz;
  auto d = hw::OpenDevice(o, Sensor(o.sensor, rig::SensorKind::kCamera));
  d->UseHostClock();  // the fake camera stamps its frames on this host's clock
  return d;
}

// "<frames> frames, <incomplete> incomplete, <lost> lost, <timeouts> timeouts; ..." (CameraDevice::Health).
struct CameraHealth {
  long long frames = -1, incomplete = -1, lost = -1, timeouts = -1;
};
CameraHealth ParseHealth(const std::string& h) {
  CameraHealth c;
  std::sscanf(h.c_str(), "%lld frames, %lld incomplete, %lld lost, %lld timeouts", &c.frames, &c.incomplete, &c.lost, &c.timeouts);
  return c;
}

// CPU (cores: CPU seconds per second) by group of threads over [from, to]: threads that
// existed at `from` by their label (BornDuring), else by name ("main": this executable's own);
// those born after it that are this executable's own std::threads split by birth order into the
// first `first_group_n` (named first_group) and the rest (rest_group); others by name.
std::map<std::string, double> CpuByGroup(const std::map<int, Task>& from, const std::map<int, Task>& to, double seconds,
                                         const std::map<int, std::string>& labels, size_t first_group_n, const std::string& first_group,
                                         const std::string& rest_group, int exclude_tid) {
  std::map<std::string, double> out;
  std::vector<int> born;
  const std::string self = to.count(int(::getpid())) ? to.at(int(::getpid())).comm : "";
  for (const auto& [tid, t] : to) {
    if (tid == exclude_tid) continue;
    const auto it = from.find(tid);
    if (it == from.end() && t.comm == self) {
      born.push_back(tid);
      continue;
    }
    const auto label = labels.find(tid);
    const std::string group = label != labels.end() ? label->second : t.comm == self ? "main" : t.comm;
    out[group] += (t.cpu_s - (it == from.end() ? 0 : it->second.cpu_s)) / seconds;
  }
  std::sort(born.begin(), born.end());
  for (size_t i = 0; i < born.size(); ++i) out[i < first_group_n ? first_group : rest_group] += to.at(born[i]).cpu_s / seconds;
  return out;
}

// Counter names: letters, digits and '_'.
std::string Sanitise(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}


// The k-th frame of the interleaved stream of all cameras (k % 5 the camera), as a driver gives it.
rig::ImageFrame StreamFrame(int64_t k) {
  const int cam = int(k % kCameras);
  rig::ImageFrame f;
  f.sensor = CamName(cam);
  f.t_ns = 1'000'000'000 + (k / kCameras) * 33'333'333;
  f.image = Scene::Get().Frame(cam, k / kCameras);
  return f;
}

// ---------------------------------------------------------------------------------------------
// The baseline: DatasetWriter::Write (PNG encode + file write) of the same frames on 2 threads,
// as fast as they go.
void BM_WriterAlone(benchmark::State& state) {
  Scene::Get();
  TempDir dir("writer");
  io::DatasetWriter w((dir.path / "ds").string(), Description());
  w.AddSequence({"rec", io::SequenceKind::kFlight, ""});
  for (int cam = 0; cam < kCameras; ++cam) {  // as the recorder does at a camera's first frame
    io::SensorYaml info;
    info.width = kWidth, info.height = kHeight;
    w.AddSensor("rec", CamName(cam), info);
  }
  constexpr int64_t kPerIteration = 150;  // 30 per camera: one thread's tail of a frame is < 1 %
  int64_t base = 0;
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::atomic<int64_t> next{0};
    std::string error;
    std::mutex error_mutex;
    auto work = [&] {
      try {
        for (int64_t i; (i = next++) < kPerIteration;) w.Write("rec", StreamFrame(base + i));
      } catch (const std::exception& e) {
        std::lock_guard lock(error_mutex);
        error = e.what();
      }
    };
    std::thread a(work), b(work);
    a.join(), b.join();
    if (!error.empty()) return state.SkipWithError(error.c_str());
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    base += kPerIteration;
  }
  w.Finish();
  const double frames = double(base), bytes = double(dir.Bytes());
  state.counters["frames_per_s"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
  state.counters["MB_per_frame"] = bytes / frames / 1e6;
  state.counters["png_over_raw"] = bytes / frames / double(kWidth * kHeight);
  g_writer_alone_fps = (g_writer_alone_fps * g_writer_alone_runs + frames / seconds) / (g_writer_alone_runs + 1);
  ++g_writer_alone_runs;
}
BENCHMARK(BM_WriterAlone)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(4);

// One thread's PNG encoding alone (no file): what a frame costs the writer.
void BM_PngEncodeOnly(benchmark::State& state) {
  Scene::Get();
  int64_t k = 0;
  double bytes = 0;
  std::vector<uchar> png;
  for (auto _ : state) {
    cv::imencode(".png", StreamFrame(k++).image, png);
    bytes += double(png.size());
  }
  state.counters["MB_per_frame"] = bytes / double(k) / 1e6;
}
BENCHMARK(BM_PngEncodeOnly)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);

// Samples the threads' CPU at `cpu_at` and the fake cameras' counts at `frames_at` (both from
// `start`), on a thread of its own.
struct Watcher {
  std::map<int, Task> tasks;
  double process_cpu_s = 0, machine_busy_s = 0;
  std::vector<int64_t> offered;
  std::atomic<int> tid{0};
  std::thread thread;
  Watcher(Clock::time_point start, double cpu_at_s, double frames_at_s, const std::vector<std::unique_ptr<hw::GvFakeCamera>>& fakes) {
    thread = std::thread([=, this, &fakes] {
      tid = int(::syscall(SYS_gettid));
      std::this_thread::sleep_until(start + std::chrono::microseconds(int64_t(cpu_at_s * 1e6)));
      tasks = Tasks(), process_cpu_s = ProcessCpuS(), machine_busy_s = MachineBusyS();
      std::this_thread::sleep_until(start + std::chrono::microseconds(int64_t(frames_at_s * 1e6)));
      for (const auto& f : fakes) offered.push_back(f->frames_sent());
    });
    while (tid == 0) std::this_thread::yield();
  }
  void Join() { thread.join(); }
};

void ReportCpu(benchmark::State& state, const std::map<std::string, double>& groups, double process, double machine) {
  for (const auto& [name, cores] : groups) state.counters["cpu_" + Sanitise(name)] = cores;
  state.counters["cpu_process"] = process;
  state.counters["cpu_machine_others"] = std::max(0.0, machine - process);  // the rest of the machine's load
}

// The 5 cameras' GVSP alone: each frame popped and discarded on a thread per camera.
void BM_TransportOnly(benchmark::State& state) {
  const double span = std::min(g_span_s, 10.0);
  std::string why;
  std::map<int, std::string> labels;
  auto fakes = FakeCameras(&why, &labels);
  if (fakes.empty()) return state.SkipWithError(why.c_str());
  std::vector<std::unique_ptr<hw::Device>> devices;
  for (int cam = 0; cam < kCameras; ++cam) devices.push_back(BornDuring("aravis_stream", &labels, [&] { return CameraDevice(cam); }));
  std::vector<int64_t> got(kCameras, 0);
  for (auto _ : state) {
    const auto before = Tasks();
    const double cpu0 = ProcessCpuS(), busy0 = MachineBusyS();
    const auto start = Clock::now();
    Watcher watch(start, span - 0.2, span, fakes);
    std::vector<std::thread> threads;
    for (int cam = 0; cam < kCameras; ++cam)
      threads.emplace_back([&, cam] {
        devices[size_t(cam)]->Start();
        while (Clock::now() < start + std::chrono::microseconds(int64_t(span * 1e6)))
          if (devices[size_t(cam)]->Next(std::chrono::milliseconds(100))) ++got[size_t(cam)];
      });
    for (auto& t : threads) t.join();
    for (auto& d : devices) d->Stop();
    watch.Join();
    const double window = span - 0.2;
    ReportCpu(state, CpuByGroup(before, watch.tasks, window, labels, kCameras, "capture", "other", watch.tid), (watch.process_cpu_s - cpu0) / window,
              (watch.machine_busy_s - busy0) / window);
    int64_t offered = 0, received = 0, incomplete = 0, lost = 0;
    for (int cam = 0; cam < kCameras; ++cam) {
      const auto h = ParseHealth(devices[size_t(cam)]->Health());
      offered += watch.offered[size_t(cam)], received += got[size_t(cam)], incomplete += h.incomplete, lost += h.lost;
    }
    state.counters["offered_fps"] = double(offered) / span;
    state.counters["received_fps"] = double(received) / span;
    state.counters["incomplete"] = double(incomplete);
    state.counters["lost"] = double(lost);
  }
  state.counters["span_s"] = span;
}
BENCHMARK(BM_TransportOnly)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// hw::Record of the whole rig for the span.
void BM_Record(benchmark::State& state) {
  const double span = g_span_s;
  std::string why;
  std::map<int, std::string> labels;
  auto fakes = FakeCameras(&why, &labels);
  if (fakes.empty()) return state.SkipWithError(why.c_str());
  TempDir dir("record");
  // The VLP-16's capture: a synthetic revolution every 100 ms for the span and a second more.
  const std::string pcap = (dir.path / "lidar0.pcap").string();
  {
    std::vector<rig::LidarScan> scans;
    for (int r = 0; r < int((span + 1) * kLidarHz); ++r)
      scans.push_back(testing::SyntheticVlp16Revolution(3600LL * 1'000'000'000 * 5 + r * 100'000'000LL));
    io::WriteVlp16Pcap(pcap, scans, kLidarHz, rig::LidarReturnMode::kStrongest);
  }
  hw::Mpu9150EmulatorOptions eo;
  eo.now_ns = RealtimeNs;
  eo.truth = [](int64_t t) {  // a slow sway
    rig::ImuSample s;
    s.t_ns = t;
    const double a = 1e-9 * double(t % 1'000'000'000'000);
    s.gyro = Eigen::Vector3d(0.2 * std::sin(a), 0.1 * std::cos(0.7 * a), 0.05);
    s.accel = Eigen::Vector3d(0.3 * std::sin(0.5 * a), -0.2, 9.81);
    return s;
  };
  hw::Mpu9150Emulator mpu(eo);

  std::vector<std::unique_ptr<hw::Device>> devices;
  for (int cam = 0; cam < kCameras; ++cam) devices.push_back(BornDuring("aravis_stream", &labels, [&] { return CameraDevice(cam); }));
  hw::Mpu9150Device imu;
  imu.bus = "emulated";  // the bus given: the emulator above
  imu.options.sensor = "imu0";
  imu.options.sample_rate_hz = int(kImuHz);
  devices.push_back(hw::OpenDevice(imu, Sensor("imu0", rig::SensorKind::kImu), &mpu));
  hw::Vlp16UdpOptions lo;
  lo.bind_address = "127.0.0.1", lo.device_address = "127.0.0.7";
  lo.data_port = hw::UdpSocket("127.0.0.1", 0).port(), lo.position_port = hw::UdpSocket("127.0.0.1", 0).port();
  lo.assembler.sensor = "lidar0";
  devices.push_back(hw::OpenDevice(lo, Sensor("lidar0", rig::SensorKind::kLidar)));

  io::DatasetWriter writer((dir.path / "ds").string(), Description());
  writer.AddSequence({"rec", io::SequenceKind::kFlight, ""});
  hw::RecorderOptions o;
  o.sequence = "rec";
  o.sensors["imu0"].type = io::SensorType::kImu;
  o.sensors["lidar0"].type = io::SensorType::kLidar;
  o.duration_s = span;
  std::mutex log_mutex;
  std::vector<std::string> log;
  o.log = [&](const std::string& l) {
    std::lock_guard lock(log_mutex);
    if (l.find(" Hz, ") == std::string::npos) log.push_back(l);  // not the progress lines
  };
  const double load = LoadAvg1();
  hw::RecordResult result;
  std::unique_ptr<Watcher> watch;
  double cpu0 = 0, busy0 = 0;
  std::map<int, Task> before;
  Clock::time_point start;
  for (auto _ : state) {
    hw::UdpReplayOptions ro;
    ro.pcap = pcap;
    ro.source_address = lo.device_address, ro.destination_address = lo.bind_address;
    ro.ports = {{io::kVlp16DataPort, lo.data_port}};
    auto replay = BornDuring("lidar_replay", &labels, [&] { return std::make_unique<hw::UdpReplay>(ro); });  // sends from now on
    before = Tasks(), cpu0 = ProcessCpuS(), busy0 = MachineBusyS();
    start = Clock::now();
    watch = std::make_unique<Watcher>(start, span - 0.2, span, fakes);
    std::atomic<bool> stop{false};
    result = hw::Record(devices, writer, o, stop);
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  watch->Join();
  const double window = span - 0.2;
  const auto cpu = CpuByGroup(before, watch->tasks, window, labels, devices.size(), "capture", "frame_writers", watch->tid);
  ReportCpu(state, cpu, (watch->process_cpu_s - cpu0) / window, (watch->machine_busy_s - busy0) / window);
  const auto bytes = dir.Bytes();

  int64_t offered = 0, recorded = 0, dropped = 0, incomplete = 0, lost = 0;
  for (int cam = 0; cam < kCameras; ++cam) {
    const auto& s = result.sensors[size_t(cam)];
    const auto h = ParseHealth(s.health);
    const std::string c = CamName(cam) + "_";
    state.counters[c + "offered"] = double(watch->offered[size_t(cam)]);
    state.counters[c + "recorded"] = double(s.recorded);
    state.counters[c + "queue_drops"] = double(s.queue_drops);
    state.counters[c + "incomplete"] = double(h.incomplete);
    state.counters[c + "lost"] = double(h.lost);
    offered += watch->offered[size_t(cam)], recorded += s.recorded, dropped += s.queue_drops, incomplete += h.incomplete, lost += h.lost;
  }
  const auto& imu_s = result.sensors[kCameras];
  const auto& lidar_s = result.sensors[kCameras + 1];
  state.counters["offered_fps"] = double(offered) / span;
  state.counters["recorded_fps"] = double(recorded) / span;  // taken into the queues in the span, all cameras together
  // Written to the end (span + the queues' drain): the rate the writers sustain.
  state.counters["written_fps"] = double(recorded) / wall;
  state.counters["queue_drops"] = double(dropped);
  state.counters["incomplete"] = double(incomplete);
  state.counters["lost"] = double(lost);
  state.counters["sustained"] = dropped == 0 && incomplete == 0 && lost == 0 && double(offered) >= 0.99 * kCameras * g_rate_hz * span;
  if (g_writer_alone_fps > 0) {
    state.counters["writer_alone_fps"] = g_writer_alone_fps;
    state.counters["written_over_writer_alone"] = double(recorded) / wall / g_writer_alone_fps;
  }
  state.counters["imu_recorded"] = double(imu_s.recorded);
  state.counters["imu_expected"] = kImuHz * span;
  state.counters["lidar_recorded"] = double(lidar_s.recorded);
  state.counters["lidar_expected"] = kLidarHz * span;
  state.counters["drain_s"] = wall - span;  // after the span: the writers finishing their queues
  state.counters["GB_written"] = double(bytes) / 1e9;
  state.counters["loadavg_before"] = load;
  state.counters["span_s"] = span;
  state.counters["camera_hz"] = g_rate_hz;
  std::fprintf(stderr, "BM_Record: %s\n", result.write_error.empty() ? "no write error" : result.write_error.c_str());
  for (const auto& s : result.sensors)
    std::fprintf(stderr, "  %s: %lld recorded, %lld queue drops, %lld backwards, %lld silences; %s%s%s\n", s.sensor.c_str(),
                 static_cast<long long>(s.recorded), static_cast<long long>(s.queue_drops), static_cast<long long>(s.backwards),
                 static_cast<long long>(s.silences), s.health.c_str(), s.failure.empty() ? "" : "; FAILED: ", s.failure.c_str());
  for (size_t i = 0; i < log.size() && i < 30; ++i) std::fprintf(stderr, "  log: %s\n", log[i].c_str());
  if (log.size() > 30) std::fprintf(stderr, "  log: ... %zu lines more\n", log.size() - 30);
  for (const auto& [name, cores] : cpu) std::fprintf(stderr, "  cpu %-20s %.3f cores\n", name.c_str(), cores);
}
BENCHMARK(BM_Record)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

// --span_s=S (or PANOPTES_RECORD_SPAN_S): BM_Record's span (BM_TransportOnly's, at most 10 s);
// --rate_hz=R (or PANOPTES_RECORD_RATE_HZ): each camera's frame rate (30: the issue's).
int main(int argc, char** argv) {
  if (const char* e = std::getenv("PANOPTES_RECORD_SPAN_S")) g_span_s = std::atof(e);
  if (const char* e = std::getenv("PANOPTES_RECORD_RATE_HZ")) g_rate_hz = std::atof(e);
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--span_s=", 9) == 0) {
      g_span_s = std::atof(argv[i] + 9);
      continue;
    }
    if (std::strncmp(argv[i], "--rate_hz=", 10) == 0) {
      g_rate_hz = std::atof(argv[i] + 10);
      continue;
    }
    args.push_back(argv[i]);
  }
  if (!(g_span_s >= 1 && g_span_s <= 3600) || !(g_rate_hz >= 1 && g_rate_hz <= 100)) {
    std::fprintf(stderr, "record_bench: --span_s must be 1..3600 s, --rate_hz 1..100 Hz\n");
    return 2;
  }
  int n = int(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
