// A user's own VLP-16 capture (a tcpdump / Wireshark PCAP of the sensor's traffic), read as it
// comes: every datagram counted, data packets to port 2368 through the one assembler of
// core/io/vlp16_packets.h, position packets to port 8308 kept with their NMEA and PPS status.
// Unlike a dataset's capture (vlp16_pcap.h, strict), a real one is taken as it is: datagrams to
// other ports are counted and skipped, a payload to 2368 that is not a data packet (another
// length, a wrong flag) is counted as foreign, a file that ends inside a record ends the capture (said in the summary), and the
// first and last revolutions may be partial (flagged). `panoptes lidar info` / `lidar convert`.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/io/vlp16_packets.h"

namespace panoptes::io {

struct Vlp16PositionRecord {
  long record = 0;      // the capture record
  int64_t host_ns = 0;  // its time (the capturing host's clock)
  Vlp16Position position;
};

struct Vlp16Revolution {
  int64_t t0_ns = 0, t1_ns = 0;  // first and last return's firing time
  size_t points = 0;
  double azimuth_start_deg = 0, azimuth_span_deg = 0;  // of the returns, in firing order
  // The returns cover the whole turn (span within 2 firing blocks, 0.8 deg at 10 Hz, of 360):
  // not the piece before the first or after the last crossing of the cut azimuth.
  bool complete = false;
};

struct Vlp16CaptureSummary {
  std::string path;
  long records = 0;              // capture records, of any protocol
  long udp_datagrams = 0;
  long data_datagrams = 0;       // to port 2368
  long position_packets = 0;     // to port 8308, decoded
  long position_malformed = 0;   // to port 8308 but not a position packet
  long other_datagrams = 0;      // to other ports
  long snapped = 0;              // records cut at the capture's snap length, skipped
  std::string cut_tail;          // where the file ended inside a record; empty when it did not
  std::map<int, long> return_modes, products;  // data packets per mode / product byte
  int64_t first_host_ns = 0, last_host_ns = 0;  // record times of the first / last datagram
  int64_t returns = 0;
  std::vector<Vlp16Revolution> revolutions;
  std::optional<double> spin_hz;  // median over revolutions spanning more than 30 deg
  Vlp16Stats assembler;
  std::vector<Vlp16PositionRecord> positions;

  int Complete() const;
  long Dropped() const { return assembler.duplicates + assembler.late + assembler.foreign; }
};

// Reads the capture; each revolution is given to `on_revolution` as it completes (memory stays
// one revolution). Throws InputError(path) only for a file that is not a PCAP of Ethernet
// frames or whose records are corrupt before its end.
Vlp16CaptureSummary ReadVlp16Capture(const std::string& path, const Vlp16AssemblerOptions& options,
                                     const std::function<void(const rig::LidarScan&)>& on_revolution = {});

// A capture without a single data packet holds nothing to describe or convert: InputError(path).
void RequireVlp16Data(const Vlp16CaptureSummary& s);

// `lidar info`: several lines (packets by kind, return mode, product id, spin rate, time range,
// revolutions, warnings). `lidar convert`'s summary: one line.
std::string FormatCaptureInfo(const Vlp16CaptureSummary& s);
std::string FormatCaptureSummaryLine(const Vlp16CaptureSummary& s);

enum class ScanFileFormat { kPcd, kCsv };

// `lidar convert`: one file per revolution, DIR/scan_NNNNNN.{pcd,csv} (core/io/pcd.h), and
// DIR/revolutions.csv (file, times, points, azimuths, complete) and DIR/positions.csv (each
// position packet's record time, PPS status, NMEA, its UTC). Throws InputError(DIR) when the
// folder cannot be written or holds a conversion already, InputError(path) for a capture without a
// data packet.
Vlp16CaptureSummary ConvertVlp16Capture(const std::string& path, const std::string& out_dir, ScanFileFormat format,
                                        const Vlp16AssemblerOptions& options);

}  // namespace panoptes::io
