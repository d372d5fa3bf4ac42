// `panoptes lidar`: a user's own VLP-16 capture (core/io/vlp16_capture.h) described or turned
// into point clouds, without a dataset around it.
#include <cstdio>
#include <memory>

#include "core/io/vlp16_capture.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {
namespace {

struct LidarOpts {
  std::string pcap, out, format = "pcd", sensor = "lidar0";
  double cut_azimuth_deg = 0;

  io::Vlp16AssemblerOptions Assembler() const {
    io::Vlp16AssemblerOptions a;
    a.sensor = sensor;
    a.cut_azimuth_deg = cut_azimuth_deg;
    return a;
  }
};

void AddCaptureOptions(CLI::App* c, LidarOpts& o) {
  c->add_option("--pcap", o.pcap, "the capture (libpcap, Ethernet; the sensor's UDP to ports 2368 and 8308)")->required();
  c->add_option("--cut-azimuth", o.cut_azimuth_deg, "a revolution begins where the azimuth passes this, degrees [0, 360)")
      ->check(CLI::Range(0.0, 359.999));
}

}  // namespace

void RegisterLidar(CLI::App& app) {
  auto* lidar = app.add_subcommand("lidar", "A Velodyne VLP-16 capture of your own (PCAP): describe it or turn it into point clouds.");
  lidar->require_subcommand(1);
  auto o = std::make_shared<LidarOpts>();

  auto* info = lidar->add_subcommand("info", "Packet counts by kind (data, position, foreign, other ports), return mode, product id, "
                                             "spin rate, record and firing time range, revolutions (complete or partial), warnings.");
  AddCaptureOptions(info, *o);
  info->callback([o] {
    const auto s = io::ReadVlp16Capture(o->pcap, o->Assembler());
    io::RequireVlp16Data(s);
    std::printf("%s", io::FormatCaptureInfo(s).c_str());
  });

  auto* convert = lidar->add_subcommand("convert", "One point cloud per revolution (DIR/scan_NNNNNN.pcd or .csv: x y z in metres in the "
                                                   "lidar frame, intensity 0-255, ring, t in s since the scan's first return), "
                                                   "DIR/revolutions.csv (times, points, azimuths, complete or partial) and "
                                                   "DIR/positions.csv (position packets: PPS status, NMEA); a summary line.");
  AddCaptureOptions(convert, *o);
  convert->add_option("--out", o->out, "output folder (created)")->required();
  convert->add_option("--format", o->format, "pcd (PCL's binary PCD v0.7) or csv")->check(CLI::IsMember({"pcd", "csv"}));
  convert->add_option("--sensor", o->sensor, "the sensor name kept in each file");
  convert->callback([o] {
    const auto format = o->format == "csv" ? io::ScanFileFormat::kCsv : io::ScanFileFormat::kPcd;
    const auto s = io::ConvertVlp16Capture(o->pcap, o->out, format, o->Assembler());
    std::printf("%s\n", io::FormatCaptureSummaryLine(s).c_str());
    for (const auto& w : s.assembler.warnings) std::printf("warning: %s\n", w.c_str());
  });
}

}  // namespace panoptes::cli
