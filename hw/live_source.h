// The drivers as one rig::MeasurementSource (issue 19's seam, the live side; `panoptes live`):
// a capture thread per hw::Device, their measurements merged in rig-time order within a
// reorder window. Each device's own stream is in order; devices differ by their latency, so a
// measurement is given once the newest rig time any device delivered is `window` past it, or
// once every device has ended. The stream ends on Stop() (any thread: a signal's watcher),
// after `idle_end` of silence from every device that has spoken (an emulated sequence over), or
// when every device has failed. Bounded: past `max_queued` waiting measurements the oldest
// camera frame is dropped and counted.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <queue>
#include <string>
#include <thread>
#include <vector>

#include "core/rig/source.h"
#include "hw/device.h"

namespace panoptes::hw {

struct LiveSourceOptions {
  std::chrono::milliseconds window{60};
  std::chrono::milliseconds idle_end{2000};  // 0: never (until Stop)
  size_t max_queued = 4096;
  bool IsValid(std::string* why) const;
};

class LiveSource : public rig::MeasurementSource {
 public:
  // Starts every device. They are stopped (and their last measurements given) when the stream ends.
  LiveSource(std::vector<std::unique_ptr<Device>> devices, LiveSourceOptions options = {});
  ~LiveSource() override;
  LiveSource(const LiveSource&) = delete;
  LiveSource& operator=(const LiveSource&) = delete;
  std::optional<rig::Measurement> Next() override;  // blocks until one is due or the stream ends
  void Stop();
  // Whether the next measurement is already due (the consumer is behind the devices: a live
  // view takes it in without rendering, and renders once it has caught up).
  bool Behind() const;
  // One line per device: its driver's Health() and the frames this source dropped. After the
  // stream has ended (Next gave nullopt): the drivers' counts are their capture threads'.
  std::vector<std::string> Health() const;
  int64_t dropped() const { return dropped_; }

 private:
  struct Queued {
    int64_t rig_ns;
    uint64_t order;  // ties: arrival
    rig::Measurement m;
    bool operator>(const Queued& o) const { return rig_ns != o.rig_ns ? rig_ns > o.rig_ns : order > o.order; }
  };
  void Capture(size_t k);
  void Push(rig::Measurement m);

  LiveSourceOptions o_;
  std::vector<std::unique_ptr<Device>> devices_;
  std::vector<std::thread> threads_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::priority_queue<Queued, std::vector<Queued>, std::greater<Queued>> queue_;
  uint64_t order_ = 0;
  int64_t newest_ns_ = INT64_MIN;
  std::atomic<bool> stop_{false};
  size_t ended_ = 0;
  std::vector<std::chrono::steady_clock::time_point> last_heard_;  // per device; epoch: never
  std::map<std::string, int64_t> dropped_by_sensor_;
  std::atomic<int64_t> dropped_{0};
};

}  // namespace panoptes::hw
