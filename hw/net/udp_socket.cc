#include "hw/net/udp_socket.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "core/common/error.h"

namespace panoptes::hw {

in_addr ParseIpv4(const std::string& address, const std::string& what) {
  in_addr a{};
  PANOPTES_INPUT_CHECK(::inet_pton(AF_INET, address.c_str(), &a) == 1, what, "'" << address << "' is not an IPv4 address");
  return a;
}

bool IsLoopback(in_addr address) { return (ntohl(address.s_addr) >> 24) == 127; }

std::string Ipv4String(in_addr address) {
  char s[INET_ADDRSTRLEN];
  ::inet_ntop(AF_INET, &address, s, sizeof s);
  return s;
}

UdpSocket::UdpSocket(const std::string& address, uint16_t port, bool kernel_timestamps, int receive_buffer_bytes)
    : name_(address + ":" + std::to_string(port)) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr = ParseIpv4(address, "udp socket");
  sa.sin_port = htons(port);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  PANOPTES_INPUT_CHECK(fd_ >= 0, name_, "cannot create a UDP socket: " << std::strerror(errno));
  const int one = 1;
  auto fail = [&](const char* step) {
    const int err = errno;
    ::close(fd_);
    throw InputError(name_, std::string(step) + ": " + std::strerror(err));
  };
  if (kernel_timestamps && ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) fail("SO_TIMESTAMPNS");
  if (receive_buffer_bytes > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) fail("cannot bind");
  socklen_t len = sizeof sa;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&sa), &len);
  port_ = ntohs(sa.sin_port);
  name_ = address + ":" + std::to_string(port_);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::Receive(uint8_t* buffer, size_t capacity, Datagram& out) {
  sockaddr_in from{};
  iovec iov{buffer, capacity};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  msghdr msg{};
  msg.msg_name = &from, msg.msg_namelen = sizeof from;
  msg.msg_iov = &iov, msg.msg_iovlen = 1;
  msg.msg_control = control, msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_TRUNC);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return false;
    throw InputError(name_, std::string("receive failed: ") + std::strerror(errno));
  }
  out.size = size_t(n);
  out.truncated = (msg.msg_flags & MSG_TRUNC) != 0 || size_t(n) > capacity;
  out.sender = from.sin_addr;
  out.receive_ns = -1;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c))
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts;
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      out.receive_ns = int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    }
  if (out.receive_ns < 0)
    out.receive_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  return true;
}

void UdpSocket::SendTo(const uint8_t* data, size_t size, in_addr address, uint16_t port) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr = address;
  to.sin_port = htons(port);
  ssize_t n = ::sendto(fd_, data, size, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {  // the send buffer is full: wait for it once
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, 100);
    n = ::sendto(fd_, data, size, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  }
  PANOPTES_INPUT_CHECK(n == ssize_t(size), name_, "send to " << Ipv4String(address) << ":" << port << " failed: " << std::strerror(errno));
}

}  // namespace panoptes::hw
