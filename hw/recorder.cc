#include "hw/recorder.h"

#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <thread>

#include "core/common/error.h"

namespace panoptes::hw {
namespace {

using Clock = std::chrono::steady_clock;

std::string Seconds(Clock::duration d) {
  char s[32];
  std::snprintf(s, sizeof s, "%.1f s", std::chrono::duration<double>(d).count());
  return s;
}

}  // namespace

// The first write error (a full disk): it stops the whole recording.
struct Recording::Failure {
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::string write_error;
  void Fail(const std::string& why) {
    std::lock_guard lock(mutex);
    if (write_error.empty()) write_error = why;
    failed = true;
  }
};

namespace {

// One camera's frames, encoded and written off the capture thread, in arrival order.
class FrameWriter {
 public:
  FrameWriter(io::DatasetWriter& w, const std::string& sequence, size_t capacity, Recording::Failure& shared)
      : w_(w), sequence_(sequence), capacity_(capacity), shared_(shared), thread_([this] { Run(); }) {}
  ~FrameWriter() {
    {
      std::lock_guard lock(mutex_);
      closing_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  bool Push(rig::ImageFrame frame) {  // false: the queue is full
    {
      std::lock_guard lock(mutex_);
      if (queue_.size() >= capacity_) return false;
      queue_.push_back(std::move(frame));
    }
    cv_.notify_one();
    return true;
  }

 private:
  void Run() {
    for (;;) {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;
      rig::ImageFrame f = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      if (shared_.failed) continue;  // drain without writing after a write error
      try {
        w_.Write(sequence_, f);
      } catch (const std::exception& e) {
        shared_.Fail(e.what());
      }
    }
  }
  io::DatasetWriter& w_;
  std::string sequence_;
  size_t capacity_;
  Recording::Failure& shared_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<rig::ImageFrame> queue_;
  bool closing_ = false;
  std::thread thread_;
};

}  // namespace

// One sensor's part of the recording: its measurements in time order, frames through their
// writer thread, IMU samples in batches, sensor.yaml at the first and again at the end.
class Recording::Sink {
 public:
  Sink(std::string sensor, io::DatasetWriter& w, const RecorderOptions& o, Failure& shared) : w_(w), o_(o), shared_(shared) {
    s_.sensor = std::move(sensor);
  }
  void Take(rig::Measurement& m);
  void Close();  // every queued frame and sample written, sensor.yaml with the rate measured
  SensorSummary& summary() { return s_; }
  int64_t recorded() const { return recorded_; }
  int64_t dropped() const { return dropped_; }
  // The host's receive time less the rig time of the last measurement: the latency the clock
  // model puts between them (INT64_MIN: none yet, or no host time).
  int64_t lag_ns() const { return lag_ns_; }

