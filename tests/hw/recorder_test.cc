// The recorder against scripted devices: what it records reads back as recorded (frames bit for
// bit, every IMU sample and reading); a silent device is named once while the others go on; a
// rig time going back is dropped and counted, never reordered; a device that keeps failing is
// given up alone; a full disk stops the recording with one error and leaves what was written
// readable.
#include "hw/recorder.h"

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"
#include "core/io/dataset_check.h"

namespace panoptes::hw {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Measurements every `period` of real time; `script(k)` makes the k-th (nullopt: silence then);
// throws what `fail(k)` says.
class ScriptedDevice : public Device {
 public:
  ScriptedDevice(std::string sensor, std::chrono::microseconds period, std::function<std::optional<rig::Measurement>(int64_t)> script)
      : Device(std::move(sensor), 0), period_(period), script_(std::move(script)) {}
  void Start() override { start_ = Clock::now(); }
  void Stop() override {}
  std::optional<rig::Measurement> Next(std::chrono::milliseconds timeout) override {
    const auto due = start_ + k_ * period_;
    const auto deadline = Clock::now() + timeout;
    if (due > deadline) {
      std::this_thread::sleep_until(deadline);
      return std::nullopt;
    }
    std::this_thread::sleep_until(due);
    auto m = script_(k_++);
    if (m) m->sensor = sensor();
    return m;
  }
  std::string Health() const override { return std::to_string(k_) + " scripted"; }

 private:
  std::chrono::microseconds period_;
  std::function<std::optional<rig::Measurement>(int64_t)> script_;
  Clock::time_point start_;
  int64_t k_ = 0;
};

constexpr int64_t kT0 = 1'800'000'000'000'000'000;

cv::Mat Frame(int64_t k) {
  cv::Mat m(24, 32, CV_16UC1);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) m.at<uint16_t>(r, c) = uint16_t(k * 977 + r * 32 + c);
  return m;
}

std::unique_ptr<Device> Camera(int64_t frames = -1) {
  return std::make_unique<ScriptedDevice>("cam0", std::chrono::milliseconds(20), [frames](int64_t k) -> std::optional<rig::Measurement> {
    if (frames >= 0 && k >= frames) return std::nullopt;
    rig::ImageFrame f{kT0 + k * 20'000'000, "cam0", Frame(k), {}};
    f.meta.frame_counter = k;
    return rig::Measurement{"cam0", {-1, f.t_ns, f.t_ns}, f};
  });
}

std::unique_ptr<Device> Imu(std::function<int64_t(int64_t)> t_of = [](int64_t k) { return kT0 + k * 5'000'000; }) {
  return std::make_unique<ScriptedDevice>("imu0", std::chrono::milliseconds(5), [t_of](int64_t k) -> std::optional<rig::Measurement> {
    rig::ImuSample s;
    s.t_ns = t_of(k);
    s.gyro = Eigen::Vector3d(0.001 * double(k), 0, 0);
    s.accel = Eigen::Vector3d(0, 0, 9.81);
    return rig::Measurement{"imu0", {-1, s.t_ns, s.t_ns}, s};
  });
}

std::unique_ptr<Device> Range(int64_t answers) {
  return std::make_unique<ScriptedDevice>("range0", std::chrono::milliseconds(20), [answers](int64_t k) -> std::optional<rig::Measurement> {
    if (k >= answers) return std::nullopt;  // stops answering
    rig::RangeReading r;
    r.t_ns = kT0 + k * 20'000'000;
    r.range_m = 3 + 0.01 * double(k);
    r.valid = true;
    return rig::Measurement{"range0", {-1, r.t_ns, r.t_ns}, r};
  });
}

struct Session {
  std::string dir;
  io::DatasetWriter writer;
  std::vector<std::string> lines;
  std::mutex mutex;
  explicit Session(const std::string& name) : dir(Fresh(name)), writer(dir, Description()) {
    writer.AddSequence({"seq", io::SequenceKind::kFlight, ""});
  }
  static std::string Fresh(const std::string& name) {
    static const pid_t test_process = ::getpid();  // a forked child names the parent's folder
    const auto d = fs::temp_directory_path() / ("panoptes_rec_" + name + "_" + std::to_string(test_process));
    fs::remove_all(d);
    return d.string();
  }
  static io::DatasetDescription Description() {
    io::DatasetDescription d;
    d.reference = "cam0";
    return d;
  }
  RecordResult Go(std::vector<std::unique_ptr<Device>> devices, double seconds) {
    RecorderOptions o;
    o.sequence = "seq";
    o.sensors["cam0"].band = "lwir";
    o.sensors["imu0"].type = io::SensorType::kImu;
    o.sensors["range0"].type = io::SensorType::kRangefinder;
    o.sensors["range0"].range_sigma_m = 0.002;
    o.duration_s = seconds;
    o.silence = std::chrono::milliseconds(300);
    // A progress line every 250 ms: several within the tests' 1 s recordings (at the default
    // 1 s, whether the one line came before the end was a race).
    o.progress_every = std::chrono::milliseconds(250);
    o.log = [this](const std::string& l) {
      std::lock_guard lock(mutex);
      lines.push_back(l);
    };
    std::atomic<bool> stop{false};
    return Record(devices, writer, o, stop);
  }
  int Lines(const std::string& what) {
    int n = 0;
    for (const auto& l : lines) n += l.find(what) != std::string::npos;
    return n;
  }
};

