// A laser rangefinder on the Dimetix / Leica-compatible ASCII protocol over a serial port (DLS-
// and FLS-class modules; 19200 baud 7E1 by default), one module N = 0..9 on the line:
//   host   s<N>g<CR><LF>            one measurement
//   host   s<N>h<CR><LF>            tracking: measurements continuously until s<N>c
//   host   s<N>c<CR><LF>            stop (clear); the module answers g<N>?
//   module g<N>g+xxxxxxxx<CR><LF>   the distance in 0.1 mm (tracking: g<N>h+xxxxxxxx)
//   module g<N>@Ezzz<CR><LF>        error zzz (e.g. 255: signal too weak / no target)
// Every line is parsed strictly (ParseDimetixLine): a truncated, corrupted or foreign line is
// counted and skipped, never read as a distance. Readings are stamped with the host's receive
// time (CLOCK_REALTIME) less the configured latency: the module has no clock of its own.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/rig/measurements.h"
#include "hw/serial/serial_port.h"

namespace panoptes::hw {

struct DimetixLine {
  enum class Kind { kDistance, kError, kStopped, kInvalid };
  Kind kind = Kind::kInvalid;
  int module = -1;
  char command = 0;      // 'g' single, 'h' tracking
  int64_t tenths_mm = 0; // kDistance
  int error_code = 0;    // kError
};
// One line without its line end.
DimetixLine ParseDimetixLine(std::string_view line);

struct DimetixOptions {
  SerialOptions serial;
  int module = 0;
  std::string sensor = "range0";  // the rig file's name
  int64_t latency_ns = 0;         // receive time - measurement time (the module's datasheet)
  std::chrono::milliseconds timeout{1000};  // a single measurement's reply
  bool IsValid(std::string* why) const;
};

struct DimetixStats {
  int64_t readings = 0, errors = 0, invalid_lines = 0, timeouts = 0;
};

class DimetixRangefinder {
 public:
  explicit DimetixRangefinder(DimetixOptions options);
  // One measurement: a valid reading, a reading with valid = false (the module's error code in
  // last_error(); -1 for a distance of 0), or nullopt when the module stayed silent for the
  // timeout. Stamped when its line is taken from the port (the poll wakes on arrival; lines
  // that queue behind a slow caller share a late stamp).
  std::optional<rig::RangeReading> Measure();
  void StartTracking();
  // The next tracking reading within `timeout` (nullopt: none came).
  std::optional<rig::RangeReading> NextTracking(std::chrono::milliseconds timeout);
  void StopTracking();
  const DimetixStats& stats() const { return stats_; }
  int last_error() const { return last_error_; }

 private:
  // Lines until one of `command` for this module (or an error) arrives, or the deadline passes.
  std::optional<rig::RangeReading> Await(char command, std::chrono::milliseconds timeout);
  DimetixOptions o_;
  SerialPort port_;
  DimetixStats stats_;
  int last_error_ = 0;
};

}  // namespace panoptes::hw
