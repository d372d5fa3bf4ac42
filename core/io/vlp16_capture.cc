#include "core/io/vlp16_capture.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/common/error.h"
#include "core/common/statistics.h"
#include "core/io/pcap.h"
#include "core/io/pcd.h"

namespace panoptes::io {
namespace {

namespace fs = std::filesystem;

// The VLP-16's azimuth of a return: x = R cos(w) sin(a), y = R cos(w) cos(a) (the manual's 9.5).
double AzimuthDeg(const rig::LidarPoint& p) {
  const double a = std::atan2(double(p.xyz.x()), double(p.xyz.y())) * 180 / M_PI;
  return a < 0 ? a + 360 : a;
}

Vlp16Revolution Describe(const rig::LidarScan& scan, double cut_azimuth_deg) {
  Vlp16Revolution r;
  r.points = scan.points.size();
  if (scan.points.empty()) return r;
  r.t0_ns = scan.points.front().t_ns, r.t1_ns = scan.points.back().t_ns;
  r.azimuth_start_deg = AzimuthDeg(scan.points.front());
  // Relative to the cut, as the assembler cuts: the span is the last return's minus the first's.
  // A first return at the cut itself may come out a hair below it (its azimuth recomputed from
  // float coordinates): within 0.5 deg below the cut it counts as at the cut.
  auto relative = [&](const rig::LidarPoint& p) { return std::fmod(AzimuthDeg(p) - cut_azimuth_deg + 720.0, 360.0); };
  double first = relative(scan.points.front());
  if (first > 359.5) first -= 360;
  r.azimuth_span_deg = std::max(0.0, relative(scan.points.back()) - first);
  r.complete = r.azimuth_span_deg >= 360 - 0.8;
  return r;
}

const char* ModeName(int byte) {
  return byte == 0x37 ? "strongest" : byte == 0x38 ? "last" : byte == 0x39 ? "dual" : "unknown";
}

std::string Hex(int byte) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%02x", byte);
  return b;
}

std::string Seconds(int64_t ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6f", double(ns) * 1e-9);
  return b;
}

}  // namespace

int Vlp16CaptureSummary::Complete() const {
  int n = 0;
  for (const auto& r : revolutions) n += r.complete;
  return n;
}

Vlp16CaptureSummary ReadVlp16Capture(const std::string& path, const Vlp16AssemblerOptions& options,
                                     const std::function<void(const rig::LidarScan&)>& on_revolution) {
  Vlp16CaptureSummary s;
  s.path = path;
  PcapUdpReader reader(path, PcapCutTail::kEnd);
  Vlp16Assembler assembler(options);
  std::vector<rig::LidarScan> done;
  std::vector<double> spin_hz;
  auto take = [&] {
    for (const auto& scan : done) {
      const auto r = Describe(scan, options.cut_azimuth_deg);
      s.returns += int64_t(r.points);
      if (r.azimuth_span_deg > 30 && r.t1_ns > r.t0_ns) spin_hz.push_back(r.azimuth_span_deg / 360 / (double(r.t1_ns - r.t0_ns) * 1e-9));
      s.revolutions.push_back(r);
      if (on_revolution) on_revolution(scan);
    }
    done.clear();
  };
  while (auto d = reader.Next()) {
    if (s.udp_datagrams++ == 0) s.first_host_ns = d->t_ns;
    s.last_host_ns = d->t_ns;
    if (d->dst_port == kVlp16DataPort) {  // the assembler counts what is not a data packet as foreign
      ++s.data_datagrams;
      if (assembler.Feed(d->payload.data(), d->payload.size(), d->t_ns, done)) {
        ++s.return_modes[Vlp16ReturnModeByte(d->payload.data())];
        ++s.products[Vlp16ProductByte(d->payload.data())];
      }
      take();
    } else if (d->dst_port == kVlp16PositionPort) {
      if (auto p = DecodeVlp16Position(d->payload.data(), d->payload.size()))
        s.positions.push_back({d->record, d->t_ns, std::move(*p)}), ++s.position_packets;
      else
        ++s.position_malformed;
    } else {
      ++s.other_datagrams;
    }
  }
  assembler.Finish(done);
  take();
  s.records = reader.records();
  s.snapped = reader.snapped();
  s.cut_tail = reader.cut_tail();
  s.assembler = assembler.stats();
  if (!spin_hz.empty()) s.spin_hz = Median(spin_hz);
  return s;
}

void RequireVlp16Data(const Vlp16CaptureSummary& s) {
  PANOPTES_INPUT_CHECK(s.assembler.packets > 0, s.path,
                       "no VLP-16 data packet (" << s.udp_datagrams << " UDP datagrams, " << s.assembler.foreign
                                                 << " to port 2368 not data packets" << (s.assembler.foreign ? ": " + s.assembler.last_foreign : "") << ")");
}

std::string FormatCaptureSummaryLine(const Vlp16CaptureSummary& s) {
  std::ostringstream o;
  o << s.path << ": " << s.assembler.packets << " data packets, " << s.position_packets << " position packets, "
    << s.revolutions.size() << " revolutions (" << s.Complete() << " complete), " << s.returns << " returns, "
    << s.Dropped() << " packets dropped (" << s.assembler.foreign << " foreign, " << s.assembler.duplicates
    << " duplicates, " << s.assembler.late << " late), " << s.other_datagrams << " datagrams to other ports skipped";
  if (s.snapped) o << ", " << s.snapped << " records cut at the snap length";
  if (!s.cut_tail.empty()) o << "; the file ends inside " << s.cut_tail;
  return o.str();
}

