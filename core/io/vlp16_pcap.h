// Velodyne VLP-16 data packets and PCAP captures (VLP-16 user manual, 63-9243 Rev. E, ch. 9),
// read and written by the same code for a real sensor's capture and the simulator's:
//   UDP payload 1206 bytes = 12 data blocks of 100 bytes (flag 0xFFEE, azimuth uint16 in
//   0.01 deg, 32 channels of distance uint16 in 2 mm + reflectivity uint8: two firing sequences
//   of lasers 0..15) + timestamp uint32 (us past the top of the hour, first firing of block 0)
//   + return-mode byte (0x37 strongest, 0x38 last, 0x39 dual) + product byte (0x22 VLP-16).
// All little-endian. Point times: 55.296 us per firing sequence, 2.304 us per laser; the second
// sequence's azimuth is interpolated between the block's and the next block's.
// Decoding is defensive: a wrong length, flag, azimuth or mode is an InputError naming the
// source and the packet, never a crash.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/rig/measurements.h"

namespace panoptes::io {

constexpr size_t kVlp16PayloadBytes = 1206;
constexpr uint16_t kVlp16DataPort = 2368;
using Vlp16Packet = std::array<uint8_t, kVlp16PayloadBytes>;

// The scan's points in packets. The points must come from one revolution in firing order with
// their firing times (t_ns) on the VLP-16's 55.296 / 2.304 us grid from scan.t_ns, as the
// simulator and the decoder produce them; rotation_hz gives each block's azimuth. Throws
// InputError("vlp16 encoder") for a point off the grid, a range beyond 131 m, or more returns
// of one firing than the mode holds (dual: two, the farther taken as the last).
std::vector<Vlp16Packet> EncodeVlp16Packets(const rig::LidarScan& scan, double rotation_hz, rig::LidarReturnMode mode);

// The points of one packet. `hour_start_ns`: the top of the hour (rig clock) its timestamp
// counts from. `what` names the packet in errors.
std::vector<rig::LidarPoint> DecodeVlp16Packet(const uint8_t* payload, size_t size, int64_t hour_start_ns,
                                               const std::string& what);

// A PCAP file (Ethernet / IPv4 / UDP to port 2368) of the packets, each record stamped with
// its packet's time. Throws InputError(path) when it cannot be written.
void WriteVlp16Pcap(const std::string& path, const std::vector<rig::LidarScan>& scans, double rotation_hz,
                    rig::LidarReturnMode mode);
// Every VLP-16 data packet of a PCAP capture (microsecond or nanosecond, either byte order),
// split into revolutions where the azimuth wraps; other packets (ports, position packets) are
// skipped. Each packet's hour comes from its record's time. Throws InputError(path) naming the
// record for a malformed file or packet.
std::vector<rig::LidarScan> ReadVlp16Pcap(const std::string& path, const std::string& sensor = "lidar0");

}  // namespace panoptes::io
