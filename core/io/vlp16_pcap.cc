#include "core/io/vlp16_pcap.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>

#include "core/common/error.h"
#include "core/rig/vlp16.h"

namespace panoptes::io {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int64_t kHourNs = 3600LL * 1'000'000'000LL;
constexpr int kBlocks = 12, kBlockBytes = 100;
constexpr uint8_t kProductVlp16 = 0x22;

uint8_t ModeByte(rig::LidarReturnMode m) {
  return m == rig::LidarReturnMode::kStrongest ? 0x37 : m == rig::LidarReturnMode::kLast ? 0x38 : 0x39;
}
uint16_t Get16(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
uint32_t Get32(const uint8_t* p) { return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24); }
void Put16(uint8_t* p, uint16_t v) { p[0] = uint8_t(v), p[1] = uint8_t(v >> 8); }
void Put32(uint8_t* p, uint32_t v) { for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i)); }

// Firing time offset of sequence `seq` (0..23 in a packet) and laser k, ns.
int64_t FiringOffsetNs(int seq, int k) {
  return std::llround((seq * rig::kVlp16CyclePeriodUs + k * rig::kVlp16FiringPeriodUs) * 1e3);
}

}  // namespace

std::vector<Vlp16Packet> EncodeVlp16Packets(const rig::LidarScan& scan, double rotation_hz, rig::LidarReturnMode mode) {
  constexpr char kSource[] = "vlp16 encoder";
  PANOPTES_INPUT_CHECK(rotation_hz >= 5 && rotation_hz <= 20, kSource, "rotation " << rotation_hz << " Hz is outside 5..20");
  // Single return: 12 blocks of two firing sequences each. Dual (the manual's 9.3.2): the blocks
  // come in pairs of one azimuth, the last return first, then the strongest (the second
  // strongest where the last is the strongest; the same return twice where there is one).
  const bool dual = mode == rig::LidarReturnMode::kDual;
  const int seqs_per_packet = dual ? kBlocks : 2 * kBlocks;
  const int sequences = int(std::floor(1e6 / (rotation_hz * rig::kVlp16CyclePeriodUs)));
  const int packets = (sequences + seqs_per_packet - 1) / seqs_per_packet;
  // Each point into its firing slot (sequence, laser): [0] the last (farthest) return, [1] the
  // other one of a dual firing.
  struct Slot {
    int distance[2] = {0, 0}, refl[2] = {0, 0}, n = 0;
  };
  std::vector<Slot> slots(size_t(packets) * seqs_per_packet * 16);
  for (const auto& p : scan.points) {
    const double dt_us = double(p.t_ns - scan.t_ns) * 1e-3;
    const int seq = int(std::floor(dt_us / rig::kVlp16CyclePeriodUs + 1e-6));
    const int k = int(std::lround((dt_us - seq * rig::kVlp16CyclePeriodUs) / rig::kVlp16FiringPeriodUs));
    PANOPTES_INPUT_CHECK(seq >= 0 && seq < packets * seqs_per_packet && k >= 0 && k < 16 &&
                             std::abs(dt_us - seq * rig::kVlp16CyclePeriodUs - k * rig::kVlp16FiringPeriodUs) < 0.01,
                         kSource, "a point at " << dt_us << " us is not on the VLP-16 firing grid");
    const double range = p.xyz.cast<double>().norm();
    const long d = std::lround(range / 0.002);
    PANOPTES_INPUT_CHECK(d > 0 && d < 65536, kSource, "range " << range << " m does not fit the 2 mm / 16-bit field");
    Slot& slot = slots[size_t(seq) * 16 + k];
    PANOPTES_INPUT_CHECK(slot.n < (dual ? 2 : 1), kSource, "more than " << (dual ? 2 : 1) << " returns of one firing at " << dt_us << " us");
    const int refl = int(std::clamp(std::lround(p.intensity), 0L, 255L));
    if (slot.n == 1 && int(d) > slot.distance[0]) {  // the farther one is the last return
      slot.distance[1] = slot.distance[0], slot.refl[1] = slot.refl[0];
      slot.distance[0] = int(d), slot.refl[0] = refl;
    } else {
      slot.distance[slot.n] = int(d), slot.refl[slot.n] = refl;
    }
    ++slot.n;
  }
  for (auto& slot : slots)
    if (slot.n == 1) slot.distance[1] = slot.distance[0], slot.refl[1] = slot.refl[0];
  const double deg_per_us = 360.0 * rotation_hz * 1e-6;
  std::vector<Vlp16Packet> out(packets);
  for (int pk = 0; pk < packets; ++pk) {
    Vlp16Packet& b = out[pk];
    b.fill(0);
    for (int blk = 0; blk < kBlocks; ++blk) {
      uint8_t* q = b.data() + blk * kBlockBytes;
      const int seq0 = pk * seqs_per_packet + (dual ? blk / 2 : blk) * 2;
      const int which = dual ? blk % 2 : 0;
      q[0] = 0xFF, q[1] = 0xEE;
      const double az = std::fmod(seq0 * rig::kVlp16CyclePeriodUs * deg_per_us, 360.0);
      Put16(q + 2, uint16_t(std::lround(az * 100) % 36000));
      for (int c = 0; c < 32; ++c) {
        const Slot& slot = slots[size_t(seq0 + c / 16) * 16 + c % 16];
        Put16(q + 4 + 3 * c, uint16_t(slot.distance[which]));
        q[4 + 3 * c + 2] = uint8_t(slot.refl[which]);
      }
    }
    const int64_t t = scan.t_ns + FiringOffsetNs(pk * seqs_per_packet, 0);
    const int64_t past_hour_us = (((t % kHourNs) + kHourNs) % kHourNs) / 1000;
    Put32(b.data() + kBlocks * kBlockBytes, uint32_t(past_hour_us));
    b[1204] = ModeByte(mode);
    b[1205] = kProductVlp16;
  }
  return out;
}

