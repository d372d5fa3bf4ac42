#include "hw/serial/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "core/common/error.h"

namespace panoptes::hw {
namespace {

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    default: return B0;
  }
}

}  // namespace

bool SerialOptions::IsValid(std::string* why) const {
  if (port.empty()) return *why = "no port", false;
  if (BaudConstant(baud) == B0) return *why = "baud " + std::to_string(baud) + " is not one of 1200 .. 460800", false;
  if (data_bits != 7 && data_bits != 8) return *why = "data bits must be 7 or 8", false;
  if (parity != 'N' && parity != 'E' && parity != 'O') return *why = "parity must be N, E or O", false;
  if (stop_bits != 1 && stop_bits != 2) return *why = "stop bits must be 1 or 2", false;
  return true;
}

SerialPort::SerialPort(SerialOptions options) : o_(std::move(options)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), o_.port.empty() ? "serial port" : o_.port, why);
  fd_ = ::open(o_.port.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  PANOPTES_INPUT_CHECK(fd_ >= 0, o_.port, "cannot open: " << std::strerror(errno));
  termios t{};
  if (::tcgetattr(fd_, &t) != 0) {
    const int err = errno;
    ::close(fd_);
    throw InputError(o_.port, std::string("is not a serial port: ") + std::strerror(err));
  }
  ::cfmakeraw(&t);
  t.c_cflag &= ~(CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS);
  t.c_cflag |= CLOCAL | CREAD | (o_.data_bits == 7 ? CS7 : CS8);
  if (o_.parity != 'N') t.c_cflag |= PARENB | (o_.parity == 'O' ? PARODD : 0);
  if (o_.stop_bits == 2) t.c_cflag |= CSTOPB;
  ::cfsetispeed(&t, BaudConstant(o_.baud));
  ::cfsetospeed(&t, BaudConstant(o_.baud));
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::tcsetattr(fd_, TCSANOW, &t) != 0) {
    const int err = errno;
    ::close(fd_);
    throw InputError(o_.port, std::string("cannot set ") + std::to_string(o_.baud) + " baud " + std::to_string(o_.data_bits) + o_.parity +
                                  std::to_string(o_.stop_bits) + ": " + std::strerror(err));
  }
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

void SerialPort::Write(const std::string& bytes) {
  size_t done = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += size_t(n);
      continue;
    }
    PANOPTES_INPUT_CHECK(n < 0 && (errno == EAGAIN || errno == EINTR) && std::chrono::steady_clock::now() < deadline, o_.port,
                         "cannot write: " << (n < 0 ? std::strerror(errno) : "nothing written"));
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, 10);
  }
}

bool SerialPort::ReadLine(std::string* line, std::chrono::milliseconds timeout, size_t max_line) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const size_t nl = pending_.find('\n');
    if (nl != std::string::npos || pending_.size() >= max_line) {
      const size_t end = nl != std::string::npos ? nl : max_line;
      *line = pending_.substr(0, end);
      pending_.erase(0, nl != std::string::npos ? nl + 1 : max_line);
      if (!line->empty() && line->back() == '\r') line->pop_back();
      return true;
    }
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, int(std::min<int64_t>(left, 1000)));  // re-checked every second: no overflow, no endless wait
    if (r < 0 && errno == EINTR) continue;
    PANOPTES_INPUT_CHECK(r >= 0, o_.port, "cannot poll: " << std::strerror(errno));
    if (r == 0) continue;  // the deadline is checked above
    PANOPTES_INPUT_CHECK(!(p.revents & (POLLERR | POLLNVAL)), o_.port, "the port failed (device unplugged?)");
    char buf[256];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    PANOPTES_INPUT_CHECK(n >= 0, o_.port, "cannot read: " << std::strerror(errno));
    if (n == 0) {  // hang-up (a pty whose other end closed): nothing more will come before the deadline
      if (p.revents & POLLHUP) return false;
      continue;
    }
    pending_.append(buf, size_t(n));
  }
}

void SerialPort::DiscardInput() {
  ::tcflush(fd_, TCIFLUSH);
  pending_.clear();
}

}  // namespace panoptes::hw
