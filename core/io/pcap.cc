#include "core/io/pcap.h"

#include <cstring>

#include "core/common/error.h"

namespace panoptes::io {
namespace {

uint16_t Be16(const uint8_t* p) { return uint16_t((p[0] << 8) | p[1]); }
uint32_t Le32(const uint8_t* p) { return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24); }
void PutLe32(uint8_t* p, uint32_t v) { for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i)); }
void PutBe16(uint8_t* p, uint16_t v) { p[0] = uint8_t(v >> 8), p[1] = uint8_t(v); }

constexpr size_t kEthernet = 14, kUdp = 8;
constexpr uint32_t kMaxRecord = 262144;

}  // namespace

PcapUdpReader::PcapUdpReader(const std::string& path, PcapCutTail cut_tail)
    : path_(path), f_(path, std::ios::binary), cut_tail_mode_(cut_tail) {
  PANOPTES_INPUT_CHECK(f_.good(), path, "cannot open");
  uint8_t gh[24];
  PANOPTES_INPUT_CHECK(f_.read(reinterpret_cast<char*>(gh), 24) && f_.gcount() == 24, path, "shorter than a PCAP header");
  const uint32_t magic = Le32(gh);
  if (magic == 0xa1b2c3d4) {}
  else if (magic == 0xa1b23c4d) nanos_ = true;
  else if (magic == 0xd4c3b2a1) swap_ = true;
  else if (magic == 0x4d3cb2a1) swap_ = nanos_ = true;
  else throw InputError(path, "not a PCAP file (magic number)");
  const uint32_t link = swap_ ? __builtin_bswap32(Le32(gh + 20)) : Le32(gh + 20);
  PANOPTES_INPUT_CHECK(link == 1, path, "link type " << link << " is not Ethernet");
}

