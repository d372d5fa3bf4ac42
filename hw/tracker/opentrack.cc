#include "hw/tracker/opentrack.h"

#include <cmath>
#include <cstring>

#include "hw/net/udp_socket.h"

namespace panoptes::hw {
namespace {

double LittleEndianDouble(const uint8_t* p) {
  uint64_t bits = 0;
  for (int k = 7; k >= 0; --k) bits = bits << 8 | p[k];
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

}  // namespace

std::optional<HeadPose> DecodeOpenTrack(const uint8_t* data, size_t size) {
  if (size != 48) return std::nullopt;
  double v[6];
  for (int k = 0; k < 6; ++k) {
    v[k] = LittleEndianDouble(data + 8 * k);
    if (!std::isfinite(v[k])) return std::nullopt;
  }
  for (int k = 3; k < 6; ++k)
    if (std::abs(v[k]) > 360) return std::nullopt;
  return HeadPose{v[0], v[1], v[2], v[3], v[4], v[5], -1};
}

OpenTrackListener::OpenTrackListener(const OpenTrackOptions& o)
    : socket_(std::make_unique<UdpSocket>(o.address, o.port)), sender_(ParseIpv4(o.sender, "opentrack sender").s_addr) {}

OpenTrackListener::~OpenTrackListener() = default;

uint16_t OpenTrackListener::port() const { return socket_->port(); }

std::optional<HeadPose> OpenTrackListener::Poll() {
  std::optional<HeadPose> newest;
  uint8_t buffer[64];
  UdpSocket::Datagram d;
  for (int k = 0; k < 1024 && socket_->Receive(buffer, sizeof buffer, d); ++k) {  // bounded drain
    auto pose = d.sender.s_addr == sender_ && !d.truncated ? DecodeOpenTrack(buffer, d.size) : std::nullopt;
    if (!pose) {
      ++foreign_;
      continue;
    }
    pose->receive_ns = d.receive_ns;
    newest = pose;
    ++poses_;
  }
  return newest;
}

}  // namespace panoptes::hw
