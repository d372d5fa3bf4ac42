// A bound IPv4 UDP socket (RAII), for the lidar's listener, its replay emulator and later the
// head tracker. The address is always explicit: no socket here binds INADDR_ANY by default.
#pragma once

#include <netinet/in.h>

#include <array>
#include <cstdint>
#include <string>

namespace panoptes::hw {

// A dotted IPv4 address; throws InputError(what) for anything else.
in_addr ParseIpv4(const std::string& address, const std::string& what);
bool IsLoopback(in_addr address);  // 127.0.0.0/8
std::string Ipv4String(in_addr address);

class UdpSocket {
 public:
  // Binds address:port (port 0: any free one). `kernel_timestamps`: SO_TIMESTAMPNS, each
  // datagram's receive time stamped by the kernel (CLOCK_REALTIME). Throws InputError naming
  // address:port with the system's reason.
  UdpSocket(const std::string& address, uint16_t port, bool kernel_timestamps = false, int receive_buffer_bytes = 0);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;
  int fd() const { return fd_; }
  uint16_t port() const { return port_; }  // the bound port
  const std::string& name() const { return name_; }  // "address:port" for messages

  struct Datagram {
    size_t size = 0;        // the datagram's full length (may exceed the buffer: truncated)
    bool truncated = false;
    in_addr sender{};
    int64_t receive_ns = -1;  // kernel stamp, or CLOCK_REALTIME at return where there is none
  };
  // One datagram into `buffer` without waiting; false when none is queued.
  bool Receive(uint8_t* buffer, size_t capacity, Datagram& out);
  // Sends to address:port; throws InputError on failure.
  void SendTo(const uint8_t* data, size_t size, in_addr address, uint16_t port);

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
  std::string name_;
};

}  // namespace panoptes::hw