TEST(Recorder, RecordsEveryDeviceAsItCame) {
  Session run("basic");
  std::vector<std::unique_ptr<Device>> d;
  d.push_back(Camera());
  d.push_back(Imu());
  d.push_back(Range(1000));
  const auto r = run.Go(std::move(d), 1.0);
  EXPECT_EQ(r.write_error, "");
  io::DatasetReader reader(run.dir);
  const auto frames = reader.Frames("seq", "cam0");
  ASSERT_EQ(int64_t(frames.size()), r.sensors[0].recorded);
  EXPECT_GE(frames.size(), 40u);  // 50 Hz for 1 s, less the scheduler's slack
  for (const auto& f : frames) {
    const int64_t k = (f.t_ns - kT0) / 20'000'000;
    EXPECT_EQ(f.meta.frame_counter, k);
    const cv::Mat img = cv::imread(f.path, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(cv::norm(img, Frame(k), cv::NORM_INF), 0) << f.path;
  }
  const auto imu = reader.Imu("seq", "imu0");
  EXPECT_EQ(int64_t(imu.size()), r.sensors[1].recorded);
  for (size_t i = 0; i < imu.size(); ++i) EXPECT_EQ(imu[i].t_ns, kT0 + int64_t(i) * 5'000'000);
  EXPECT_EQ(int64_t(reader.Ranges("seq", "range0").size()), r.sensors[2].recorded);
  const auto sensors = reader.Sensors("seq");  // sizes from the frames, rates measured
  EXPECT_EQ(sensors.at("cam0").width, 32);
  EXPECT_NEAR(sensors.at("cam0").rate_hz, 50, 0.01);
  EXPECT_NEAR(sensors.at("imu0").rate_hz, 200, 0.01);
  for (const auto& s : r.sensors) EXPECT_EQ(s.backwards + s.queue_drops + s.silences + s.errors, 0) << s.sensor;
  EXPECT_GT(run.Lines("cam0: "), 0);  // progress lines
  fs::remove_all(run.dir);
}

TEST(Recorder, SilentDeviceIsNamedOnceAndTheOthersGoOn) {
  Session run("silent");
  std::vector<std::unique_ptr<Device>> d;
  d.push_back(Camera());
  d.push_back(Imu());
  d.push_back(Range(10));  // 0.2 s, then nothing
  const auto r = run.Go(std::move(d), 1.2);
  EXPECT_EQ(r.sensors[2].recorded, 10);
  EXPECT_EQ(r.sensors[2].silences, 1);
  EXPECT_EQ(run.Lines("range0: silent for"), 1);
  EXPECT_GE(r.sensors[1].recorded, 180);  // the IMU went on: 200 Hz for 1.2 s
  fs::remove_all(run.dir);
}

TEST(Recorder, TimeGoingBackIsDroppedNeverReordered) {
  Session run("back");
  std::vector<std::unique_ptr<Device>> d;
  // Samples 50..59 stamped 100 ms early: a device clock stepping back.
  d.push_back(Imu([](int64_t k) { return kT0 + k * 5'000'000 - (k >= 50 && k < 60 ? 100'000'000 : 0); }));
  const auto r = run.Go(std::move(d), 0.6);
  EXPECT_EQ(r.sensors[0].backwards, 10);  // the ten early ones; sample 60 is after sample 49 again
  EXPECT_EQ(run.Lines("imu0: time went back"), 1);
  const auto imu = io::DatasetReader(run.dir).Imu("seq", "imu0");  // strictly increasing, or it throws
  EXPECT_EQ(int64_t(imu.size()), r.sensors[0].recorded);
  fs::remove_all(run.dir);
}

TEST(Recorder, FailingDeviceIsGivenUpAlone) {
  Session run("fail");
  std::vector<std::unique_ptr<Device>> d;
  d.push_back(std::make_unique<ScriptedDevice>("range0", std::chrono::milliseconds(5), [](int64_t) -> std::optional<rig::Measurement> {
    throw InputError("/dev/ttyUSB0", "read failed: Input/output error");
  }));
  d.push_back(Imu());
  const auto r = run.Go(std::move(d), 0.5);
  EXPECT_NE(r.sensors[0].failure.find("Input/output error"), std::string::npos);
  EXPECT_EQ(r.sensors[0].errors, 20);
  EXPECT_EQ(run.Lines("range0: given up"), 1);
  EXPECT_GE(r.sensors[1].recorded, 80);
  fs::remove_all(run.dir);
}

// A full disk (RLIMIT_FSIZE in a child): the recording stops with one error naming the file; the
// dataset reads back with what was written before it.
TEST(Recorder, FullDiskStopsWithOneErrorAndKeepsWhatWasWritten) {
  const std::string dir = Session::Fresh("full");
  const std::string message = dir + ".message";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    int code = 1;
    {
      Session run("full");
      const rlimit limit{20'000, 20'000};  // any file: the IMU's data.csv reaches it in about 1.5 s
      ::setrlimit(RLIMIT_FSIZE, &limit);
      std::vector<std::unique_ptr<Device>> d;
      d.push_back(Camera());
      d.push_back(Imu());
      const auto r = run.Go(std::move(d), 3.0);
      std::ofstream(message) << r.write_error;
      code = r.write_error.empty() ? 1 : 0;
    }
    ::_exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "no write error reported";
  std::ifstream f(message);
  const std::string why((std::istreambuf_iterator<char>(f)), {});
  EXPECT_NE(why.find("File too large"), std::string::npos) << why;
  io::DatasetReader reader(dir);
  EXPECT_GT(reader.Frames("seq", "cam0").size(), 0u);
  EXPECT_NO_THROW(io::CheckDataset(dir, /*decode_images=*/true));
  fs::remove_all(dir);
  fs::remove(message);
}

}  // namespace
}  // namespace panoptes::hw
