#include "core/rig/clock.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/common/error.h"

namespace panoptes::rig {

bool ClockSyncOptions::IsValid(std::string* why) const {
  if (window_ns <= 0) return *why = "window_ns must be > 0", false;
  if (buckets < 2) return *why = "buckets must be >= 2", false;
  if (!(max_drift_ppm > 0)) return *why = "max_drift_ppm must be > 0", false;
  if (latency_jitter_ns < 0) return *why = "latency_jitter_ns must be >= 0", false;
  if (min_span_ns <= 0 || min_span_ns > window_ns) return *why = "min_span_ns must be in (0, window_ns]", false;
  return true;
}

ClockSync::ClockSync(ClockSyncOptions options) : o_(options) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), "clock sync options", why);
}

void ClockSync::Add(int64_t device_ns, int64_t host_ns) {
  PANOPTES_INPUT_CHECK(pairs_.empty() || device_ns >= pairs_.back().first, "clock sync",
                       "device time went backwards (" << pairs_.back().first << " then " << device_ns << " ns)");
  if (pairs_.empty()) base_ns_ = host_ns - device_ns;  // offsets relative to it: a double keeps the ns
  pairs_.push_back({device_ns, host_ns - device_ns - base_ns_});
  try {
    Fit();  // commits only a fit it accepts
  } catch (...) {
    pairs_.pop_back();
    throw;
  }
  while (pairs_.front().first < device_ns - o_.window_ns) pairs_.pop_front();
}

void ClockSync::Fit() {
  const int64_t t1 = pairs_.back().first, t0 = std::max(pairs_.front().first, t1 - o_.window_ns);
  const int64_t ref = t1;
  // Envelope points: per bucket the pair with the least host - device.
  const int n = o_.buckets;
  std::vector<std::pair<double, double>> env;  // (device - ref in s, offset - base in ns)
  std::vector<std::pair<int64_t, int64_t>> best(size_t(n), {0, std::numeric_limits<int64_t>::max()});
  const double span = double(t1 - t0);
  for (const auto& [d, off] : pairs_) {
    if (d < t1 - o_.window_ns) continue;  // older than the window (trimmed after this fit)
    const int b = span > 0 ? std::min(n - 1, int(double(d - t0) / span * n)) : 0;
    if (off < best[size_t(b)].second) best[size_t(b)] = {d, off};
  }
  for (const auto& [d, off] : best)
    if (off != std::numeric_limits<int64_t>::max()) env.push_back({double(d - ref) * 1e-9, double(off)});
  const bool ready = env.size() >= 2 && t1 - t0 >= o_.min_span_ns;
  double offset = 0, slope = 0, residual = 0;
  if (!ready) {
    offset = std::min_element(env.begin(), env.end(), [](const auto& a, const auto& b) { return a.second < b.second; })->second;
  } else {
    // Least squares offset + slope * x over the envelope points (x in s, slope in ns per s).
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto& [x, y] : env) sx += x, sy += y, sxx += x * x, sxy += x * y;
    const double m = double(env.size()), den = m * sxx - sx * sx;
    slope = den > 0 ? (m * sxy - sx * sy) / den : 0;
    offset = (sy - slope * sx) / m;
    double ss = 0;
    for (const auto& [x, y] : env) ss += (y - offset - slope * x) * (y - offset - slope * x);
    residual = std::sqrt(ss / m);
    // Latency jitter J over a short span S fakes a slope of up to J / S (a 1 Hz camera's first
    // seconds): refused beyond the drift limit plus that.
    const double limit = o_.max_drift_ppm * 1e3 + double(o_.latency_jitter_ns) / (span * 1e-9);
    PANOPTES_INPUT_CHECK(std::abs(slope) <= limit, "clock sync",
                         "the device clock drifts " << slope / 1e3 << " ppm against the host's (limit " << limit / 1e3
                                                    << " ppm over this span): a clock reset or the wrong time unit");
  }
  ready_ = ready;
  device_ref_ns_ = ref;
  offset_rel_ns_ = offset;
  drift_ = slope * 1e-9;
  residual_ns_ = residual;
}

int64_t ClockSync::ToHost(int64_t device_ns) const {
  PANOPTES_CHECK_MSG(!pairs_.empty(), "ClockSync::ToHost before any pair");
  return device_ns + base_ns_ + std::llround(offset_rel_ns_ + drift_ * double(device_ns - device_ref_ns_));
}

}  // namespace panoptes::rig
