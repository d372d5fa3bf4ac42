// A head tracker for `panoptes live`'s line of sight: OpenTrack's "UDP over network" output,
// one 48-byte datagram per pose of six little-endian IEEE doubles: x, y, z (cm), yaw, pitch,
// roll (degrees; yaw right and pitch up positive, as OpenTrack's output has them). The listener
// binds a loopback address by default and takes datagrams only from the configured sender;
// every other datagram (foreign sender, another size, a non-finite value) is counted, never used.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace panoptes::hw {

class UdpSocket;

struct HeadPose {
  double x_cm = 0, y_cm = 0, z_cm = 0, yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  int64_t receive_ns = -1;
};

// One datagram decoded; nullopt unless it is 48 bytes of finite doubles (angles within +-360).
std::optional<HeadPose> DecodeOpenTrack(const uint8_t* data, size_t size);

struct OpenTrackOptions {
  std::string address = "127.0.0.1";  // where to listen
  uint16_t port = 4242;                // OpenTrack's default
  std::string sender = "127.0.0.1";    // the tracker's address: datagrams from elsewhere are foreign
};

class OpenTrackListener {
 public:
  explicit OpenTrackListener(const OpenTrackOptions& options);  // InputError naming the address on failure
  ~OpenTrackListener();
  // The newest valid pose among the datagrams queued since the last call (nullopt: none new).
  std::optional<HeadPose> Poll();
  uint16_t port() const;
  int64_t poses() const { return poses_; }
  int64_t foreign() const { return foreign_; }

 private:
  std::unique_ptr<UdpSocket> socket_;
  uint32_t sender_;  // network order
  int64_t poses_ = 0, foreign_ = 0;
};

}  // namespace panoptes::hw