std::vector<rig::LidarPoint> DecodeVlp16Packet(const uint8_t* d, size_t size, int64_t hour_start_ns, const std::string& what) {
  PANOPTES_INPUT_CHECK(size == kVlp16PayloadBytes, what, "payload of " << size << " bytes (a VLP-16 data packet has 1206)");
  const uint8_t mode = d[1204];
  PANOPTES_INPUT_CHECK(mode == 0x37 || mode == 0x38 || mode == 0x39, what, "return-mode byte 0x" << std::hex << int(mode) << " is not 0x37/0x38/0x39");
  PANOPTES_INPUT_CHECK(d[1205] == kProductVlp16, what, "product byte 0x" << std::hex << int(d[1205]) << " is not the VLP-16's 0x22");
  const uint32_t past_hour_us = Get32(d + kBlocks * kBlockBytes);
  PANOPTES_INPUT_CHECK(past_hour_us < 3600u * 1000000u, what, "timestamp " << past_hour_us << " us is past the hour");
  const bool dual = mode == 0x39;
  std::array<double, kBlocks> az{};
  for (int blk = 0; blk < kBlocks; ++blk) {
    const uint8_t* q = d + blk * kBlockBytes;
    PANOPTES_INPUT_CHECK(q[0] == 0xFF && q[1] == 0xEE, what, "block " << blk << ": flag 0x" << std::hex << Get16(q) << " is not 0xFFEE");
    const uint16_t a = Get16(q + 2);
    PANOPTES_INPUT_CHECK(a < 36000, what, "block " << blk << ": azimuth " << a << " (0.01 deg) is not below 36000");
    az[blk] = a * 0.01;
  }
  std::vector<rig::LidarPoint> out;
  const int64_t t0 = hour_start_ns + int64_t(past_hour_us) * 1000;
  const int step = dual ? 2 : 1;  // dual: blocks in pairs (last, strongest) of one azimuth
  for (int blk = 0; blk < kBlocks; ++blk) {
    const int firing_block = dual ? blk / 2 : blk;  // the block's place in time
    // Azimuth advance over this block's two sequences: to the next block in time, or from the
    // previous one for the last.
    const int nb = blk + step < kBlocks ? blk + step : blk - step;
    double delta = nb > blk ? az[nb] - az[blk] : az[blk] - az[nb];
    if (delta < 0) delta += 360;
    const uint8_t* q = d + blk * kBlockBytes;
    for (int c = 0; c < 32; ++c) {
      const uint16_t dist = Get16(q + 4 + 3 * c);
      if (dist == 0) continue;  // no return
      // Dual: a strongest block's channel repeating its last block's is one return, not two.
      if (dual && blk % 2 == 1 && dist == Get16(q - kBlockBytes + 4 + 3 * c) && q[4 + 3 * c + 2] == q[-kBlockBytes + 4 + 3 * c + 2])
        continue;
      const int seq = c / 16, k = c % 16;
      const double frac = (seq * rig::kVlp16CyclePeriodUs + k * rig::kVlp16FiringPeriodUs) / (2 * rig::kVlp16CyclePeriodUs);
      const double a = (az[blk] + delta * frac) * kDeg, el = rig::kVlp16ElevationDeg[k] * kDeg, r = dist * 0.002;
      rig::LidarPoint p;
      p.xyz = Eigen::Vector3f(float(r * std::cos(el) * std::sin(a)), float(r * std::cos(el) * std::cos(a)), float(r * std::sin(el)));
      p.intensity = q[4 + 3 * c + 2];
      p.ring = uint16_t(rig::Vlp16Ring(k));
      p.t_ns = t0 + FiringOffsetNs(firing_block * 2 + seq, k);
      out.push_back(p);
    }
  }
  return out;
}