 private:
  void FlushImu();
  void Describe(const rig::Measurement* first);  // sensor.yaml: at the first measurement, then at the end (nullptr)
  void WriteOrFail(const std::function<void()>& write);
  io::DatasetWriter& w_;
  const RecorderOptions& o_;
  Failure& shared_;
  SensorSummary s_;
  std::atomic<int64_t> recorded_{0}, dropped_{0}, lag_ns_{INT64_MIN};
  std::unique_ptr<FrameWriter> frames_;
  std::vector<rig::ImuSample> imu_;
  Clock::time_point imu_since_;
  bool back_episode_ = false, drop_episode_ = false, closed_ = false;
  io::SensorYaml info_;
};

void Recording::Sink::WriteOrFail(const std::function<void()>& write) {
  try {
    write();
  } catch (const std::exception& e) {
    shared_.Fail(e.what());
  }
}

void Recording::Sink::FlushImu() {
  if (imu_.empty()) return;
  WriteOrFail([&] { w_.Write(o_.sequence, s_.sensor, imu_); });
  imu_.clear();
}

void Recording::Sink::Describe(const rig::Measurement* first) {
  const auto it = o_.sensors.find(s_.sensor);
  io::SensorYaml info = it != o_.sensors.end() ? it->second : io::SensorYaml{};
  if (first) {
    if (const auto* f = std::get_if<rig::ImageFrame>(&first->data)) info.width = f->image.cols, info.height = f->image.rows;
    info_ = info;
  } else {
    info = info_;
    if (s_.recorded > 1 && s_.last_rig_ns > s_.first_rig_ns) info.rate_hz = double(s_.recorded - 1) * 1e9 / double(s_.last_rig_ns - s_.first_rig_ns);
  }
  WriteOrFail([&] { w_.AddSensor(o_.sequence, s_.sensor, info); });
}

void Recording::Sink::Take(rig::Measurement& m) {
  if (shared_.failed) return;
  const int64_t t = m.stamp.rig_ns;
  if (s_.recorded == 0) Describe(&m);
  if (m.stamp.host_ns >= 0) lag_ns_ = m.stamp.host_ns - t;
  if (s_.last_rig_ns >= 0 && t <= s_.last_rig_ns) {
    ++s_.backwards, ++dropped_;
    if (!back_episode_)
      o_.log(s_.sensor + ": time went back " + std::to_string((s_.last_rig_ns - t) / 1000) + " us (device " + std::to_string(m.stamp.device_ns) +
             " ns): dropped, never reordered");
    back_episode_ = true;
    return;
  }
  back_episode_ = false;
  if (auto* f = std::get_if<rig::ImageFrame>(&m.data)) {
    if (!frames_) frames_ = std::make_unique<FrameWriter>(w_, o_.sequence, o_.frame_queue, shared_);
    if (!frames_->Push(std::move(*f))) {
      ++s_.queue_drops, ++dropped_;
      if (!drop_episode_) o_.log(s_.sensor + ": frames dropped: the writer is " + std::to_string(o_.frame_queue) + " frames behind");
      drop_episode_ = true;
      return;
    }
    drop_episode_ = false;
  } else if (auto* i = std::get_if<rig::ImuSample>(&m.data)) {
    if (imu_.empty()) imu_since_ = Clock::now();
    imu_.push_back(*i);
    if (imu_.size() >= 200 || Clock::now() - imu_since_ > std::chrono::milliseconds(250)) FlushImu();
  } else if (auto* l = std::get_if<rig::LidarScan>(&m.data)) {
    l->sensor = s_.sensor;
    WriteOrFail([&] { w_.Write(o_.sequence, *l); });
  } else if (auto* r = std::get_if<rig::RangeReading>(&m.data)) {
    r->sensor = s_.sensor;
    WriteOrFail([&] { w_.Write(o_.sequence, *r); });
  }
  if (s_.first_rig_ns < 0) s_.first_rig_ns = t;
  s_.last_rig_ns = t;
  ++s_.recorded, ++recorded_;
}

void Recording::Sink::Close() {
  if (closed_) return;
  closed_ = true;
  FlushImu();
  frames_.reset();  // every queued frame written
  if (s_.recorded > 0 && !shared_.failed) Describe(nullptr);
}

Recording::Recording(io::DatasetWriter& writer, RecorderOptions options, const std::vector<std::string>& sensors)
    : writer_(writer), o_(std::move(options)), failure_(std::make_unique<Failure>()) {
  for (const auto& name : sensors) sinks_.push_back(std::make_unique<Sink>(name, writer_, o_, *failure_));
}

Recording::~Recording() {
  if (!finished_) Finish();
}

Recording::Sink& Recording::sink(const std::string& sensor) {
  for (auto& s : sinks_)
    if (s->summary().sensor == sensor) return *s;
  PANOPTES_CHECK_MSG(false, "recording: no sensor " << sensor);
  std::abort();
}

void Recording::Take(rig::Measurement m) { sink(m.sensor).Take(m); }

bool Recording::failed() const { return failure_->failed; }

RecordResult Recording::Finish() {
  if (finished_) return result_;  // the first call's result, again
  finished_ = true;
  for (auto& s : sinks_) {
    s->Close();
    result_.sensors.push_back(s->summary());
  }
  result_.write_error = failure_->write_error;
  try {
    writer_.Finish();
  } catch (const std::exception& e) {
    if (result_.write_error.empty()) result_.write_error = e.what();
  }
  return result_;
}

namespace {

// One device's capture loop into its sensor's sink: started, read until the recording stops,
// its faults counted and named, stopped (its last measurements taken).
class Capture {
 public:
  Capture(Device& d, Recording::Sink& sink, const RecorderOptions& o, const std::function<bool()>& done)
      : d_(d), sink_(sink), o_(o), done_(done) {}
  void Run();