std::optional<UdpDatagram> PcapUdpReader::Next() {
  auto u32 = [&](const uint8_t* p) { const uint32_t v = Le32(p); return swap_ ? __builtin_bswap32(v) : v; };
  auto cut = [&](const std::string& what) -> std::optional<UdpDatagram> {
    const std::string where = "record " + std::to_string(record_) + ": " + what;
    if (cut_tail_mode_ == PcapCutTail::kError) throw InputError(path_, where);
    cut_tail_ = where;
    return std::nullopt;
  };
  for (;; ++record_) {
    if (!cut_tail_.empty()) return std::nullopt;
    uint8_t rh[16];
    f_.read(reinterpret_cast<char*>(rh), 16);
    if (f_.gcount() == 0) return std::nullopt;
    if (f_.gcount() != 16) return cut("truncated record header");
    const uint32_t sec = u32(rh), frac = u32(rh + 4), len = u32(rh + 8), original = u32(rh + 12);
    PANOPTES_INPUT_CHECK(len <= kMaxRecord, path_, "record " << record_ << ": length " << len << " is implausible");
    PANOPTES_INPUT_CHECK(frac < (nanos_ ? 1'000'000'000u : 1'000'000u), path_, "record " << record_ << ": bad sub-second time");
    frame_.resize(len);
    f_.read(reinterpret_cast<char*>(frame_.data()), len);
    if (size_t(f_.gcount()) != len)
      return cut("truncated (" + std::to_string(f_.gcount()) + " of " + std::to_string(len) + " bytes)");
    if (original > len) {  // cut at the capture's snap length: its datagram is incomplete
      PANOPTES_INPUT_CHECK(cut_tail_mode_ == PcapCutTail::kEnd, path_,
                           "record " << record_ << ": cut at the capture's snap length (" << len << " of " << original << " bytes)");
      ++snapped_;
      continue;
    }
    // Ethernet II carrying IPv4, unfragmented, carrying UDP; anything else is skipped.
    if (len < kEthernet + 20 + kUdp || frame_[12] != 0x08 || frame_[13] != 0x00) continue;
    const uint8_t* ip = frame_.data() + kEthernet;
    const size_t ihl = size_t(ip[0] & 0x0F) * 4;
    const bool fragment = (Be16(ip + 6) & 0x3FFF) != 0;  // more-fragments flag or an offset
    if ((ip[0] >> 4) != 4 || ihl < 20 || ip[9] != 17 || fragment || kEthernet + ihl + kUdp > len) continue;
    const uint8_t* udp = ip + ihl;
    const uint16_t udp_len = Be16(udp + 4);
    PANOPTES_INPUT_CHECK(udp_len >= kUdp && kEthernet + ihl + udp_len <= len, path_,
                         "record " << record_ << ": UDP length " << udp_len << " exceeds the frame");
    UdpDatagram d;
    d.record = record_++;
    d.t_ns = int64_t(sec) * 1'000'000'000 + int64_t(frac) * (nanos_ ? 1 : 1000);
    std::memcpy(d.src_ip.data(), ip + 12, 4);
    std::memcpy(d.dst_ip.data(), ip + 16, 4);
    d.src_port = Be16(udp), d.dst_port = Be16(udp + 2);
    d.payload.assign(udp + kUdp, udp + udp_len);
    return d;
  }
}

PcapUdpWriter::PcapUdpWriter(const std::string& path) : path_(path), f_(path, std::ios::binary) {
  PANOPTES_INPUT_CHECK(f_.good(), path, "cannot open for writing");
  uint8_t gh[24] = {};
  PutLe32(gh, 0xa1b23c4d);  // nanosecond resolution
  gh[4] = 2, gh[6] = 4;     // version 2.4
  PutLe32(gh + 16, 65535), PutLe32(gh + 20, 1);  // snaplen, LINKTYPE_ETHERNET
  f_.write(reinterpret_cast<const char*>(gh), 24);
}

void PcapUdpWriter::Write(const UdpDatagram& d) {
  PANOPTES_INPUT_CHECK(d.payload.size() <= 65507, path_, "a UDP payload of " << d.payload.size() << " bytes");
  PANOPTES_INPUT_CHECK(d.t_ns >= 0, path_, "a record time before 1970");
  std::vector<uint8_t> f(kEthernet + 20 + kUdp + d.payload.size(), 0);
  std::memset(f.data(), 0xFF, 6);  // destination MAC; the source's is zero
  f[12] = 0x08;                     // IPv4
  uint8_t* ip = f.data() + kEthernet;
  ip[0] = 0x45;
  PutBe16(ip + 2, uint16_t(20 + kUdp + d.payload.size()));
  ip[8] = 64, ip[9] = 17;  // TTL, UDP
  std::memcpy(ip + 12, d.src_ip.data(), 4);
  std::memcpy(ip + 16, d.dst_ip.data(), 4);
  uint32_t sum = 0;
  for (int i = 0; i < 20; i += 2) sum += Be16(ip + i);
  while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
  PutBe16(ip + 10, uint16_t(~sum));
  uint8_t* udp = ip + 20;
  PutBe16(udp, d.src_port), PutBe16(udp + 2, d.dst_port), PutBe16(udp + 4, uint16_t(kUdp + d.payload.size()));
  std::memcpy(udp + kUdp, d.payload.data(), d.payload.size());
  uint8_t rh[16];
  PutLe32(rh, uint32_t(d.t_ns / 1'000'000'000)), PutLe32(rh + 4, uint32_t(d.t_ns % 1'000'000'000));
  PutLe32(rh + 8, uint32_t(f.size())), PutLe32(rh + 12, uint32_t(f.size()));
  f_.write(reinterpret_cast<const char*>(rh), 16);
  f_.write(reinterpret_cast<const char*>(f.data()), std::streamsize(f.size()));
}

void PcapUdpWriter::Close() {
  f_.flush();
  PANOPTES_INPUT_CHECK(f_.good(), path_, "write failed");
  f_.close();
}

}  // namespace panoptes::io
