// A Dimetix-protocol rangefinder behind a pty (tests and `panoptes emulate`): the driver opens
// slave_path() as it would /dev/ttyUSB0. It answers s<N>g, s<N>h (tracking at `tracking_hz`) and
// s<N>c as the module does, with distances from `distance_m(k)` for the k-th reading, and can
// misbehave as a real line does: garbage lines, lines cut short, error codes, silence.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>

namespace panoptes::hw {

struct DimetixEmulatorOptions {
  int module = 0;
  std::function<double(int64_t)> distance_m = [](int64_t) { return 10.0; };
  double tracking_hz = 50;
  // Optional: tracking replies at these times instead (CLOCK_REALTIME ns): given now, the time of
  // the next reply after it (INT64_MAX: none) — a recorded sequence's readings at their own times.
  std::function<int64_t(int64_t now_ns)> next_tracking_ns;
  int garbage_every = 0;    // before every k-th reply, a line of random bytes (0: never)
  int truncate_every = 0;   // every k-th reply cut after 6 characters (0: never)
  int error_every = 0;      // every k-th reply g<N>@E255 instead of a distance (0: never)
  int64_t silent_after = -1;  // after this many replies, none (-1: never)
  int no_return_error = 255;  // a NaN distance_m(k) is answered g<N>@E<this> (no target)
};

class DimetixEmulator {
 public:
  explicit DimetixEmulator(DimetixEmulatorOptions options);
  ~DimetixEmulator();  // stops the thread (within 20 ms), closes the pty
  DimetixEmulator(const DimetixEmulator&) = delete;
  DimetixEmulator& operator=(const DimetixEmulator&) = delete;
  const std::string& slave_path() const { return slave_; }
  int64_t replies() const { return replies_; }
  int64_t commands() const { return commands_; }

 private:
  void Run();
  void Reply(char command);
  DimetixEmulatorOptions o_;
  int master_ = -1;
  std::string slave_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> replies_{0}, commands_{0};
  int64_t readings_ = 0;
  uint64_t noise_ = 0x9E3779B97F4A7C15ull;
  std::thread thread_;
};

}  // namespace panoptes::hw
