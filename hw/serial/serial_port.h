// A serial port through termios (a USB-serial adapter, an RS-232 port, or a pty in the tests):
// baud, data bits, parity and stop bits as the device's manual gives them, raw mode, reads with
// a timeout. Errors are InputErrors naming the port.
#pragma once

#include <chrono>
#include <string>

namespace panoptes::hw {

struct SerialOptions {
  std::string port;      // /dev/ttyUSB0, /dev/pts/N
  int baud = 19200;      // 1200 .. 460800
  int data_bits = 7;     // 7 or 8
  char parity = 'E';     // 'N', 'E', 'O'
  int stop_bits = 1;     // 1 or 2
  bool IsValid(std::string* why) const;
};

class SerialPort {
 public:
  explicit SerialPort(SerialOptions options);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  void Write(const std::string& bytes);
  // One line without its "\r\n" (or "\n"); false when none completed within `timeout`. A line
  // longer than `max_line` bytes is cut there and returned (the caller sees garbage, not a hang).
  bool ReadLine(std::string* line, std::chrono::milliseconds timeout, size_t max_line = 256);
  void DiscardInput();
  const std::string& port() const { return o_.port; }

 private:
  SerialOptions o_;
  int fd_ = -1;
  std::string pending_;
};

}  // namespace panoptes::hw
