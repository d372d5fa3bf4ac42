#include "hw/emulators/dimetix_emulator.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/common/error.h"

namespace panoptes::hw {

DimetixEmulator::DimetixEmulator(DimetixEmulatorOptions options) : o_(std::move(options)) {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  PANOPTES_INPUT_CHECK(master_ >= 0, "dimetix emulator", "cannot open a pty: " << std::strerror(errno));
  char name[128];
  if (::grantpt(master_) != 0 || ::unlockpt(master_) != 0 || ::ptsname_r(master_, name, sizeof name) != 0) {
    const int err = errno;
    ::close(master_);
    throw InputError("dimetix emulator", std::string("cannot open a pty: ") + std::strerror(err));
  }
  slave_ = name;
  termios t{};  // the master side raw too: no echo of the driver's commands back to it
  ::tcgetattr(master_, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(master_, TCSANOW, &t);
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  thread_ = std::thread([this] { Run(); });
}

DimetixEmulator::~DimetixEmulator() {
  stop_ = true;
  thread_.join();
  ::close(master_);
}

void DimetixEmulator::Reply(char command) {
  const int64_t n = replies_ + 1;
  if (o_.silent_after >= 0 && replies_ >= o_.silent_after) return;
  std::string out;
  if (o_.garbage_every > 0 && n % o_.garbage_every == 0) {
    for (int i = 0; i < 12; ++i) {
      noise_ = noise_ * 6364136223846793005ull + 1442695040888963407ull;
      const char c = char(32 + (noise_ >> 33) % 95);
      out += c;
    }
    out += "\r\n";
  }
  char line[64];
  if (o_.error_every > 0 && n % o_.error_every == 0) {
    std::snprintf(line, sizeof line, "g%d@E255", o_.module);
  } else if (const double d = o_.distance_m(readings_++); std::isnan(d)) {
    std::snprintf(line, sizeof line, "g%d@E%03d", o_.module, o_.no_return_error);
  } else {
    const int64_t tenths = std::llround(d * 1e4);
    std::snprintf(line, sizeof line, "g%d%c+%08lld", o_.module, command, static_cast<long long>(tenths));
  }
  std::string l = line;
  if (o_.truncate_every > 0 && n % o_.truncate_every == 0) l = l.substr(0, 6);
  out += l + "\r\n";
  if (::write(master_, out.data(), out.size()) < 0) {}  // the driver's side may be closed
  ++replies_;
}

namespace {
int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

void DimetixEmulator::Run() {
  std::string in;
  bool tracking = false;
  auto next_tracking = std::chrono::steady_clock::now();
  const auto period = std::chrono::nanoseconds(int64_t(1e9 / o_.tracking_hz));
  int64_t next_scheduled = INT64_MAX;  // with next_tracking_ns: the next reply's realtime
  while (!stop_) {
    // Waits at most 10 ms, less when a scheduled reply is due sooner (a reply on time to ~0.1 ms).
    int wait_ms = 10;
    if (tracking && o_.next_tracking_ns && next_scheduled != INT64_MAX)
      wait_ms = int(std::clamp<int64_t>((next_scheduled - RealtimeNs()) / 1'000'000, 0, 10));
    pollfd p{master_, POLLIN, 0};
    ::poll(&p, 1, wait_ms);
    if ((p.revents & POLLHUP) && !(p.revents & POLLIN))  // no driver has the slave open yet (or any more)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    char buf[128];
    const ssize_t n = ::read(master_, buf, sizeof buf);
    if (n > 0) in.append(buf, size_t(n));
    for (size_t nl; (nl = in.find('\n')) != std::string::npos;) {
      std::string cmd = in.substr(0, nl);
      in.erase(0, nl + 1);
      if (!cmd.empty() && cmd.back() == '\r') cmd.pop_back();
      ++commands_;
      const std::string me = "s" + std::to_string(o_.module);
      if (cmd == me + "g") Reply('g');
      if (cmd == me + "h") {
        tracking = true, next_tracking = std::chrono::steady_clock::now();
        if (o_.next_tracking_ns) next_scheduled = o_.next_tracking_ns(RealtimeNs());
      }
      if (cmd == me + "c") {
        tracking = false;
        const std::string ack = "g" + std::to_string(o_.module) + "?\r\n";
        if (::write(master_, ack.data(), ack.size()) < 0) {}
      }
    }
    if (in.size() > 4096) in.clear();  // a flood without line ends: dropped, as a module's buffer would
    if (tracking && o_.next_tracking_ns) {
      const int64_t now = RealtimeNs();
      if (next_scheduled != INT64_MAX && now < next_scheduled && next_scheduled - now < 1'000'000) {
        std::this_thread::sleep_for(std::chrono::nanoseconds(next_scheduled - now));  // the last < 1 ms
        continue;
      }
      if (now >= next_scheduled) {
        Reply('h');
        next_scheduled = o_.next_tracking_ns(RealtimeNs());
      }
    } else if (tracking && std::chrono::steady_clock::now() >= next_tracking) {
      Reply('h');
      next_tracking += period;
    }
  }
}

}  // namespace panoptes::hw