std::string FormatCaptureInfo(const Vlp16CaptureSummary& s) {
  std::ostringstream o;
  o << s.path << "\n"
    << "  records: " << s.records << " (" << s.udp_datagrams << " UDP datagrams)\n"
    << "  data packets (port " << kVlp16DataPort << "): " << s.data_datagrams << " (" << s.assembler.packets << " decoded, "
    << s.assembler.foreign << " foreign, " << s.assembler.duplicates << " duplicates, " << s.assembler.late << " late)\n"
    << "  position packets (port " << kVlp16PositionPort << "): " << s.position_packets << " (" << s.position_malformed << " malformed)";
  int gps = 0;
  std::map<int, long> pps;
  for (const auto& p : s.positions) gps += !p.position.nmea.empty(), ++pps[p.position.pps_status];
  if (s.position_packets) {
    o << ", NMEA in " << gps << ", PPS status";
    for (const auto& [status, n] : pps) o << " " << status << ": " << n;
  }
  o << "\n  other datagrams: " << s.other_datagrams << "\n";
  o << "  return mode:";
  for (const auto& [byte, n] : s.return_modes) o << " " << ModeName(byte) << " (" << Hex(byte) << ") " << n;
  o << "\n  product id:";
  for (const auto& [byte, n] : s.products) o << " " << Hex(byte) << (byte == kVlp16Product ? " (VLP-16) " : " ") << n;
  o << "\n  spin rate: ";
  if (s.spin_hz) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3f Hz", *s.spin_hz);
    o << b << " (" << *s.spin_hz * 60 << " rpm)";
  } else {
    o << "null (no revolution spans 30 deg)";
  }
  o << "\n  record time: " << Seconds(s.first_host_ns) << " .. " << Seconds(s.last_host_ns) << " s ("
    << Seconds(s.last_host_ns - s.first_host_ns) << " s)\n";
  if (!s.revolutions.empty())
    o << "  firing time: " << Seconds(s.revolutions.front().t0_ns) << " .. " << Seconds(s.revolutions.back().t1_ns) << " s\n";
  o << "  revolutions: " << s.revolutions.size() << " (" << s.Complete() << " complete), " << s.returns << " returns\n";
  if (s.snapped) o << "  records cut at the snap length, skipped: " << s.snapped << "\n";
  if (!s.cut_tail.empty()) o << "  the file ends inside " << s.cut_tail << "\n";
  for (const auto& w : s.assembler.warnings) o << "  warning: " << w << "\n";
  if (s.assembler.foreign) o << "  last foreign payload: " << s.assembler.last_foreign << "\n";
  return o.str();
}

Vlp16CaptureSummary ConvertVlp16Capture(const std::string& path, const std::string& out_dir, ScanFileFormat format,
                                        const Vlp16AssemblerOptions& options) {
  std::error_code ec;
  PANOPTES_INPUT_CHECK(!fs::exists(fs::path(out_dir) / "revolutions.csv"), out_dir,
                       "holds a conversion already (revolutions.csv); choose a new --out");
  fs::create_directories(out_dir, ec);
  PANOPTES_INPUT_CHECK(!ec && fs::is_directory(out_dir), out_dir, "cannot create the output folder");
  const char* ext = format == ScanFileFormat::kPcd ? ".pcd" : ".csv";
  std::vector<std::string> files;
  auto s = ReadVlp16Capture(path, options, [&](const rig::LidarScan& scan) {
    char name[32];
    std::snprintf(name, sizeof name, "scan_%06zu%s", files.size(), ext);
    const std::string file = (fs::path(out_dir) / name).string();
    if (format == ScanFileFormat::kPcd) WritePcd(file, scan);
    else WriteScanCsv(file, scan);
    files.push_back(name);
  });
  RequireVlp16Data(s);

  const std::string index = (fs::path(out_dir) / "revolutions.csv").string();
  std::ofstream r(index);
  PANOPTES_INPUT_CHECK(r.good(), index, "cannot open for writing");
  r << "file,t0_ns,t1_ns,points,azimuth_start_deg,azimuth_span_deg,complete\n";
  char row[256];
  for (size_t k = 0; k < s.revolutions.size(); ++k) {
    const auto& v = s.revolutions[k];
    std::snprintf(row, sizeof row, "%s,%lld,%lld,%zu,%.2f,%.2f,%d\n", files[k].c_str(), (long long)v.t0_ns, (long long)v.t1_ns,
                  v.points, v.azimuth_start_deg, v.azimuth_span_deg, int(v.complete));
    r << row;
  }
  PANOPTES_INPUT_CHECK(r.good(), index, "write failed");

  const std::string positions = (fs::path(out_dir) / "positions.csv").string();
  std::ofstream p(positions);
  PANOPTES_INPUT_CHECK(p.good(), positions, "cannot open for writing");
  p << "record,record_time_ns,past_hour_us,pps_status,gprmc_utc_ns,nmea\n";
  for (const auto& q : s.positions) {
    // The NMEA sentence is quoted (it holds commas); a quote inside is doubled (RFC 4180).
    std::string nmea;
    // Bytes that are not printable ASCII (noise in a real packet) are written as '?'.
    for (char c : q.position.nmea)
      nmea += c == '"' ? std::string("\"\"") : std::string(1, (c < 0x20 || c > 0x7e) ? '?' : c);
    p << q.record << "," << q.host_ns << "," << q.position.past_hour_us << "," << q.position.pps_status << ","
      << (q.position.gprmc_utc_ns ? std::to_string(*q.position.gprmc_utc_ns) : std::string()) << ",\"" << nmea << "\"\n";
  }
  PANOPTES_INPUT_CHECK(p.good(), positions, "write failed");
  return s;
}

}  // namespace panoptes::io
