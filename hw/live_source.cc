#include "hw/live_source.h"

#include <sstream>

#include "core/common/error.h"

namespace panoptes::hw {

bool LiveSourceOptions::IsValid(std::string* why) const {
  if (window.count() < 0 || window.count() > 10000) return *why = "the reorder window must be within 0..10000 ms", false;
  if (idle_end.count() < 0) return *why = "idle_end must be >= 0", false;
  if (max_queued < 16) return *why = "max_queued must be >= 16", false;
  return true;
}

LiveSource::LiveSource(std::vector<std::unique_ptr<Device>> devices, LiveSourceOptions o) : o_(std::move(o)), devices_(std::move(devices)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), "live source", why);
  PANOPTES_INPUT_CHECK(!devices_.empty(), "live source", "no device to stream");
  last_heard_.assign(devices_.size(), {});
  for (size_t k = 0; k < devices_.size(); ++k) threads_.emplace_back([this, k] { Capture(k); });
}

LiveSource::~LiveSource() {
  Stop();
  for (auto& t : threads_) t.join();
}

void LiveSource::Stop() {
  stop_ = true;
  changed_.notify_all();
}

void LiveSource::Push(rig::Measurement m) {
  std::lock_guard lock(mutex_);
  newest_ns_ = std::max(newest_ns_, m.stamp.rig_ns);
  const int64_t t = m.stamp.rig_ns;
  queue_.push({t, order_++, std::move(m)});
  if (queue_.size() > o_.max_queued) {  // drop the oldest camera frame (the oldest entry where there is none)
    std::vector<Queued> older;
    while (!queue_.empty() && !std::holds_alternative<rig::ImageFrame>(queue_.top().m.data))
      older.push_back(std::move(const_cast<Queued&>(queue_.top()))), queue_.pop();
    const rig::Measurement& victim = queue_.empty() ? older.front().m : queue_.top().m;
    ++dropped_by_sensor_[victim.sensor];
    ++dropped_;
    if (queue_.empty()) older.erase(older.begin());
    else queue_.pop();
    for (auto& q : older) queue_.push(std::move(q));
  }
  changed_.notify_all();
}

// No exception leaves the thread: a device that fails ends, its error printed as a warning.
void LiveSource::Capture(size_t k) {
  Device& d = *devices_[k];
  try {
    d.Start();
    while (!stop_)
      if (auto m = d.Next(std::chrono::milliseconds(50))) {
        {
          std::lock_guard lock(mutex_);
          last_heard_[k] = std::chrono::steady_clock::now();
        }
        Push(std::move(*m));
      }
    d.Stop();
    for (auto& m : d.Finish()) Push(std::move(m));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "panoptes: warning: %s: %s (the device has ended)\n", d.sensor().c_str(), e.what());
    try {
      d.Stop();
    } catch (...) {
    }
  } catch (...) {
    std::fprintf(stderr, "panoptes: warning: %s: an unknown error (the device has ended)\n", d.sensor().c_str());
  }
  std::lock_guard lock(mutex_);
  ++ended_;
  changed_.notify_all();
}

std::optional<rig::Measurement> LiveSource::Next() {
  std::unique_lock lock(mutex_);
  const int64_t window = std::chrono::duration_cast<std::chrono::nanoseconds>(o_.window).count();
  for (;;) {
    const bool all_ended = ended_ == devices_.size();
    if (!queue_.empty() && (all_ended || queue_.top().rig_ns <= newest_ns_ - window)) {
      rig::Measurement m = std::move(const_cast<Queued&>(queue_.top()).m);
      queue_.pop();
      return m;
    }
    if (all_ended) return std::nullopt;
    changed_.wait_for(lock, std::chrono::milliseconds(20));
    // Every device that has spoken silent for idle_end (and one at least has): the stream is over.
    if (o_.idle_end.count() > 0 && !stop_) {
      const auto now = std::chrono::steady_clock::now();
      bool any = false, all_idle = true;
      for (const auto& t : last_heard_) {
        if (t == std::chrono::steady_clock::time_point{}) continue;
        any = true;
        all_idle &= now - t > o_.idle_end;
      }
      if (any && all_idle) stop_ = true;
    }
  }
}

bool LiveSource::Behind() const {
  std::lock_guard lock(mutex_);
  const int64_t window = std::chrono::duration_cast<std::chrono::nanoseconds>(o_.window).count();
  return !queue_.empty() && (ended_ == devices_.size() || queue_.top().rig_ns <= newest_ns_ - window);
}

std::vector<std::string> LiveSource::Health() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out;
  for (const auto& d : devices_) {
    std::ostringstream os;
    os << d->sensor() << ": " << d->Health();
    if (const auto it = dropped_by_sensor_.find(d->sensor()); it != dropped_by_sensor_.end()) os << ", " << it->second << " dropped by the live queue";
    out.push_back(os.str());
  }
  return out;
}

}  // namespace panoptes::hw
