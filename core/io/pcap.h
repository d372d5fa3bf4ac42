// PCAP capture files (libpcap's format: microsecond or nanosecond time, either byte order,
// Ethernet link type) as UDP/IPv4 datagrams, for the lidar's recordings and their replay
// (hw/emulators/udp_replay.h). Reading is defensive: a truncated record, an implausible length
// or a UDP length beyond its frame is an InputError naming the file and the record; records that
// are not unfragmented UDP/IPv4 are skipped.
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace panoptes::io {

struct UdpDatagram {
  long record = 0;  // index of the capture record
  int64_t t_ns = 0;  // the record's time (the capturing host's clock)
  std::array<uint8_t, 4> src_ip{}, dst_ip{};
  uint16_t src_port = 0, dst_port = 0;
  std::vector<uint8_t> payload;
};

class PcapUdpReader {
 public:
  explicit PcapUdpReader(const std::string& path);  // throws InputError: cannot open, not PCAP, not Ethernet
  // The next UDP datagram, or nullopt at the end of the file.
  std::optional<UdpDatagram> Next();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ifstream f_;
  bool swap_ = false, nanos_ = false;
  long record_ = 0;
  std::vector<uint8_t> frame_;
};

// Writes datagrams as Ethernet / IPv4 / UDP records (nanosecond PCAP; UDP checksum 0, "not
// computed"). Throws InputError(path) when it cannot be written.
class PcapUdpWriter {
 public:
  explicit PcapUdpWriter(const std::string& path);
  void Write(const UdpDatagram& d);
  void Close();  // flushes; throws InputError(path) on a failed write

 private:
  std::string path_;
  std::ofstream f_;
};

}  // namespace panoptes::io
