// A sensor's clock against the host's (issue 19): host = device + offset + drift * (device -
// device_ref), estimated online from (device timestamp, host receive time) pairs. The receive
// latency is never negative and is often near its minimum, so the lower envelope of host -
// device is the clock offset (Olson 2010, "A passive solution to the sensor synchronization
// problem"): the window is split by device time into buckets, each bucket's minimum of host -
// device is a point of the envelope, and a least-squares line through those points gives the
// offset and the drift; its RMS residual is reported (what a mapped timestamp is good to, on
// top of the latency's floor). A sensor that gives no device time is stamped host receive time
// minus its configured latency (HostMinusLatency).
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <utility>

namespace panoptes::rig {

struct ClockSyncOptions {
  int64_t window_ns = 30'000'000'000;  // pairs older than this (device time) are dropped
  int buckets = 16;                    // envelope points over the window
  int64_t min_span_ns = 2'000'000'000;  // the drift is fitted once the pairs span this much
  // A drift beyond this is refused: a clock reset or a unit mistake, not a crystal (< 100 ppm).
  double max_drift_ppm = 10'000;
  // The receive latency's spread that a fit over a short span may show as slope (a camera frame's
  // transfer and the host's scheduling): the drift limit is widened by it / the span.
  int64_t latency_jitter_ns = 100'000'000;
  bool IsValid(std::string* why) const;
};

class ClockSync {
 public:
  explicit ClockSync(ClockSyncOptions options = {});
  // One pair; device times must not go backwards (InputError otherwise: a device clock reset
  // is a new stream). Refits the line; a pair the fit refuses (InputError) is not kept.
  void Add(int64_t device_ns, int64_t host_ns);
  // A line needs pairs over min_span_ns in at least two buckets; before that ToHost uses the
  // smallest host - device seen (offset only, drift 0).
  bool Ready() const { return ready_; }
  int64_t ToHost(int64_t device_ns) const;
  double offset_ns() const { return double(base_ns_) + offset_rel_ns_; }  // at device_ref_ns() (to a double's precision)
  int64_t device_ref_ns() const { return device_ref_ns_; }
  double drift_ppm() const { return drift_ * 1e6; }
  double residual_ns() const { return residual_ns_; }  // RMS of the envelope points about the line
  size_t pairs() const { return pairs_.size(); }

 private:
  void Fit();
  ClockSyncOptions o_;
  std::deque<std::pair<int64_t, int64_t>> pairs_;  // (device, host - device - base)
  bool ready_ = false;
  int64_t base_ns_ = 0;  // the first pair's host - device: a realtime host and a boot-time device differ by ~1.7e18 ns
  int64_t device_ref_ns_ = 0;
  double offset_rel_ns_ = 0, drift_ = 0, residual_ns_ = 0;
};

// A sensor without its own timestamps: the host's receive time less the sensor's latency.
constexpr int64_t HostMinusLatency(int64_t host_ns, int64_t latency_ns) { return host_ns - latency_ns; }

}  // namespace panoptes::rig
