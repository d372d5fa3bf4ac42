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

// What a file that ends inside a record is: an error (a dataset's capture, written whole by the
// recorder), or the end of the capture (a user's, from a tcpdump that was killed mid-write).
enum class PcapCutTail { kError, kEnd };

class PcapUdpReader {
 public:
  // Throws InputError: cannot open, not PCAP, not Ethernet.
  explicit PcapUdpReader(const std::string& path, PcapCutTail cut_tail = PcapCutTail::kError);
  // The next UDP datagram, or nullopt at the end of the file. With PcapCutTail::kEnd, records the
  // capture cut short (its snap length below the frame's length) are skipped and counted; with
  // kError they are an error naming the record.
  std::optional<UdpDatagram> Next();
  const std::string& path() const { return path_; }
  long records() const { return record_; }  // records read so far, of any protocol
  long snapped() const { return snapped_; }
  // With PcapCutTail::kEnd, where the file ended inside a record ("record N: ..."); else empty.
  const std::string& cut_tail() const { return cut_tail_; }

 private:
  std::string path_;
  std::ifstream f_;
  PcapCutTail cut_tail_mode_;
  bool swap_ = false, nanos_ = false;
  long record_ = 0, snapped_ = 0;
  std::string cut_tail_;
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
