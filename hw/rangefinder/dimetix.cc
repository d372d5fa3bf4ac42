#include "hw/rangefinder/dimetix.h"

#include <cctype>
#include <ctime>

#include "core/common/error.h"

namespace panoptes::hw {
namespace {

int64_t RealtimeNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool AllDigits(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

}  // namespace

DimetixLine ParseDimetixLine(std::string_view l) {
  DimetixLine out;
  if (l.size() < 3 || l[0] != 'g' || !std::isdigit(static_cast<unsigned char>(l[1]))) return out;
  const int module = l[1] - '0';
  const std::string_view rest = l.substr(2);
  if (rest == "?") {
    out.kind = DimetixLine::Kind::kStopped, out.module = module;
    return out;
  }
  if (rest.size() == 5 && rest.substr(0, 2) == "@E" && AllDigits(rest.substr(2))) {
    out.kind = DimetixLine::Kind::kError, out.module = module;
    out.error_code = std::stoi(std::string(rest.substr(2)));
    return out;
  }
  // g<N>g+xxxxxxxx: exactly 8 digits after the sign (a cut line has fewer).
  if (rest.size() == 10 && (rest[0] == 'g' || rest[0] == 'h') && (rest[1] == '+' || rest[1] == '-') && AllDigits(rest.substr(2))) {
    const int64_t v = std::stoll(std::string(rest.substr(2)));
    if (rest[1] == '-') return out;  // a negative distance is not a measurement
    out.kind = DimetixLine::Kind::kDistance, out.module = module, out.command = rest[0], out.tenths_mm = v;
  }
  return out;
}

bool DimetixOptions::IsValid(std::string* why) const {
  if (!serial.IsValid(why)) return false;
  if (module < 0 || module > 9) return *why = "module must be 0..9", false;
  if (latency_ns < 0) return *why = "latency must be >= 0", false;
  if (timeout.count() <= 0 || timeout.count() > 60'000) return *why = "timeout must be in (0, 60 s]", false;
  return true;
}

DimetixRangefinder::DimetixRangefinder(DimetixOptions options) : o_(std::move(options)), port_(o_.serial) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), o_.serial.port, why);
}

std::optional<rig::RangeReading> DimetixRangefinder::Await(char command, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::string line;
  for (;;) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 || !port_.ReadLine(&line, left)) {
      ++stats_.timeouts;
      return std::nullopt;
    }
    const int64_t host_ns = RealtimeNs();
    const DimetixLine p = ParseDimetixLine(line);
    if (p.kind == DimetixLine::Kind::kInvalid || p.module != o_.module) {
      ++stats_.invalid_lines;
      continue;
    }
    rig::RangeReading r;
    r.sensor = o_.sensor;
    r.t_ns = host_ns - o_.latency_ns;
    if (p.kind == DimetixLine::Kind::kError) {
      ++stats_.errors;
      last_error_ = p.error_code;
      r.valid = false;
      return r;
    }
    if (p.kind != DimetixLine::Kind::kDistance || p.command != command) {
      ++stats_.invalid_lines;  // a stray acknowledgement or the other mode's reading
      continue;
    }
    ++stats_.readings;
    r.range_m = double(p.tenths_mm) * 1e-4;
    r.valid = r.range_m > 0;
    last_error_ = r.valid ? 0 : -1;  // -1: the module answered 0 m
    return r;
  }
}

std::optional<rig::RangeReading> DimetixRangefinder::Measure() {
  port_.DiscardInput();  // nothing stale answers this request
  port_.Write("s" + std::to_string(o_.module) + "g\r\n");
  return Await('g', o_.timeout);
}

void DimetixRangefinder::StartTracking() {
  port_.DiscardInput();
  port_.Write("s" + std::to_string(o_.module) + "h\r\n");
}

std::optional<rig::RangeReading> DimetixRangefinder::NextTracking(std::chrono::milliseconds timeout) { return Await('h', timeout); }

void DimetixRangefinder::StopTracking() { port_.Write("s" + std::to_string(o_.module) + "c\r\n"); }

}  // namespace panoptes::hw