namespace {

// Ethernet + IPv4 + UDP headers around a payload (checksums 0: "not computed", valid for UDP).
std::vector<uint8_t> Frame(const Vlp16Packet& payload) {
  std::vector<uint8_t> f(14 + 20 + 8 + payload.size(), 0);
  const uint8_t src_mac[6] = {0x60, 0x76, 0x88, 0x00, 0x00, 0x01};
  std::memset(f.data(), 0xFF, 6);
  std::memcpy(f.data() + 6, src_mac, 6);
  f[12] = 0x08, f[13] = 0x00;  // IPv4
  uint8_t* ip = f.data() + 14;
  ip[0] = 0x45;
  const uint16_t ip_len = uint16_t(20 + 8 + payload.size());
  ip[2] = uint8_t(ip_len >> 8), ip[3] = uint8_t(ip_len);
  ip[8] = 64, ip[9] = 17;  // TTL, UDP
  const uint8_t src[4] = {192, 168, 1, 201}, dst[4] = {255, 255, 255, 255};
  std::memcpy(ip + 12, src, 4);
  std::memcpy(ip + 16, dst, 4);
  uint32_t sum = 0;
  for (int i = 0; i < 20; i += 2) sum += (ip[i] << 8) | ip[i + 1];
  while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
  const uint16_t cs = uint16_t(~sum);
  ip[10] = uint8_t(cs >> 8), ip[11] = uint8_t(cs);
  uint8_t* udp = ip + 20;
  udp[0] = uint8_t(kVlp16DataPort >> 8), udp[1] = uint8_t(kVlp16DataPort);
  udp[2] = uint8_t(kVlp16DataPort >> 8), udp[3] = uint8_t(kVlp16DataPort);
  const uint16_t udp_len = uint16_t(8 + payload.size());
  udp[4] = uint8_t(udp_len >> 8), udp[5] = uint8_t(udp_len);
  std::memcpy(udp + 8, payload.data(), payload.size());
  return f;
}

}  // namespace

void WriteVlp16Pcap(const std::string& path, const std::vector<rig::LidarScan>& scans, double rotation_hz,
                    rig::LidarReturnMode mode) {
  std::ofstream f(path, std::ios::binary);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot open for writing");
  uint8_t gh[24] = {};
  Put32(gh, 0xa1b23c4d);  // nanosecond-resolution PCAP
  Put16(gh + 4, 2), Put16(gh + 6, 4);
  Put32(gh + 16, 65535), Put32(gh + 20, 1);  // snaplen, LINKTYPE_ETHERNET
  f.write(reinterpret_cast<const char*>(gh), 24);
  for (const auto& scan : scans) {
    const auto packets = EncodeVlp16Packets(scan, rotation_hz, mode);
    for (size_t i = 0; i < packets.size(); ++i) {
      const int64_t t = scan.t_ns + FiringOffsetNs(int(i) * 2 * kBlocks, 0);
      const auto frame = Frame(packets[i]);
      uint8_t rh[16];
      Put32(rh, uint32_t(t / 1'000'000'000)), Put32(rh + 4, uint32_t(t % 1'000'000'000));
      Put32(rh + 8, uint32_t(frame.size())), Put32(rh + 12, uint32_t(frame.size()));
      f.write(reinterpret_cast<const char*>(rh), 16);
      f.write(reinterpret_cast<const char*>(frame.data()), std::streamsize(frame.size()));
    }
  }
  PANOPTES_INPUT_CHECK(f.good(), path, "write failed");
}

