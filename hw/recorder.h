// The recorder behind `panoptes record`: every device on its own capture thread, writing one
// sequence through io::DatasetWriter (readable at every moment: docs/formats.md). Capture never
// waits for PNG encoding: each camera's frames go through a bounded queue to its own writer
// thread (a full queue drops the frame, counted and named, rather than stalling the device);
// IMU samples are written in batches. Faults are named on one line each and never hidden: a
// device silent for `silence` or three of its intervals (the others go on; the gap stays in the
// data), a rig time that goes
// back (the measurement dropped and counted, never reordered), a device error (counted; after
// `max_errors` in a row the device is given up), a write error such as a full disk (the whole
// recording stops; what was written before it stays readable).
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/io/dataset.h"
#include "hw/device.h"

namespace panoptes::hw {

struct RecorderOptions {
  std::string sequence;  // already added to the writer
  // Each device's sensor.yaml, written at its first measurement (a camera's size from its first
  // frame) and again at the end with the rate measured; a device that recorded nothing leaves no
  // folder, so the dataset reads back whatever failed.
  std::map<std::string, io::SensorYaml> sensors;
  double duration_s = 0;  // 0: until stopped
  std::chrono::milliseconds silence{1000};  // or 3 intervals of the device's, if longer
  std::chrono::milliseconds progress_every{1000};
  size_t frame_queue = 64;  // per camera
  int max_errors = 20;
  std::function<void(const std::string&)> log = [](const std::string&) {};
};

struct SensorSummary {
  std::string sensor;
  int64_t recorded = 0;
  int64_t backwards = 0;    // dropped: rig time not after the previous measurement's
  int64_t queue_drops = 0;  // frames dropped: the writer was behind
  int64_t silences = 0, errors = 0;
  int64_t first_rig_ns = -1, last_rig_ns = -1;
  std::string health;   // the device's own counts at the end
  std::string failure;  // why the device was given up ("" if it was not)
};

struct RecordResult {
  std::vector<SensorSummary> sensors;
  std::string write_error;  // the error that stopped the recording ("" if none)
};

// One sequence being written: each sensor's measurements through its own writer (frames on a
// writer thread behind a bounded queue, IMU samples in batches), the faults above counted.
// What `record` and `live --record` write. Take for one sensor comes from one thread at a time
// (different sensors: any threads). A write error stops it (failed(); what was written before
// stays readable).
class Recording {
 public:
  struct Failure;
  class Sink;
  // `sensors`: the names the measurements will carry (each gets its folder at its first).
  Recording(io::DatasetWriter& writer, RecorderOptions options, const std::vector<std::string>& sensors);
  ~Recording();  // Finish, if not yet
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;
  void Take(rig::Measurement m);  // InternalError for a sensor not named at construction
  bool failed() const;
  // Every queued frame and sample written, each sensor.yaml with its measured rate, the
  // writer finished; a second call returns the first's result. The summaries' device fields
  // (silences, errors, health) are the caller's: `record`'s capture loops fill them, `live`
  // prints its devices' health from its live source instead.
  RecordResult Finish();
  Sink& sink(const std::string& sensor);
  const RecorderOptions& options() const { return o_; }

 private:
  io::DatasetWriter& writer_;
  RecorderOptions o_;
  std::unique_ptr<Failure> failure_;
  std::vector<std::unique_ptr<Sink>> sinks_;
  bool finished_ = false;
  RecordResult result_;
};

// Records until the duration passes, `stop` is set, or every device has been given up.
// `devices` are started here and stopped before it returns.
RecordResult Record(std::vector<std::unique_ptr<Device>>& devices, io::DatasetWriter& writer, const RecorderOptions& options,
                    const std::atomic<bool>& stop);

}  // namespace panoptes::hw