 private:
  void Loop();  // Run's body
  Device& d_;
  Recording::Sink& sink_;
  const RecorderOptions& o_;
  const std::function<bool()>& done_;
};

void Capture::Run() {
  SensorSummary& s_ = sink_.summary();
  try {
    Loop();
  } catch (const std::exception& e) {  // never through the thread: the device is given up, named
    s_.failure = e.what();
    o_.log(s_.sensor + ": given up: " + s_.failure);
  }
  sink_.Close();
  s_.health = d_.Health();
}

void Capture::Loop() {
  SensorSummary& s_ = sink_.summary();
  try {
    d_.Start();
  } catch (const std::exception& e) {
    s_.failure = e.what();
    o_.log(s_.sensor + ": cannot start: " + s_.failure);
    return;
  }
  auto last = Clock::now();
  Clock::duration interval{0};  // between the last two measurements: a 1 Hz camera is not silent after 1 s
  bool silent = false;
  int errors_in_a_row = 0;
  while (!done_()) {
    std::optional<rig::Measurement> m;
    try {
      m = d_.Next(std::chrono::milliseconds(100));
      errors_in_a_row = 0;
    } catch (const std::exception& e) {
      ++s_.errors;
      o_.log(s_.sensor + ": " + e.what());
      if (++errors_in_a_row >= o_.max_errors) {
        s_.failure = e.what();
        o_.log(s_.sensor + ": given up after " + std::to_string(errors_in_a_row) + " errors in a row; the other devices go on");
        break;
      }
      continue;
    }
    const auto now = Clock::now();
    if (!m) {
      if (!silent && now - last >= std::max<Clock::duration>(o_.silence, 3 * interval)) {
        silent = true;
        ++s_.silences;
        o_.log(s_.sensor + ": silent for " + Seconds(now - last) + "; the other devices go on");
      }
      continue;
    }
    if (silent) o_.log(s_.sensor + ": answering again after " + Seconds(now - last));
    silent = false;
    if (s_.recorded > 0) interval = now - last;
    last = now;
    sink_.Take(*m);
  }
  try {
    d_.Stop();
    for (auto& m : d_.Finish()) sink_.Take(m);  // a lidar's last revolution
  } catch (const std::exception& e) {
    o_.log(s_.sensor + ": stop: " + e.what());
  }
}

}  // namespace

RecordResult Record(std::vector<std::unique_ptr<Device>>& devices, io::DatasetWriter& writer, const RecorderOptions& o,
                    const std::atomic<bool>& stop) {
  std::vector<std::string> sensors;
  for (const auto& d : devices) sensors.push_back(d->sensor());
  Recording recording(writer, o, sensors);
  // A duration beyond ~30 years is "until stopped" (and no overflow).
  const bool timed = o.duration_s > 0 && o.duration_s < 1e9;
  const Clock::time_point end = timed ? Clock::now() + std::chrono::microseconds(int64_t(o.duration_s * 1e6)) : Clock::time_point::max();
  const std::function<bool()> done = [&] { return stop || recording.failed() || Clock::now() >= end; };
  std::vector<std::unique_ptr<Capture>> captures;
  std::vector<Recording::Sink*> sinks;
  for (auto& d : devices) {
    sinks.push_back(&recording.sink(d->sensor()));
    captures.push_back(std::make_unique<Capture>(*d, *sinks.back(), recording.options(), done));
  }
  std::vector<std::thread> threads;
  std::atomic<size_t> running{captures.size()};
  for (auto& c : captures)
    threads.emplace_back([&, c = c.get()] {
      c->Run();
      --running;
    });
  // Progress: one line per sensor: its rate over the last interval, counts, the clock's lag.
  std::vector<int64_t> before(sinks.size(), 0);
  auto tick = Clock::now();
  while (running > 0 && !done()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = Clock::now();
    if (now - tick < o.progress_every) continue;
    const double dt = std::chrono::duration<double>(now - tick).count();
    for (size_t i = 0; i < sinks.size(); ++i) {
      const Recording::Sink& c = *sinks[i];
      const int64_t n = c.recorded(), lag = c.lag_ns();
      char line[160];
      std::snprintf(line, sizeof line, "%s: %.1f Hz, %lld recorded, %lld dropped", devices[i]->sensor().c_str(), double(n - before[i]) / dt,
                    static_cast<long long>(n), static_cast<long long>(c.dropped()));
      std::string text = line;
      if (lag != INT64_MIN) {
        std::snprintf(line, sizeof line, ", host - rig %.3f ms", double(lag) * 1e-6);
        text += line;
      }
      o.log(text);
      before[i] = n;
    }
    tick = now;
  }
  for (auto& t : threads) t.join();
  return recording.Finish();
}

}  // namespace panoptes::hw
