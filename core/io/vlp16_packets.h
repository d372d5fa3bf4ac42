// Velodyne VLP-16 packets (VLP-16 user manual, 63-9243 Rev. E, ch. 9), one codec for the
// simulator's captures, a real sensor's PCAP and the live socket (hw/lidar/vlp16_udp.h):
//   data packet, UDP 2368, 1206 bytes = 12 blocks of 100 bytes (flag 0xFFEE, azimuth uint16 in
//   0.01 deg, 32 channels of distance uint16 in 2 mm + reflectivity uint8: two firing sequences
//   of lasers 0..15) + timestamp uint32 (us past the top of the hour, first firing of block 0)
//   + return-mode byte (0x37 strongest, 0x38 last, 0x39 dual) + product byte (0x22 VLP-16);
//   position packet, UDP 8308, 512 bytes: timestamp uint32 at 198, PPS status at 202 (0 absent,
//   1 synchronising, 2 locked, 3 error), the NMEA sentence ($GPRMC) from 206, 72 bytes.
// All little-endian. Point times: 55.296 us per firing sequence, 2.304 us per laser; the second
// sequence's azimuth is interpolated between the block's and the next block's.
// Decoding is defensive: a wrong length, flag, azimuth, mode or timestamp makes a payload
// foreign (an InputError naming it, or a count in the assembler), never a crash. The product
// byte alone refuses nothing: real VLP-16 captures carry other ids (0x21) with VLP-16 timing.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/rig/measurements.h"

namespace panoptes::io {

constexpr size_t kVlp16PayloadBytes = 1206, kVlp16PositionBytes = 512;
constexpr uint16_t kVlp16DataPort = 2368, kVlp16PositionPort = 8308;
constexpr uint8_t kVlp16Product = 0x22;
using Vlp16Packet = std::array<uint8_t, kVlp16PayloadBytes>;

// The scan's points in packets. The points must come from one revolution in firing order with
// their firing times (t_ns) on the VLP-16's 55.296 / 2.304 us grid from scan.t_ns, as the
// simulator and the decoder produce them; rotation_hz gives each block's azimuth. Throws
// InputError("vlp16 encoder") for a point off the grid, a range beyond 131 m, or more returns
// of one firing than the mode holds (dual: two, the farther taken as the last).
std::vector<Vlp16Packet> EncodeVlp16Packets(const rig::LidarScan& scan, double rotation_hz, rig::LidarReturnMode mode);
// The time of packet k of a revolution starting at t0_ns (its block 0's first firing).
int64_t Vlp16PacketTimeNs(int64_t t0_ns, int packet, rig::LidarReturnMode mode);

// Why a payload is not a VLP-16 data packet; empty when it is one.
std::string Vlp16PacketProblem(const uint8_t* payload, size_t size);
// Microseconds past the hour of a data packet's first firing (bytes 1200..1203).
uint32_t Vlp16PastHourUs(const uint8_t* payload);
// A data packet's return-mode byte (1204: 0x37 strongest, 0x38 last, 0x39 dual) and product
// byte (1205).
inline uint8_t Vlp16ReturnModeByte(const uint8_t* payload) { return payload[1204]; }
inline uint8_t Vlp16ProductByte(const uint8_t* payload) { return payload[1205]; }
// The top of the hour that puts `past_hour_us` nearest `reference_ns` (the hour of the
// reference, or the one before or after it: a packet stamped just before the hour and received
// just after it belongs to the previous one).
int64_t ResolveVlp16Hour(uint32_t past_hour_us, int64_t reference_ns);

// The points of one data packet. `hour_start_ns`: the top of the hour its timestamp counts
// from. `what` names the packet in errors (InputError with Vlp16PacketProblem's reason).
std::vector<rig::LidarPoint> DecodeVlp16Packet(const uint8_t* payload, size_t size, int64_t hour_start_ns,
                                               const std::string& what);

struct Vlp16Position {
  uint32_t past_hour_us = 0;
  int pps_status = 0;  // 0 absent, 1 synchronising, 2 locked, 3 error
  std::string nmea;    // as sent, without trailing NULs; empty where the sensor has no GPS
  // From a $GPRMC sentence with a valid checksum and status A: UTC, ns since 1970.
  std::optional<int64_t> gprmc_utc_ns;
};
// A position packet; nullopt (and `why`) for a payload that is not one.
std::optional<Vlp16Position> DecodeVlp16Position(const uint8_t* payload, size_t size, std::string* why = nullptr);

struct Vlp16AssemblerOptions {
  std::string sensor = "lidar0";
  double cut_azimuth_deg = 0;  // a revolution begins where the azimuth passes this
  int reorder_window = 8;      // packets held to put reordered ones back in time order
};

struct Vlp16Stats {
  int64_t packets = 0;        // data packets decoded
  int64_t foreign = 0;        // payloads that are not VLP-16 data packets, skipped
  int64_t duplicates = 0;     // a packet with the time of one already taken, dropped
  int64_t late = 0;           // a packet older than one already released, dropped
  int64_t other_product = 0;  // decoded although the product byte is not 0x22
  int64_t scans = 0;
  // The last packet taken: its device time (first firing) and its receive time, for the
  // sensor's clock model.
  std::pair<int64_t, int64_t> clock_pair{-1, -1};
  std::string last_foreign;            // why the last foreign payload was refused
  std::vector<std::string> warnings;   // each kind once
};

// Data packets in, revolutions out: the live socket and the PCAP reader run this one assembler.
// Each packet's hour is resolved against the receive time (the first packet's) and then carried
// along the device's own clock (the previous packet's device time plus the host time since), so
// a sensor whose clock is not GPS-disciplined still gives a continuous device time across the
// hour; a small window puts reordered packets back in order and drops duplicates. Revolutions
// are cut at the first return whose azimuth passes cut_azimuth_deg (or after 200 ms without a
// return); the first and the last of a stream may be partial. scan.t_ns is its first return's
// firing time.
class Vlp16Assembler {
 public:
  explicit Vlp16Assembler(Vlp16AssemblerOptions options = {});
  // One UDP payload received at host_ns (CLOCK_REALTIME: the kernel's receive stamp or a capture
  // record's time). False for a payload that is not a data packet (stats().last_foreign says why).
  // Revolutions it completes are appended to `done`.
  bool Feed(const uint8_t* payload, size_t size, int64_t host_ns, std::vector<rig::LidarScan>& done);
  // The held packets and the revolution in progress (if it has any points).
  void Finish(std::vector<rig::LidarScan>& done);
  const Vlp16Stats& stats() const { return stats_; }

 private:
  void Release(int64_t t0_ns, const Vlp16Packet& packet, std::vector<rig::LidarScan>& done);
  void Warn(const std::string& message);
  Vlp16AssemblerOptions o_;
  Vlp16Stats stats_;
  std::map<int64_t, Vlp16Packet> pending_;  // by device time of the first firing
  int64_t last_device_ns_ = 0, last_host_ns_ = 0, released_ns_ = 0;
  bool have_clock_ = false, have_released_ = false;
  double last_azimuth_ = 0;  // of the last return, relative to the cut, degrees
  rig::LidarScan scan_;
};

}  // namespace panoptes::io
