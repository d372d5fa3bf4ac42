#include "core/io/vlp16_packets.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "core/common/error.h"
#include "core/rig/vlp16.h"
#include "core/common/units.h"

namespace panoptes::io {
namespace {

constexpr int64_t kHourNs = 3600LL * 1'000'000'000LL;
constexpr int kBlocks = 12, kBlockBytes = 100;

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

// A valid data packet's points in time order, firing sequence by sequence, with each point's
// azimuth (degrees, interpolated within its block). Dual returns (the manual's 9.3.2): blocks in
// pairs (last, strongest) of one azimuth and the same firings; a strongest block's channel
// repeating its last block's is one return, not two.
void DecodePoints(const uint8_t* d, int64_t hour_start_ns, std::vector<rig::LidarPoint>& points, std::vector<double>& azimuths) {
  points.clear(), azimuths.clear();
  const bool dual = Vlp16ReturnModeByte(d) == 0x39;
  const int step = dual ? 2 : 1;
  const int64_t t0 = hour_start_ns + int64_t(Vlp16PastHourUs(d)) * 1000;
  for (int blk = 0; blk < kBlocks; blk += step) {
    // Azimuth advance over this block's two sequences: to the next block in time, or from the
    // previous one for the last.
    const int nb = blk + step < kBlocks ? blk + step : blk - step;
    const double az = Get16(d + blk * kBlockBytes + 2) * 0.01, az_nb = Get16(d + nb * kBlockBytes + 2) * 0.01;
    double delta = nb > blk ? az_nb - az : az - az_nb;
    if (delta < 0) delta += 360;
    for (int seq = 0; seq < 2; ++seq) {
      const int64_t seq_t_ns = t0 + FiringOffsetNs((blk / step) * 2 + seq, 0);
      for (int b = blk; b < blk + step; ++b) {
        const uint8_t* q = d + b * kBlockBytes;
        for (int k = 0; k < 16; ++k) {
          const int c = seq * 16 + k;
          const uint16_t dist = Get16(q + 4 + 3 * c);
          if (dist == 0) continue;  // no return
          if (b > blk && dist == Get16(q - kBlockBytes + 4 + 3 * c) && q[4 + 3 * c + 2] == q[-kBlockBytes + 4 + 3 * c + 2]) continue;
          const double frac = (seq * rig::kVlp16CyclePeriodUs + k * rig::kVlp16FiringPeriodUs) / (2 * rig::kVlp16CyclePeriodUs);
          const double a = (az + delta * frac) * kDeg, el = rig::kVlp16ElevationDeg[k] * kDeg, r = dist * 0.002;
          rig::LidarPoint p;
          p.xyz = Eigen::Vector3f(float(r * std::cos(el) * std::sin(a)), float(r * std::cos(el) * std::cos(a)), float(r * std::sin(el)));
          p.intensity = q[4 + 3 * c + 2];
          p.ring = uint16_t(rig::Vlp16Ring(k));
          p.t_ns = seq_t_ns + FiringOffsetNs(0, k);
          points.push_back(p);
          azimuths.push_back(std::fmod(az + delta * frac, 360.0));
        }
      }
    }
  }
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
    b[1205] = kVlp16Product;
  }
  return out;
}

int64_t Vlp16PacketTimeNs(int64_t t0_ns, int packet, rig::LidarReturnMode mode) {
  return t0_ns + FiringOffsetNs(packet * (mode == rig::LidarReturnMode::kDual ? kBlocks : 2 * kBlocks), 0);
}

std::string Vlp16PacketProblem(const uint8_t* d, size_t size) {
  std::ostringstream why;
  if (size != kVlp16PayloadBytes) {
    why << "payload of " << size << " bytes (a VLP-16 data packet has 1206)";
  } else if (const uint8_t mode = d[1204]; mode != 0x37 && mode != 0x38 && mode != 0x39) {
    why << "return-mode byte 0x" << std::hex << int(mode) << " is not 0x37/0x38/0x39";
  } else if (const uint32_t t = Vlp16PastHourUs(d); t >= 3600u * 1000000u) {
    why << "timestamp " << t << " us is past the hour";
  } else {
    for (int blk = 0; blk < kBlocks; ++blk) {
      const uint8_t* q = d + blk * kBlockBytes;
      if (q[0] != 0xFF || q[1] != 0xEE) {
        why << "block " << blk << ": flag 0x" << std::hex << Get16(q) << " is not 0xFFEE";
        break;
      }
      if (Get16(q + 2) >= 36000) {
        why << "block " << blk << ": azimuth " << Get16(q + 2) << " (0.01 deg) is not below 36000";
        break;
      }
    }
  }
  return why.str();
}

uint32_t Vlp16PastHourUs(const uint8_t* d) { return Get32(d + kBlocks * kBlockBytes); }

int64_t ResolveVlp16Hour(uint32_t past_hour_us, int64_t reference_ns) {
  const int64_t hour = reference_ns - ((reference_ns % kHourNs) + kHourNs) % kHourNs, past = int64_t(past_hour_us) * 1000;
  int64_t best = hour;
  for (int64_t h : {hour - kHourNs, hour + kHourNs})
    if (std::llabs(h + past - reference_ns) < std::llabs(best + past - reference_ns)) best = h;
  return best;
}

std::vector<rig::LidarPoint> DecodeVlp16Packet(const uint8_t* d, size_t size, int64_t hour_start_ns, const std::string& what) {
  const std::string problem = Vlp16PacketProblem(d, size);
  PANOPTES_INPUT_CHECK(problem.empty(), what, problem);
  std::vector<rig::LidarPoint> points;
  std::vector<double> azimuths;
  DecodePoints(d, hour_start_ns, points, azimuths);
  return points;
}

namespace {

// Days from 1970-01-01 to a civil date (H. Hinnant's algorithm).
int64_t DaysFromCivil(int y, int m, int d) {
  y -= m <= 2;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const int64_t yoe = y - era * 400, doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  return era * 146097 + yoe * 365 + yoe / 4 - yoe / 100 + doy - 719468;
}

// UTC of "$GPRMC,hhmmss[.sss],A,...,ddmmyy,...*CS" with a valid checksum and status A.
std::optional<int64_t> GprmcUtcNs(const std::string& s) {
  const size_t star = s.find('*');
  if (s.rfind("$GPRMC,", 0) != 0 || star == std::string::npos || star + 3 > s.size()) return std::nullopt;
  uint8_t sum = 0;
  for (size_t i = 1; i < star; ++i) sum ^= uint8_t(s[i]);
  if (!std::isxdigit(static_cast<unsigned char>(s[star + 1])) || !std::isxdigit(static_cast<unsigned char>(s[star + 2])) ||
      std::strtoul(s.substr(star + 1, 2).c_str(), nullptr, 16) != sum)
    return std::nullopt;
  std::vector<std::string> f(1);
  for (size_t i = 0; i < star; ++i) {
    if (s[i] == ',') f.emplace_back();
    else f.back().push_back(s[i]);
  }
  if (f.size() < 10 || f[2] != "A" || f[1].size() < 6 || f[9].size() != 6) return std::nullopt;
  auto digit = [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; };
  auto digits = [&](const std::string& t, size_t i) { return digit(t[i]) && digit(t[i + 1]) ? (t[i] - '0') * 10 + (t[i + 1] - '0') : -1; };
  const int hh = digits(f[1], 0), mm = digits(f[1], 2), ss = digits(f[1], 4), dd = digits(f[9], 0), mo = digits(f[9], 2), yy = digits(f[9], 4);
  if (hh < 0 || hh > 23 || mm < 0 || mm > 59 || ss < 0 || ss > 60 || dd < 1 || dd > 31 || mo < 1 || mo > 12 || yy < 0) return std::nullopt;
  double frac = 0, unit = 0.1;  // the fraction of a second: decimal digits only
  if (f[1].size() > 7 && f[1][6] == '.')
    for (size_t i = 7; i < f[1].size() && i < 16 && digit(f[1][i]); ++i, unit *= 0.1) frac += (f[1][i] - '0') * unit;
  const int64_t days = DaysFromCivil(yy < 80 ? 2000 + yy : 1900 + yy, mo, dd);
  return ((days * 24 + hh) * 60 + mm) * 60'000'000'000LL + ss * 1'000'000'000LL + std::llround(frac * 1e9);
}

}  // namespace

std::optional<Vlp16Position> DecodeVlp16Position(const uint8_t* d, size_t size, std::string* why) {
  if (size != kVlp16PositionBytes) {
    if (why) *why = "payload of " + std::to_string(size) + " bytes (a VLP-16 position packet has 512)";
    return std::nullopt;
  }
  Vlp16Position p;
  p.past_hour_us = Get32(d + 198);
  p.pps_status = d[202];
  if (p.past_hour_us >= 3600u * 1000000u || p.pps_status > 3) {
    if (why) *why = "timestamp or PPS status out of range";
    return std::nullopt;
  }
  const char* nmea = reinterpret_cast<const char*>(d + 206);
  p.nmea.assign(nmea, strnlen(nmea, 72));
  while (!p.nmea.empty() && (p.nmea.back() == '\r' || p.nmea.back() == '\n')) p.nmea.pop_back();
  p.gprmc_utc_ns = GprmcUtcNs(p.nmea);
  return p;
}

Vlp16Assembler::Vlp16Assembler(Vlp16AssemblerOptions options) : o_(std::move(options)) {
  o_.reorder_window = std::max(o_.reorder_window, 1);
  scan_.sensor = o_.sensor;
}

void Vlp16Assembler::Warn(const std::string& message) {
  if (std::find(stats_.warnings.begin(), stats_.warnings.end(), message) == stats_.warnings.end()) stats_.warnings.push_back(message);
}

bool Vlp16Assembler::Feed(const uint8_t* payload, size_t size, int64_t host_ns, std::vector<rig::LidarScan>& done) {
  if (std::string why = Vlp16PacketProblem(payload, size); !why.empty()) {
    ++stats_.foreign;
    stats_.last_foreign = std::move(why);
    return false;
  }
  if (Vlp16ProductByte(payload) != kVlp16Product) {
    ++stats_.other_product;
    std::ostringstream m;
    m << "product byte 0x" << std::hex << int(Vlp16ProductByte(payload)) << " is not the VLP-16's 0x22; decoded with VLP-16 timing";
    Warn(m.str());
  }
  // The hour: against the receive time first, then along the device clock.
  const uint32_t past = Vlp16PastHourUs(payload);
  const int64_t reference = have_clock_ ? last_device_ns_ + (host_ns - last_host_ns_) : host_ns;
  const int64_t device_ns = ResolveVlp16Hour(past, reference) + int64_t(past) * 1000;
  if (have_released_ && device_ns <= released_ns_) {
    ++stats_.late;
    return true;
  }
  Vlp16Packet packet;
  std::memcpy(packet.data(), payload, kVlp16PayloadBytes);
  if (!pending_.emplace(device_ns, packet).second) {
    ++stats_.duplicates;
    return true;
  }
  have_clock_ = true;
  last_device_ns_ = device_ns, last_host_ns_ = host_ns;
  if (device_ns > stats_.clock_pair.first) stats_.clock_pair = {device_ns, host_ns};  // a reordered packet never steps it back
  while (int(pending_.size()) > o_.reorder_window) {
    Release(pending_.begin()->first, pending_.begin()->second, done);
    pending_.erase(pending_.begin());
  }
  return true;
}

void Vlp16Assembler::Release(int64_t t0_ns, const Vlp16Packet& packet, std::vector<rig::LidarScan>& done) {
  ++stats_.packets;
  released_ns_ = t0_ns, have_released_ = true;
  std::vector<rig::LidarPoint> points;
  std::vector<double> azimuths;
  const int64_t hour = t0_ns - int64_t(Vlp16PastHourUs(packet.data())) * 1000;
  DecodePoints(packet.data(), hour, points, azimuths);
  for (size_t i = 0; i < points.size(); ++i) {
    // A wrap is the azimuth relative to the cut falling by more than half a turn: dual returns
    // and reordered firings step back a little, never that far.
    const double azimuth = std::fmod(azimuths[i] - o_.cut_azimuth_deg + 720.0, 360.0);
    // Or after 200 ms without a return, or 250 ms into one (no revolution at 5 Hz or faster is
    // longer: a stuck azimuth never makes one scan of the whole stream).
    const bool cut = !scan_.points.empty() && (azimuth < last_azimuth_ - 180 || points[i].t_ns - scan_.points.back().t_ns > 200'000'000 ||
                                               points[i].t_ns - scan_.t_ns > 250'000'000);
    if (cut) {
      done.push_back(std::move(scan_));
      ++stats_.scans;
      scan_ = rig::LidarScan{};
      scan_.sensor = o_.sensor;
    }
    if (scan_.points.empty()) scan_.t_ns = points[i].t_ns;
    last_azimuth_ = azimuth;
    scan_.points.push_back(points[i]);
  }
}

void Vlp16Assembler::Finish(std::vector<rig::LidarScan>& done) {
  for (const auto& [t, packet] : pending_) Release(t, packet, done);
  pending_.clear();
  if (!scan_.points.empty()) {
    done.push_back(std::move(scan_));
    ++stats_.scans;
  }
  scan_ = rig::LidarScan{};
  scan_.sensor = o_.sensor;
}

}  // namespace panoptes::io