std::vector<rig::LidarScan> ReadVlp16Pcap(const std::string& path, const std::string& sensor) {
  std::ifstream f(path, std::ios::binary);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot open");
  uint8_t gh[24];
  PANOPTES_INPUT_CHECK(f.read(reinterpret_cast<char*>(gh), 24) && f.gcount() == 24, path, "shorter than a PCAP header");
  const uint32_t magic = Get32(gh);
  bool swap = false, nanos = false;
  if (magic == 0xa1b2c3d4) {}
  else if (magic == 0xa1b23c4d) nanos = true;
  else if (magic == 0xd4c3b2a1) swap = true;
  else if (magic == 0x4d3cb2a1) swap = nanos = true;
  else throw InputError(path, "not a PCAP file (magic number)");
  auto u32 = [&](const uint8_t* p) { const uint32_t v = Get32(p); return swap ? __builtin_bswap32(v) : v; };
  PANOPTES_INPUT_CHECK(u32(gh + 20) == 1, path, "link type " << u32(gh + 20) << " is not Ethernet");
  std::vector<rig::LidarScan> scans;
  std::vector<uint8_t> frame;
  double last_az = -1;
  for (long record = 0;; ++record) {
    uint8_t rh[16];
    f.read(reinterpret_cast<char*>(rh), 16);
    if (f.gcount() == 0) break;
    PANOPTES_INPUT_CHECK(f.gcount() == 16, path, "record " << record << ": truncated record header");
    const uint32_t sec = u32(rh), frac = u32(rh + 4), len = u32(rh + 8);
    PANOPTES_INPUT_CHECK(len <= 262144, path, "record " << record << ": length " << len << " is implausible");
    PANOPTES_INPUT_CHECK(frac < (nanos ? 1'000'000'000u : 1'000'000u), path, "record " << record << ": bad sub-second time");
    frame.resize(len);
    f.read(reinterpret_cast<char*>(frame.data()), len);
    PANOPTES_INPUT_CHECK(size_t(f.gcount()) == len, path, "record " << record << ": truncated (" << f.gcount() << " of " << len << " bytes)");
    // Ethernet / IPv4 / UDP to the data port with a 1206-byte payload; anything else is skipped.
    if (len < 14 + 20 + 8 || frame[12] != 0x08 || frame[13] != 0x00) continue;
    const uint8_t* ip = frame.data() + 14;
    const size_t ihl = size_t(ip[0] & 0x0F) * 4;
    if ((ip[0] >> 4) != 4 || ihl < 20 || ip[9] != 17 || 14 + ihl + 8 > len) continue;
    const uint8_t* udp = ip + ihl;
    const uint16_t port = uint16_t((udp[2] << 8) | udp[3]), udp_len = uint16_t((udp[4] << 8) | udp[5]);
    if (port != kVlp16DataPort) continue;
    PANOPTES_INPUT_CHECK(udp_len >= 8 && 14 + ihl + udp_len <= len, path, "record " << record << ": UDP length " << udp_len << " exceeds the frame");
    const size_t payload = size_t(udp_len) - 8;
    const std::string what = path + ": record " + std::to_string(record);
    if (payload != kVlp16PayloadBytes) continue;  // position packets (512 bytes) go to port 8308; others are not data
    const int64_t record_ns = int64_t(sec) * 1'000'000'000 + int64_t(frac) * (nanos ? 1 : 1000);
    int64_t hour = record_ns - ((record_ns % kHourNs) + kHourNs) % kHourNs;
    // A packet stamped just before the hour and recorded just after it belongs to the previous hour.
    const uint32_t past_us = Get32(udp + 8 + kBlocks * kBlockBytes);
    if (int64_t(past_us) * 1000 > record_ns - hour + kHourNs / 2) hour -= kHourNs;
    auto points = DecodeVlp16Packet(udp + 8, payload, hour, what);
    const double az0 = Get16(udp + 8 + 2) * 0.01;
    if (scans.empty() || az0 < last_az) {  // the azimuth wrapped: a new revolution
      scans.emplace_back();
      scans.back().sensor = sensor;
      scans.back().t_ns = hour + int64_t(past_us) * 1000;
    }
    last_az = Get16(udp + 8 + (kBlocks - 1) * kBlockBytes + 2) * 0.01;
    auto& pts = scans.back().points;
    pts.insert(pts.end(), points.begin(), points.end());
  }
  return scans;
}

}  // namespace panoptes::io
