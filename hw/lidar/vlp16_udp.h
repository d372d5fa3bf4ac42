// A Velodyne VLP-16 on the network: data packets on UDP 2368 and position packets on UDP 8308
// (VLP-16 user manual, ch. 9), each stamped with the kernel's receive time (SO_TIMESTAMPNS) and
// assembled into revolutions by the same io::Vlp16Assembler the PCAP reader runs. The listener
// binds the configured host address only, and takes datagrams only from the configured sensor
// address: others are counted, never decoded. A datagram that is not a data packet (length,
// flags, azimuths, mode, timestamp; or longer than a packet) is counted as foreign.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/io/vlp16_packets.h"
#include "hw/net/udp_socket.h"

namespace panoptes::hw {

struct Vlp16UdpOptions {
  std::string bind_address = "127.0.0.1";  // the host's address on the lidar's network
  std::string device_address;              // the sensor's (factory setting 192.168.1.201)
  uint16_t data_port = io::kVlp16DataPort;          // 0: any free port (tests)
  uint16_t position_port = io::kVlp16PositionPort;  // 0: any free port
  bool position = true;                             // listen for position packets
  io::Vlp16AssemblerOptions assembler;
  int receive_buffer_bytes = 4 << 20;  // a revolution is ~90 KB; room for a stalled reader
  bool IsValid(std::string* why) const;
};

struct Vlp16UdpStats {
  int64_t datagrams = 0;      // from the sensor, on the data port
  int64_t other_senders = 0;  // datagrams from any other address, dropped
  int64_t oversized = 0;      // longer than a data packet (counted as foreign too)
  int64_t positions = 0, bad_positions = 0;
  int pps_status = -1;        // of the last position packet (-1: none yet)
  std::string nmea;           // the last position packet's sentence
  std::optional<int64_t> gprmc_utc_ns;
};

class Vlp16Udp {
 public:
  explicit Vlp16Udp(Vlp16UdpOptions options);  // binds; throws InputError naming address:port
  // The next complete revolution, waiting at most `timeout`; nullopt when none completed.
  std::optional<rig::LidarScan> NextScan(std::chrono::milliseconds timeout);
  // At the end of a stream: the held packets and the revolution in progress.
  std::vector<rig::LidarScan> Finish();
  uint16_t data_port() const { return data_.port(); }
  uint16_t position_port() const { return position_ ? position_->port() : 0; }
  const Vlp16UdpStats& stats() const { return stats_; }
  const io::Vlp16Stats& assembler_stats() const { return assembler_.stats(); }

 private:
  void Drain();  // every queued datagram of both sockets
  Vlp16UdpOptions o_;
  in_addr device_{};
  UdpSocket data_;
  std::unique_ptr<UdpSocket> position_;
  io::Vlp16Assembler assembler_;
  Vlp16UdpStats stats_;
  std::deque<rig::LidarScan> ready_;
};

}  // namespace panoptes::hw
